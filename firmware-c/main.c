/* Example firmware in C: the paper's straight-line controller (generated/c/paper_line.c, f32)
 * running the 300 control ticks of the Rust example firmware (firmware/src/task.rs) on a
 * Cortex-M4F, printing every tick over semihosting as the bit patterns of eta, eta_r and u'.
 *
 * The task: the reference eta_r' = B_r r (eq. 28) and the plant eta' = B~(eta) u' (eq. 26)
 * stepped by forward Euler at 10 Hz, the controller u' of eq. (29) applied every tick. The
 * operations are the Rust task's, in the same order, so that both print the same bits.
 *
 * Build and run on QEMU's mps2-an386 board: `make -C firmware-c run`.
 */
#include <stddef.h>
#include <stdint.h>

#include "paper_line.h"
#include "print.h"
#include "semihosting.h"

typedef paper_line_real real;

#define TICKS 300
/* Control period (s): 10 Hz, 30 s of the paper's 100-s task. */
static const real DT = 0.1f;
/* The reference's start, eta_r(0) of the spec (m). */
static const real REFERENCE_START[3] = {0.06f, 0.06f, 0.03f};
/* The plant's start (m): 1 cm off the reference in x and y. */
static const real PLANT_START[3] = {0.05f, 0.05f, 0.03f};

/* Prints `tick k eta eta_r u` as the Rust firmware does. */
static void emit(unsigned k, const real eta[3], const real eta_r[3], const real u[3])
{
    char line[128];
    size_t n = 0;
    size_t i;
    const char *head = "tick ";
    while (*head) {
        line[n++] = *head++;
    }
    put_uint(line, &n, k);
    for (i = 0; i < 3; i++) {
        put_hex(line, &n, eta[i]);
    }
    for (i = 0; i < 3; i++) {
        put_hex(line, &n, eta_r[i]);
    }
    for (i = 0; i < 3; i++) {
        put_hex(line, &n, u[i]);
    }
    line[n++] = '\n';
    line[n] = '\0';
    semihost_write(line);
}

/* One control tick, kept out of line so that its code size can be read off the binary. */
__attribute__((noinline)) static int tick(const real eta[3], const real eta_r[3], real u[3])
{
    return paper_line_control(eta, eta_r, u);
}

int main(void)
{
    real eta[3], eta_r[3], u[3], b[3][3], rate[3];
    const real r[PAPER_LINE_REFERENCE_INPUTS] = {1.0f};
    unsigned k;
    size_t i;
    for (i = 0; i < 3; i++) {
        eta[i] = PLANT_START[i];
        eta_r[i] = REFERENCE_START[i];
    }
    semihost_write("arcsynth C firmware: paper_line\n");
    for (k = 0; k < TICKS; k++) {
        if (tick(eta, eta_r, u) != PAPER_LINE_OK) {
            semihost_write("fault\n");
            return 1;
        }
        emit(k, eta, eta_r, u);
        paper_line_fuzzy_jacobian(eta, b);
        paper_line_reference_rate(eta_r, r, rate);
        for (i = 0; i < 3; i++) {
            eta[i] += DT * (b[i][0] * u[0] + b[i][1] * u[1] + b[i][2] * u[2]);
            eta_r[i] += DT * rate[i];
        }
    }
    semihost_write("done 300\n");
    return 0;
}
