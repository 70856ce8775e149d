//! The paper's straight-line task (Section IV.A) closed on the fuzzy model, at a fixed
//! control rate: the reference `eta_r' = B_r r` (eq. 28) and the plant
//! `eta' = B~(eta) u'` (eq. 26) stepped by forward Euler, the controller `u'` of eq. (29)
//! applied every tick. Shared by the firmware (`main.rs`) and the host test that checks
//! the firmware's output (`tests/tests/firmware.rs`), so both run the same arithmetic.

use ctl::Real;
use generated::paper_line as ctl;

/// Control ticks.
pub const TICKS: usize = 300;
/// Control period (s): 10 Hz, 30 s of the paper's 100-s task.
pub const DT: Real = 0.1;
/// The reference's start, `eta_r(0)` of the spec (m).
pub const REFERENCE_START: [Real; 3] = [0.06, 0.06, 0.03];
/// The plant's start (m): 1 cm off the reference in x and y.
pub const PLANT_START: [Real; 3] = [0.05, 0.05, 0.03];

/// Runs [`TICKS`] ticks, calling `emit(k, eta, eta_r, u)` after computing tick `k`'s
/// command. `control` is the controller (so that the firmware can call it through a
/// function of its own whose code size it measures).
pub fn run(
    control: impl Fn(&[Real; 3], &[Real; 3]) -> [Real; 3],
    mut emit: impl FnMut(usize, &[Real; 3], &[Real; 3], &[Real; 3]),
) {
    let mut eta = PLANT_START;
    let mut eta_r = REFERENCE_START;
    let r = [1.0];
    for k in 0..TICKS {
        let u = control(&eta, &eta_r);
        emit(k, &eta, &eta_r, &u);
        let b = ctl::fuzzy_jacobian(&eta);
        let rate = ctl::reference_rate(&eta_r, &r);
        for ((e, row), (er, rr)) in eta.iter_mut().zip(&b).zip(eta_r.iter_mut().zip(&rate)) {
            *e += DT * (row[0] * u[0] + row[1] * u[1] + row[2] * u[2]);
            *er += DT * rr;
        }
    }
}
