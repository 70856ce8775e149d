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
