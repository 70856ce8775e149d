//! Example firmware for an arm of two sections: the module `generated::two_section_line`
//! (six tendons, 16 rules, f32 on the Cortex-M4F's FPU) running [`task_arm::TICKS`] control
//! ticks, printing every tick over semihosting as the bit patterns of `eta`, `eta_r` and
//! the six tendon speeds.
//!
//! ```sh
//! cd firmware && cargo run --release --bin arcsynth-firmware-arm
//! ```

#![no_std]
#![no_main]
#![forbid(unsafe_code)]

mod semihost;
mod task_arm;

use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use generated::two_section_line as ctl;

/// One control tick, kept out of line so that its code size can be read off the binary.
#[inline(never)]
fn tick(eta: &[ctl::Real; ctl::TASK], eta_r: &[ctl::Real; ctl::TASK]) -> [ctl::Real; ctl::TENDONS] {
    ctl::control(eta, eta_r)
}

#[entry]
fn main() -> ! {
    hprintln!(
        "arcsynth firmware: {} ({} sections, {} tendons, {} rules)",
        "two_section_line",
        ctl::SECTIONS,
        ctl::TENDONS,
        ctl::RULES
    );
    task_arm::run(tick, |k, eta, eta_r, u| {
        let b = |v: &[ctl::Real]| {
            let mut out = [0u32; ctl::TASK];
            for (o, x) in out.iter_mut().zip(v) {
                *o = x.to_bits();
            }
            out
        };
        let (e, r, u) = (b(eta), b(eta_r), b(u));
        hprintln!(
            "tick {} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x}",
            k,
            e[0],
            e[1],
            e[2],
            e[3],
            e[4],
            e[5],
            r[0],
            r[1],
            r[2],
            r[3],
            r[4],
            r[5],
            u[0],
            u[1],
            u[2],
            u[3],
            u[4],
            u[5]
        );
    });
    semihost::finish(task_arm::TICKS)
}
