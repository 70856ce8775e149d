//! The straight-line task of `task.rs` with the PI design `firmware_line_pi`, at the rate it
//! is certified for (`ctl::PERIOD`, 40 Hz): the plant `eta' = B~(eta) u'` of the fuzzy model
//! (eq. 26) and the reference `eta_r' = B_r r` (eq. 28) stepped by forward Euler, the
//! controller's `State` carried from tick to tick. Shared by the firmware (`pi.rs`) and the
//! host test that checks its output (`tests/tests/firmware.rs`).

use ctl::Real;
use generated::firmware_line_pi as ctl;

/// Control ticks: 30 s at 40 Hz.
pub const TICKS: usize = 1200;
/// The reference's start, `eta_r(0)` of the spec (m).
pub const REFERENCE_START: [Real; 3] = [0.06, 0.06, 0.03];
/// The plant's start (m): 1 cm off the reference in x and y.
pub const PLANT_START: [Real; 3] = [0.05, 0.05, 0.03];

/// Runs [`TICKS`] ticks, calling `emit(k, eta, eta_r, u, z)` after computing tick `k`'s
/// command (`z` the integrator after the tick). `control` is one tick of the controller.
pub fn run(
    mut control: impl FnMut(&mut ctl::State, &[Real; 3], &[Real; 3]) -> [Real; 3],
    mut emit: impl FnMut(usize, &[Real; 3], &[Real; 3], &[Real; 3], &[Real; 3]),
) {
    let mut state = ctl::State::new();
    let mut eta = PLANT_START;
    let mut eta_r = REFERENCE_START;
    let r = [1.0];
    for k in 0..TICKS {
        let u = control(&mut state, &eta, &eta_r);
        emit(k, &eta, &eta_r, &u, &state.integral());
        let b = ctl::fuzzy_jacobian(&eta);
        let rate = ctl::reference_rate(&eta_r, &r);
        for ((e, row), (er, rr)) in eta.iter_mut().zip(&b).zip(eta_r.iter_mut().zip(&rate)) {
            *e += ctl::PERIOD * (row[0] * u[0] + row[1] * u[1] + row[2] * u[2]);
            *er += ctl::PERIOD * rr;
        }
    }
}
