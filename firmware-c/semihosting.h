/* Semihosting output for QEMU (startup.c). */
#ifndef ARCSYNTH_SEMIHOSTING_H
#define ARCSYNTH_SEMIHOSTING_H

/* Writes a NUL-terminated string to the host's standard output. */
void semihost_write(const char *text);
/* Ends the emulation, successfully or not. */
void semihost_exit(int ok);

#endif
