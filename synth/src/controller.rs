//! The fuzzy controller of eq. (29), evaluated in f64: the reference that the generated
//! code is tested against, and the controller the simulator runs.
//!
//! ```text
//! u' = sum_j w_j(eta) (F_j (eta - eta_r) + G_j eta_r)
//! ```
//!
//! Evaluated rule by rule, as the equation reads (the generated code blends the gain
//! matrices first; the two agree to rounding). A design with feedforward adds
//! `sum_j w_j L_j r` (docs/synthesis.md, "Feedforward").
//!
//! With integral action ([`FuzzyController::tick`], docs/synthesis.md) the law is
//! `u' = sum_j w_j (F_j e + K_j z + G_j eta_r)` with the integrator `z[k+1] = z[k] + T e[k]`,
//! the command clamped to the tendon-speed limit, and anti-windup ([`AntiWindup`]).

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
    /// `K_j`, in rule order (integral designs; empty for a P design).
    pub k: Vec<Mat3>,
    /// `G_j`, in rule order.
    pub g: Vec<Mat3>,
    /// `L_j` (3 x m), in rule order (empty without feedforward).
    pub l: Vec<crate::dense::Dense>,
}

/// `u` with each component clamped to `[-mu_k, mu_k]`, as the generated module applies
/// the spec's tendon-speed limit; `u` itself without a limit. A clamp never increases a
/// difference: `|clamp(a) - clamp(b)| <= |a - b|` component by component.
pub fn clamp(u: Vec3, limit: Option<&Vec3>) -> Vec3 {
    match limit {
        Some(mu) => [0, 1, 2].map(|i| u[i].max(-mu[i]).min(mu[i])),
        None => u,
    }
}

/// What the integral law does at the tendon-speed limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AntiWindup {
    /// Conditional integration: the integrator holds for a tick when its step would push a
    /// tendon whose command is past the limit further past it (`|u_k| > mu_k` and
    /// `(K(eta) T e)_k` of the same sign as `u_k`); otherwise it integrates.
    Conditional,
    /// No anti-windup: the integrator always integrates (for comparisons).
    Off,
}

impl FuzzyController {
    /// The controller of a gains file on `rules` (the file was checked against the spec by
    /// [`GainsFile::load_for`]).
    pub fn new(rules: RuleBase, gains: &GainsFile) -> Self {
        FuzzyController {
            rules,
            f: gains.f(),
            k: gains.k(),
            g: gains.g(),
            l: gains.l(),
        }
    }

    /// `sum_j w_j L_j r`: the feedforward of the reference input `r` at `eta` (zero
    /// without feedforward).
    pub fn feedforward(&self, eta: &Vec3, r: &[f64]) -> Vec3 {
        let mut u = [0.0; 3];
        if self.l.is_empty() {
            return u;
        }
        self.rules.for_each_weight(eta, |j, wj| {
            if let Some(l) = self.l.get(j) {
                for (k, uk) in u.iter_mut().enumerate() {
                    let lr: f64 = r.iter().enumerate().map(|(c, rc)| l.at(k, c) * rc).sum();
                    *uk += wj * lr;
                }
            }
        });
        u
    }

    /// Whether the law has integral action.
    pub fn integral(&self) -> bool {
        !self.k.is_empty()
    }

    /// One control tick of the PI law with the integrator state `z` (docs/synthesis.md,
    /// "Integral action"): the command `u = sum_j w_j (F_j e + K_j z + G_j eta_r)`, clamped
    /// to `limit` when there is one, then `z += T e` unless [`AntiWindup::Conditional`]
    /// holds it. Returns the clamped command.
    pub fn tick(
        &self,
        (eta, eta_r, r): (&Vec3, &Vec3, &[f64]),
        z: &mut Vec3,
        period: f64,
        limit: Option<&Vec3>,
        anti_windup: AntiWindup,
    ) -> Vec3 {
        let e = [eta[0] - eta_r[0], eta[1] - eta_r[1], eta[2] - eta_r[2]];
        let mut u = [0.0; 3];
        let mut kb = mat3::ZERO; // K(eta) = sum_j w_j K_j
        self.rules.for_each_weight(eta, |j, wj| {
            if let (Some(f), Some(k), Some(g)) = (self.f.get(j), self.k.get(j), self.g.get(j)) {
                let (fe, kz, ge) = (
                    mat3::mul_vec(f, &e),
                    mat3::mul_vec(k, z),
                    mat3::mul_vec(g, eta_r),
                );
                for i in 0..3 {
                    u[i] += wj * (fe[i] + kz[i] + ge[i]);
                }
                kb = mat3::add_scaled(&kb, wj, k);
            }
        });
        let ff = self.feedforward(eta, r);
        let mut u = [0, 1, 2].map(|i| u[i] + ff[i]);
        let dz = e.map(|v| period * v);
        let du = mat3::mul_vec(&kb, &dz);
        let mut winds = false;
        if let Some(mu) = limit {
            for i in 0..3 {
                let past = u[i].abs() > mu[i];
                winds |= past && du[i] != 0.0 && du[i].signum() == u[i].signum();
                u[i] = u[i].clamp(-mu[i], mu[i]);
            }
        }
        if !(winds && anti_windup == AntiWindup::Conditional) {
            *z = [0, 1, 2].map(|i| z[i] + dz[i]);
        }
        u
    }

    /// `u'`, eq. (29), with the feedforward of the reference input `r` when the design has
    /// one (`r` is then read; otherwise ignored).
    pub fn control(&self, eta: &Vec3, eta_r: &Vec3, r: &[f64]) -> Vec3 {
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
        let ff = self.feedforward(eta, r);
        [0, 1, 2].map(|k| u[k] + ff[k])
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
