/* What the example firmwares print with: a float's bit pattern and an unsigned integer as
 * text, appended to a line (no libc). Shared by main.c and arm.c. */
#ifndef ARCSYNTH_PRINT_H
#define ARCSYNTH_PRINT_H

#include <stddef.h>
#include <stdint.h>

/* Appends v as 8 hex digits (its bit pattern) to out at *n. */
static void put_hex(char *out, size_t *n, float v)
{
    union {
        float f;
        uint32_t u;
    } bits;
    int shift;
    bits.f = v;
    out[(*n)++] = ' ';
    for (shift = 28; shift >= 0; shift -= 4) {
        out[(*n)++] = "0123456789abcdef"[(bits.u >> (unsigned)shift) & 0xFu];
    }
}

/* Appends the decimal digits of k to out at *n. */
static void put_uint(char *out, size_t *n, unsigned k)
{
    char digits[10];
    size_t d = 0;
    do {
        digits[d++] = (char)('0' + (char)(k % 10u));
        k /= 10u;
    } while (k > 0u);
    while (d > 0u) {
        out[(*n)++] = digits[--d];
    }
}

#endif
