//! The fuzzy model: local models `B_i = J(eta_i)` (eq. 19) blended by the rule weights
//! into `B~(eta) = sum_i w_i(eta) B_i` (eq. 26), and its fidelity to the Jacobian (eq. 27).

use crate::kinematics::Manipulator;
use crate::kinematics::Workspace;
use crate::mat3::{self, Mat3, Vec3};
use crate::membership::RuleBase;

/// One rule's local model.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalModel {
    /// Term indices `(tx, ty, tz)`.
    pub terms: [usize; 3],
    /// Operating point `eta_i`.
    pub point: Vec3,
    /// `B_i = J(eta_i)`, eq. (19).
    pub b: Mat3,
    /// Tendon lengths at the operating point.
    pub tendons: Vec3,
    /// 2-norm condition number of `B_i`.
    pub condition: f64,
}

/// The fuzzy model of eq. (26).
#[derive(Debug, Clone)]
pub struct FuzzyModel {
    /// The memberships.
    pub rules: RuleBase,
    /// Local models, in rule order.
    pub local: Vec<LocalModel>,
}

/// A local model could not be built: no arc reaches the rule's operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct Unreachable {
    /// Rule index.
    pub rule: usize,
    /// Its operating point.
    pub point: Vec3,
}

impl FuzzyModel {
    /// Builds the local models at every rule's operating point.
    pub fn new(manipulator: &Manipulator, rules: RuleBase) -> Result<Self, Unreachable> {
        let local = (0..rules.len())
            .map(|i| {
                let point = rules.point(i);
                let unreachable = Unreachable { rule: i, point };
                let b = manipulator.jacobian(&point).ok_or(unreachable.clone())?;
                let tendons = manipulator.tendon_lengths(&point).ok_or(unreachable)?;
                Ok(LocalModel {
                    terms: rules.terms_of(i),
                    point,
                    b,
                    tendons,
                    condition: mat3::condition_number(&b),
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(FuzzyModel { rules, local })
    }

    /// Number of rules.
    pub fn len(&self) -> usize {
        self.local.len()
    }

    /// Always false: a rule base has at least one rule.
    pub fn is_empty(&self) -> bool {
        self.local.is_empty()
    }

    /// `B~(eta) = sum_i w_i(eta) B_i`, with the weights written into `w` (one per rule).
    pub fn blend_with(&self, eta: &Vec3, w: &mut [f64]) -> Mat3 {
        self.rules.weights_into(eta, w);
        mat3::weighted_sum(w, self.local.iter().map(|m| &m.b))
    }

    /// `B~(eta)`.
    pub fn blend(&self, eta: &Vec3) -> Mat3 {
        self.blend_with(eta, &mut vec![0.0; self.len()])
    }

    /// The fidelity table of eq. (27) over an `n x n x n` grid of the workspace (end
    /// points included), with the grid's largest partition-of-unity defect.
    pub fn fidelity(&self, manipulator: &Manipulator, workspace: &Workspace, n: usize) -> Fidelity {
        let mut sum = mat3::ZERO;
        let mut max_err = mat3::ZERO;
        let mut unity_defect: f64 = 0.0;
        let mut w = vec![0.0; self.len()];
        let mut count = 0usize;
        let mut skipped = 0usize;
        for eta in workspace.grid(n) {
            let bt = self.blend_with(&eta, &mut w);
            unity_defect = unity_defect.max((w.iter().sum::<f64>() - 1.0).abs());
            let Some(j) = manipulator.jacobian(&eta) else {
                skipped += 1;
                continue;
            };
            for r in 0..3 {
                for c in 0..3 {
                    let e = (j[r][c] - bt[r][c]).abs();
                    sum[r][c] += e;
                    max_err[r][c] = max_err[r][c].max(e);
                }
            }
            count += 1;
        }
        let mae = sum.map(|row| row.map(|s| s / count.max(1) as f64));
        Fidelity {
            grid: n,
            points: count,
            skipped,
            mae,
            max: max_err,
            unity_defect,
        }
    }
}

/// Fidelity of the fuzzy model, eq. (27).
#[derive(Debug, Clone, PartialEq)]
pub struct Fidelity {
    /// Points per axis.
    pub grid: usize,
    /// Grid points evaluated.
    pub points: usize,
    /// Grid points where no arc reaches (not counted; 0 for a validated spec).
    pub skipped: usize,
    /// `beta_mn`: mean absolute error of each entry of `B~` against `J`.
    pub mae: Mat3,
    /// Largest absolute error of each entry.
    pub max: Mat3,
    /// Largest `|sum_i w_i - 1|` on the grid.
    pub unity_defect: f64,
}
