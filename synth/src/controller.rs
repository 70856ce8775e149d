//! The fuzzy controller of eq. (29), evaluated in f64: the reference that the generated
//! code is tested against, and the controller the simulator runs.
//!
//! ```text
//! u' = sum_j w_j(eta) (F_j (eta - eta_r) + G_j eta_r)
//! ```
//!
//! Evaluated rule by rule, as the equation reads (the generated code blends the gain
//! matrices first; the two agree to rounding).

use crate::gains::GainsFile;
use crate::mat3::{self, Mat3, Vec3};
use crate::membership::RuleBase;

/// Gains `F_j`, `G_j` on the rule base of a spec.
#[derive(Debug, Clone, PartialEq)]
pub struct FuzzyController {
    /// The memberships.
    pub rules: RuleBase,
    /// `F_j`, in rule order.
    pub f: Vec<Mat3>,
    /// `G_j`, in rule order.
    pub g: Vec<Mat3>,
}

impl FuzzyController {
    /// The controller of a gains file on `rules` (the file was checked against the spec by
    /// [`GainsFile::load_for`]).
    pub fn new(rules: RuleBase, gains: &GainsFile) -> Self {
        FuzzyController {
            rules,
            f: gains.f(),
            g: gains.g(),
        }
    }

    /// `u'`, eq. (29).
    pub fn control(&self, eta: &Vec3, eta_r: &Vec3) -> Vec3 {
        let e = [eta[0] - eta_r[0], eta[1] - eta_r[1], eta[2] - eta_r[2]];
        let mut u = [0.0; 3];
        self.rules.for_each_weight(eta, |j, wj| {
            if let (Some(f), Some(g)) = (self.f.get(j), self.g.get(j)) {
                let fe = mat3::mul_vec(f, &e);
                let ge = mat3::mul_vec(g, eta_r);
                for k in 0..3 {
                    u[k] += wj * (fe[k] + ge[k]);
                }
            }
        });
        u
    }
}

/// The paper's closed-loop Jacobian controller (Section IV.A, after its ref. [15] eq. 40
/// with `W = I`): `u' = J(u)^-1 (eta_r' + K (eta_r - eta))`, with `J(u)` evaluated from
/// the measured tendon lengths every tick. `K = 0` gives the open-loop one.
#[derive(Debug, Clone)]
pub struct JacobianController {
    /// The manipulator whose `J(u)` is inverted.
    pub manipulator: crate::kinematics::Manipulator,
    /// Diagonal of `K`.
    pub k: Vec3,
}

impl JacobianController {
    /// `u'` at tendon lengths `u`, tip `eta`, reference `eta_r` and its rate `eta_r_dot`;
    /// `None` where `J(u)` is singular.
    pub fn control(&self, u: &Vec3, eta: &Vec3, eta_r: &Vec3, eta_r_dot: &Vec3) -> Option<Vec3> {
        let j = self.manipulator.jacobian_u(u);
        let v = [0, 1, 2].map(|i| eta_r_dot[i] + self.k[i] * (eta_r[i] - eta[i]));
        mat3::solve(&j, &v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::Manipulator;

    #[test]
    fn jacobian_controller_inverts_the_jacobian() {
        let m = Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
        let eta = [0.04, 0.02, 0.09];
        let u = m.tendon_lengths(&eta).unwrap();
        let c = JacobianController {
            manipulator: m.clone(),
            k: [0.1; 3],
        };
        let eta_r = [0.041, 0.018, 0.091];
        let rate = [1e-3, -2e-3, 5e-4];
        let du = c.control(&u, &eta, &eta_r, &rate).unwrap();
        let back = mat3::mul_vec(&m.jacobian_u(&u), &du);
        for i in 0..3 {
            let want = rate[i] + 0.1 * (eta_r[i] - eta[i]);
            assert!((back[i] - want).abs() < 1e-12, "{back:?}");
        }
    }
}
