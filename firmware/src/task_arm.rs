//! A two-section task for the arm module `generated::two_section_line` (two sections, six
//! tendons, 16 rules, f32): the reference moves along the spec's path (`eta_r' = B_r r`,
//! the first section's end at 0.3 mm/s along y, the tip at 0.6 mm/s) and the measured ends
//! close in on it from an error in both sections, by a fixed factor a tick, so that every
//! input is the same on the board and the host. Shared by the firmware (`arm.rs`) and the
//! host test that checks its output bit for bit (`tests/tests/firmware.rs`).

use ctl::Real;
use generated::two_section_line as ctl;

/// Control ticks: 30 s at 40 Hz.
pub const TICKS: usize = 1200;
/// The reference's start, the spec's `reference.initial` (m): both ends at (0.03, 0, 0.075)
/// in the frames of their bases.
pub const REFERENCE_START: [Real; ctl::TASK] = [0.03, 0.0, 0.075, 0.103_448_28, 0.0, 0.108_620_69];
/// The reference's rate, the spec's `B_r` times `r = 1` (m/s).
pub const REFERENCE_RATE: [Real; ctl::TASK] = [0.0, 0.0003, 0.0, 0.0, 0.0006, 0.0];
/// The measured ends' error at the start (m).
pub const ERROR_START: [Real; ctl::TASK] = [0.002, -0.002, 0.001, -0.002, 0.002, 0.001];
/// The error's factor per tick.
pub const ERROR_FACTOR: Real = 0.995;

/// Runs [`TICKS`] ticks, calling `emit(k, eta, eta_r, u)` after computing tick `k`'s
/// command. `control` is one tick of the controller.
pub fn run(
    mut control: impl FnMut(&[Real; ctl::TASK], &[Real; ctl::TASK]) -> [Real; ctl::TENDONS],
    mut emit: impl FnMut(usize, &[Real; ctl::TASK], &[Real; ctl::TASK], &[Real; ctl::TENDONS]),
) {
    let mut eta_r = REFERENCE_START;
    let mut error = ERROR_START;
    for k in 0..TICKS {
        let mut eta = eta_r;
        for (e, d) in eta.iter_mut().zip(&error) {
            *e += d;
        }
        let u = control(&eta, &eta_r);
        emit(k, &eta, &eta_r, &u);
        for (r, v) in eta_r.iter_mut().zip(&REFERENCE_RATE) {
            *r += ctl::PERIOD * v;
        }
        for e in &mut error {
            *e *= ERROR_FACTOR;
        }
    }
}
