//! Example firmware: the paper's straight-line controller (`generated::paper_line`, f32)
//! running [`task::TICKS`] control ticks on a Cortex-M4F, printing every tick over
//! semihosting as the bit patterns of `eta`, `eta_r` and `u'`.
//!
//! Run it on QEMU's mps2-an386 board (the runner in `.cargo/config.toml`):
//!
//! ```sh
//! cd firmware && cargo run --release
//! ```

#![no_std]
#![no_main]
#![forbid(unsafe_code)]

mod semihost;
mod task;

use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use generated::paper_line as ctl;

/// One control tick, kept out of line so that its code size can be read off the binary.
#[inline(never)]
fn tick(eta: &[ctl::Real; 3], eta_r: &[ctl::Real; 3]) -> [ctl::Real; 3] {
    ctl::control(eta, eta_r)
}

#[entry]
fn main() -> ! {
    hprintln!("arcsynth firmware: {} ({} rules)", "paper_line", ctl::RULES);
    task::run(tick, |k, eta, eta_r, u| {
        let b = |v: &[f32; 3]| [v[0].to_bits(), v[1].to_bits(), v[2].to_bits()];
        let (e, r, u) = (b(eta), b(eta_r), b(u));
        hprintln!(
            "tick {} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x} {:08x}",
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
    semihost::finish(task::TICKS)
}
