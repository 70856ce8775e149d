/* Start-up for QEMU's Cortex-M boards, and semihosting output: no libc. */
#include <stddef.h>
#include <stdint.h>

#include "semihosting.h"

extern uint32_t _data_start, _data_end, _data_load, _bss_start, _bss_end, _stack_top;
int main(void);
void reset_handler(void);
static void fault_handler(void);

/* The vector table: the initial stack pointer, then the handlers. */
__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(uintptr_t)&_stack_top,
    reset_handler,
    fault_handler, /* NMI */
    fault_handler, /* HardFault */
    fault_handler, /* MemManage */
    fault_handler, /* BusFault */
    fault_handler, /* UsageFault */
};

/* A semihosting call: operation in r0, argument in r1, `bkpt 0xab`. */
static int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void semihost_write(const char *text)
{
    /* SYS_OPEN ":tt" with mode "w" (4) is the host's standard output; SYS_WRITE writes a
     * buffer to it. */
    static int handle = -1;
    uintptr_t args[3];
    size_t length = 0;
    if (handle < 0) {
        args[0] = (uintptr_t)":tt";
        args[1] = 4u;
        args[2] = 3u;
        handle = semihost(0x01, args);
    }
    while (text[length] != '\0') {
        length++;
    }
    args[0] = (uintptr_t)handle;
    args[1] = (uintptr_t)text;
    args[2] = length;
    (void)semihost(0x05, args);
}

void semihost_exit(int ok)
{
    /* SYS_EXIT with ADP_Stopped_ApplicationExit (0x20026) or ADP_Stopped_InternalError. */
    (void)semihost(0x18, (const void *)(uintptr_t)(ok ? 0x20026u : 0x20024u));
    for (;;) {
    }
}

static void fault_handler(void)
{
    semihost_write("fault\n");
    semihost_exit(0);
}

void reset_handler(void)
{
    uint32_t *src = &_data_load;
    uint32_t *dst;
    for (dst = &_data_start; dst < &_data_end;) {
        *dst++ = *src++;
    }
    for (dst = &_bss_start; dst < &_bss_end;) {
        *dst++ = 0;
    }
#if defined(__ARM_FP)
    /* Full access to the FPU (CP10, CP11) before the first floating-point instruction. */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    semihost_exit(main() == 0);
}
