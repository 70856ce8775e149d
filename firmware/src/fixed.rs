//! Example firmware without floating point: the firmware design in integer arithmetic
//! (`generated::firmware_line_fixed`) running [`task_fixed::TICKS`] control ticks on a
//! Cortex-M3 (no FPU), printing every tick over semihosting as integers: `eta`, `eta_r`
//! (position units) and `u'` (speed units).
//!
//! Run it on QEMU's mps2-an385 board (the runner in `.cargo/config.toml`):
//!
//! ```sh
//! cd firmware && cargo run --release --bin arcsynth-firmware-fixed --target thumbv7m-none-eabi
//! ```

#![no_std]
#![no_main]
#![forbid(unsafe_code)]

mod semihost;
mod task_fixed;

use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use generated::firmware_line_fixed as ctl;

/// One control tick, kept out of line so that its code size can be read off the binary.
#[inline(never)]
fn tick(eta: &[i32; 3], eta_r: &[i32; 3]) -> [i32; 3] {
    ctl::control_fixed(eta, eta_r)
}

#[entry]
fn main() -> ! {
    hprintln!(
        "arcsynth fixed-point firmware: {} ({} rules)",
        "firmware_line_fixed",
        ctl::RULES
    );
    task_fixed::run(tick, |k, e, r, u| {
        hprintln!(
            "tick {} {} {} {} {} {} {} {} {} {}",
            k,
            e[0],
            e[1],
            e[2],
            r[0],
            r[1],
            r[2],
            u[0],
            u[1],
            u[2]
        );
    });
    semihost::finish(task_fixed::TICKS)
}
