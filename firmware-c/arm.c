/* Example firmware in C for an arm of two sections: generated/c/two_section_line.c (six
 * tendons, 16 rules, f32) running the 1,200 ticks of the Rust arm firmware's task
 * (firmware/src/task_arm.rs) on a Cortex-M4F, printing every tick over semihosting as the
 * bit patterns of eta, eta_r (six each) and the six tendon speeds.
 *
 * The task: the reference moves along the spec's path (eta_r' = B_r r), the measured ends
 * close in on it from an error in both sections by a fixed factor a tick. The operations
 * are the Rust task's, in the same order, so that both print the same bits.
 *
 * Build and run on QEMU's mps2-an386 board: `make -C firmware-c run-arm`.
 */
#include <stddef.h>
#include <stdint.h>

#include "print.h"
#include "semihosting.h"
#include "two_section_line.h"

typedef two_section_line_real real;

#define TASK TWO_SECTION_LINE_TASK
#define TENDONS TWO_SECTION_LINE_TENDONS
#define TICKS 1200u
/* The reference's start, the spec's reference.initial (m). */
static const real REFERENCE_START[TASK] = {0.03f, 0.0f, 0.075f, 0.10344828f, 0.0f, 0.10862069f};
/* The reference's rate, the spec's B_r times r = 1 (m/s). */
static const real REFERENCE_RATE[TASK] = {0.0f, 0.0003f, 0.0f, 0.0f, 0.0006f, 0.0f};
/* The measured ends' error at the start (m), and its factor per tick. */
static const real ERROR_START[TASK] = {0.002f, -0.002f, 0.001f, -0.002f, 0.002f, 0.001f};
static const real ERROR_FACTOR = 0.995f;

/* Prints `tick k eta eta_r u` as the Rust arm firmware does. */
static void emit(unsigned k, const real eta[TASK], const real eta_r[TASK], const real u[TENDONS])
{
    char line[200];
    size_t n = 0;
    size_t i;
    const char *head = "tick ";
    while (*head) {
        line[n++] = *head++;
    }
    put_uint(line, &n, k);
    for (i = 0; i < TASK; i++) {
        put_hex(line, &n, eta[i]);
    }
    for (i = 0; i < TASK; i++) {
        put_hex(line, &n, eta_r[i]);
    }
    for (i = 0; i < TENDONS; i++) {
        put_hex(line, &n, u[i]);
    }
    line[n++] = '\n';
    line[n] = '\0';
    semihost_write(line);
}

/* One control tick, kept out of line so that its code size can be read off the binary. */
__attribute__((noinline)) static int tick(const real eta[TASK], const real eta_r[TASK],
    real u[TENDONS])
{
    return two_section_line_control(eta, eta_r, u);
}

int main(void)
{
    real eta[TASK], eta_r[TASK], error[TASK], u[TENDONS];
    unsigned k;
    size_t i;
    for (i = 0; i < TASK; i++) {
        eta_r[i] = REFERENCE_START[i];
        error[i] = ERROR_START[i];
    }
    semihost_write("arcsynth C firmware: two_section_line\n");
    for (k = 0; k < TICKS; k++) {
        for (i = 0; i < TASK; i++) {
            eta[i] = eta_r[i] + error[i];
        }
        if (tick(eta, eta_r, u) != TWO_SECTION_LINE_OK) {
            semihost_write("fault\n");
            return 1;
        }
        emit(k, eta, eta_r, u);
        for (i = 0; i < TASK; i++) {
            eta_r[i] += TWO_SECTION_LINE_PERIOD * REFERENCE_RATE[i];
        }
        for (i = 0; i < TASK; i++) {
            error[i] *= ERROR_FACTOR;
        }
    }
    semihost_write("done 1200\n");
    return 0;
}
