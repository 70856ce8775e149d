//! The fuzzy model of any arm (docs/kinematics.md, "The fuzzy model of any arm"): each
//! section's memberships act on its end's coordinates in the frame of its base, exactly as
//! the paper's act on `x, y, z` for one section; the rules are the products of the
//! sections' rules (section 1 outermost), and each rule's local model is `B_i = J(eta_i)`
//! (`3 S` x tendons) at the operating point whose local coordinates are the rule's values.
//! `B~(eta) = sum_i w_i(eta) B_i` and its fidelity to `J(eta)` (eq. 27) follow.

use super::Arm;
use crate::dense::Matrix;
use crate::kinematics::Workspace;
use crate::mat3::Vec3;
use crate::membership::RuleBase;

/// Most rules a model of any arm may have (the product over its sections), checked before
/// any local model is built.
pub const MAX_RULES: usize = 4096;

/// One product rule's local model.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmLocal {
    /// The rule of each section's rule base.
    pub terms: Vec<usize>,
    /// Every section end's operating point in the frame of its base.
    pub local: Vec<Vec3>,
    /// The operating point `eta_i` (`3 S`, base frame).
    pub point: Vec<f64>,
    /// `B_i = J(eta_i)`.
    pub b: Matrix,
    /// Tendon lengths at the operating point.
    pub tendons: Vec<f64>,
}

/// The fuzzy model of an arm.
#[derive(Debug, Clone)]
pub struct ArmModel {
    /// The arm.
    pub arm: Arm,
    /// One rule base per section, on its local coordinates.
    pub rules: Vec<RuleBase>,
    /// Local models, in product-rule order.
    pub local: Vec<ArmLocal>,
}

/// Why a model cannot be built.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelError {
    /// Not one rule base per section.
    Sections {
        /// Sections of the arm.
        arm: usize,
        /// Rule bases given.
        rules: usize,
    },
    /// More than [`MAX_RULES`] rules.
    TooManyRules(usize),
    /// No arc reaches a rule's operating point.
    Unreachable {
        /// The product rule.
        rule: usize,
        /// Its operating point in the sections' local coordinates.
        local: Vec<Vec3>,
    },
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ModelError::Sections { arm, rules } => {
                write!(
                    f,
                    "expected one rule base per section ({arm}), found {rules}"
                )
            }
            ModelError::TooManyRules(n) => {
                write!(f, "expected at most {MAX_RULES} rules, found {n}")
            }
            ModelError::Unreachable { rule, local } => write!(
                f,
                "rule {}: no constant-curvature arc reaches its operating point {local:?}",
                rule + 1
            ),
        }
    }
}

impl std::error::Error for ModelError {}

/// What the fidelity of a model (eq. 27) measured on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmFidelity {
    /// Points per axis of each section's local box.
    pub grid: usize,
    /// Points evaluated.
    pub points: usize,
    /// Points where no arc reaches (not counted).
    pub skipped: usize,
    /// Mean absolute error of each entry of `B~` against `J`.
    pub mae: Matrix,
    /// Largest absolute error of each entry.
    pub max: Matrix,
    /// Largest `|sum_i w_i - 1|`.
    pub unity_defect: f64,
}

/// The rule index of each section for product rule `i` (section 1 outermost).
fn split(counts: &[usize], mut i: usize) -> Vec<usize> {
    let mut out = vec![0; counts.len()];
    for (slot, n) in out.iter_mut().zip(counts).rev() {
        *slot = i % n;
        i /= n;
    }
    out
}

/// Point `k` of the product of one grid per section (section 1 outermost): each section's
/// end at its grid's point of `k`'s digits. `grids` must be non-empty lists.
pub fn product_point(grids: &[Vec<Vec3>], k: usize) -> Vec<Vec3> {
    let counts: Vec<usize> = grids.iter().map(Vec::len).collect();
    split(&counts, k)
        .iter()
        .zip(grids)
        .map(|(i, g)| g[*i])
        .collect()
}

