//! Example firmware with integral action: the PI design `generated::firmware_line_pi`
//! (f64, in software: the Cortex-M4F's FPU is single precision) running
//! [`task_pi::TICKS`] control ticks at its 40 Hz on a Cortex-M4F, its integrator in a
//! `State` the firmware owns, printing every tick over semihosting as the bit patterns of
//! `eta`, `eta_r`, `u'` and `z`.
//!
//! ```sh
//! cd firmware && cargo run --release --bin arcsynth-firmware-pi
//! ```

#![no_std]
#![no_main]
#![forbid(unsafe_code)]

mod semihost;
mod task_pi;

use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use generated::firmware_line_pi as ctl;

/// One control tick, kept out of line so that its code size can be read off the binary.
#[inline(never)]
fn tick(state: &mut ctl::State, eta: &[ctl::Real; 3], eta_r: &[ctl::Real; 3]) -> [ctl::Real; 3] {
    state.control(eta, eta_r)
}

#[entry]
fn main() -> ! {
    hprintln!(
        "arcsynth firmware: {} ({} rules, PI)",
        "firmware_line_pi",
        ctl::RULES
    );
    task_pi::run(tick, |k, eta, eta_r, u, z| {
        let b = |v: &[ctl::Real; 3]| v.map(ctl::Real::to_bits);
        let (e, r, u, z) = (b(eta), b(eta_r), b(u), b(z));
        hprintln!(
            "tick {} {:016x} {:016x} {:016x} {:016x} {:016x} {:016x} {:016x} {:016x} {:016x} {:016x} {:016x} {:016x}",
            k,
            e[0],
            e[1],
            e[2],
            r[0],
            r[1],
            r[2],
            u[0],
            u[1],
            u[2],
            z[0],
            z[1],
            z[2]
        );
    });
    semihost::finish(task_pi::TICKS)
}