impl ArmModel {
    /// The model of `arm` with one rule base per section; refuses more than [`MAX_RULES`]
    /// rules before building any local model.
    pub fn new(arm: Arm, rules: Vec<RuleBase>) -> Result<Self, ModelError> {
        let sections = arm.sections().len();
        if rules.len() != sections {
            return Err(ModelError::Sections {
                arm: sections,
                rules: rules.len(),
            });
        }
        let counts: Vec<usize> = rules.iter().map(RuleBase::len).collect();
        let total = counts.iter().try_fold(1usize, |a, n| a.checked_mul(*n));
        let total = match total {
            Some(t) if t <= MAX_RULES => t,
            _ => return Err(ModelError::TooManyRules(total.unwrap_or(usize::MAX))),
        };
        let local = (0..total)
            .map(|i| {
                let terms = split(&counts, i);
                let local: Vec<Vec3> = terms.iter().zip(&rules).map(|(t, r)| r.point(*t)).collect();
                let unreachable = || ModelError::Unreachable {
                    rule: i,
                    local: local.clone(),
                };
                let point = arm.from_local_ends(&local).ok_or_else(unreachable)?;
                let b = arm.jacobian(&point).ok_or_else(unreachable)?;
                let tendons = arm.tendon_lengths(&point).ok_or_else(unreachable)?;
                Ok(ArmLocal {
                    terms,
                    local,
                    point,
                    b,
                    tendons,
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(ArmModel { arm, rules, local })
    }

    /// Number of rules.
    pub fn len(&self) -> usize {
        self.local.len()
    }

    /// Always false: every rule base has a rule.
    pub fn is_empty(&self) -> bool {
        self.local.is_empty()
    }

    /// The rule weights at the local coordinates `local` (one end per section): the
    /// products of each section's weights (eq. 25 per section).
    pub fn weights_at_local(&self, local: &[Vec3]) -> Vec<f64> {
        let per: Vec<Vec<f64>> = self
            .rules
            .iter()
            .zip(local)
            .map(|(r, e)| r.weights(e))
            .collect();
        self.local
            .iter()
            .map(|m| m.terms.iter().zip(&per).map(|(t, w)| w[*t]).product())
            .collect()
    }

    /// The rule weights at `eta`; `None` where no arc reaches one section's end.
    pub fn weights(&self, eta: &[f64]) -> Option<Vec<f64>> {
        Some(self.weights_at_local(&self.arm.local_ends(eta)?))
    }

    /// `B~ = sum_i w_i B_i` for weights `w`.
    pub fn blend_weights(&self, w: &[f64]) -> Matrix {
        let (rows, cols) = (self.arm.state_dim(), self.arm.tendons());
        Matrix::from_fn(rows, cols, |r, c| {
            w.iter()
                .zip(&self.local)
                .map(|(wi, m)| wi * m.b.at(r, c))
                .sum()
        })
    }

    /// `B~(eta)`; `None` where no arc reaches one section's end.
    pub fn blend(&self, eta: &[f64]) -> Option<Matrix> {
        Some(self.blend_weights(&self.weights(eta)?))
    }

    /// The fidelity table of eq. (27) on the product of an `n^3` grid of each section's
    /// local box `boxes[s]` (end points included): `n^(3 S)` points. Refuses (`None`) more
    /// than `max_work` rule-weight evaluations (`n^(3 S)` times the rules).
    pub fn fidelity(&self, boxes: &[Workspace], n: usize, max_work: f64) -> Option<ArmFidelity> {
        let s = self.arm.sections().len();
        let points = (n as f64).powi(3 * s as i32);
        if boxes.len() != s || n == 0 || !(points * self.len() as f64 <= max_work) {
            return None;
        }
        let (rows, cols) = (self.arm.state_dim(), self.arm.tendons());
        let (mut sum, mut max) = (vec![0.0; rows * cols], vec![0.0f64; rows * cols]);
        let grids: Vec<Vec<Vec3>> = boxes.iter().map(|b| b.grid(n).collect()).collect();
        let (mut evaluated, mut skipped, mut unity_defect) = (0usize, 0usize, 0.0f64);
        for k in 0..grids.iter().map(Vec::len).product::<usize>() {
            let local = product_point(&grids, k);
            let w = self.weights_at_local(&local);
            unity_defect = unity_defect.max((w.iter().sum::<f64>() - 1.0).abs());
            let Some(j) = self
                .arm
                .from_local_ends(&local)
                .and_then(|e| self.arm.jacobian(&e))
            else {
                skipped += 1;
                continue;
            };
            let bt = self.blend_weights(&w);
            for (e, (su, mx)) in sum.iter_mut().zip(max.iter_mut()).enumerate() {
                let d = (j.as_slice()[e] - bt.as_slice()[e]).abs();
                *su += d;
                *mx = mx.max(d);
            }
            evaluated += 1;
        }
        let mean = evaluated.max(1) as f64;
        Some(ArmFidelity {
            grid: n,
            points: evaluated,
            skipped,
            mae: Matrix::from_fn(rows, cols, |r, c| sum[r * cols + c] / mean),
            max: Matrix::from_fn(rows, cols, |r, c| max[r * cols + c]),
            unity_defect,
        })
    }
}
