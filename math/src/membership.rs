//! Sigmoid membership functions, eqs. (20)-(25).
//!
//! Each task variable `v` in `(x, y, z)` has a list of operating values and one fuzzy term
//! per value. A term is a difference of two logistic sigmoids,
//!
//! ```text
//! mu(v) = S_rise(v) - S_fall(v),   S(v) = 1 / (1 + exp(-(v - at) / width)),
//! ```
//!
//! where a missing `rise` stands for 1 and a missing `fall` for 0. The *partition* form
//! of the spec (break points `b` and widths `w` between adjacent terms) gives term `t` a
//! rise at `b[t-1]` and a fall at `b[t]`, so the terms telescope to exactly 1: the first
//! term is eq. (20)/(22), the last eq. (21)/(23), a middle term eq. (24). The rules are
//! the Cartesian product of the terms, `x` outermost and `z` innermost (the paper's rule
//! numbering), and a rule's weight is the product of its terms, eq. (25).

use crate::mat3::Vec3;

/// Logistic sigmoid `1 / (1 + exp(-(v - at)/width))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sigmoid {
    /// Break point: where the sigmoid is 1/2.
    pub at: f64,
    /// Width (> 0): the sigmoid goes from 0.27 to 0.73 over `at -/+ width`.
    pub width: f64,
}

impl Sigmoid {
    /// Evaluates the sigmoid; never overflows (the exponent is always non-positive).
    pub fn eval(&self, v: f64) -> f64 {
        logistic((v - self.at) / self.width)
    }
}

/// `1 / (1 + exp(-s))`, evaluated with a non-positive exponent on both sides of 0.
pub fn logistic(s: f64) -> f64 {
    if s >= 0.0 {
        1.0 / (1.0 + (-s).exp())
    } else {
        let e = s.exp();
        e / (1.0 + e)
    }
}

/// One fuzzy term: `rise(v) - fall(v)`, a missing rise meaning 1 and a missing fall 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Term {
    /// Rising edge, or `None` for a term that is 1 on the left.
    pub rise: Option<Sigmoid>,
    /// Falling edge, or `None` for a term that is 1 on the right.
    pub fall: Option<Sigmoid>,
}

impl Term {
    /// The grade of membership at `v`.
    pub fn eval(&self, v: f64) -> f64 {
        let up = self.rise.map_or(1.0, |s| s.eval(v));
        let down = self.fall.map_or(0.0, |s| s.eval(v));
        up - down
    }
}

/// The fuzzy terms of one task variable: one term per operating value.
#[derive(Debug, Clone, PartialEq)]
pub struct Partition {
    /// Operating values, strictly increasing.
    pub values: Vec<f64>,
    /// One term per operating value.
    pub terms: Vec<Term>,
}

impl Partition {
    /// The partition form: term `t` rises at `breaks[t-1]` and falls at `breaks[t]`.
    /// `breaks` and `widths` have one entry fewer than `values`.
    pub fn from_breaks(values: Vec<f64>, breaks: &[f64], widths: &[f64]) -> Self {
        let edge = |t: usize| Sigmoid {
            at: breaks[t],
            width: widths[t],
        };
        let n = values.len();
        let terms = (0..n)
            .map(|t| Term {
                rise: (t > 0).then(|| edge(t - 1)),
                fall: (t + 1 < n).then(|| edge(t)),
            })
            .collect();
        Partition { values, terms }
    }

    /// Whether the terms telescope to exactly 1 at every `v` (in exact arithmetic): the
    /// first has no rise, the last no fall, and each term's fall is the next one's rise.
    /// The partition form always does; explicit terms may not.
    pub fn telescopes(&self) -> bool {
        let (Some(first), Some(last)) = (self.terms.first(), self.terms.last()) else {
            return false;
        };
        first.rise.is_none()
            && last.fall.is_none()
            && self.terms.windows(2).all(|p| match (p[0].fall, p[1].rise) {
                (Some(a), Some(b)) => a == b,
                _ => false,
            })
    }

    /// Whether the variable is a premise variable (has more than one term).
    pub fn is_premise(&self) -> bool {
        self.terms.len() > 1
    }

    /// Grades of membership of every term at `v`.
    pub fn eval(&self, v: f64) -> impl Iterator<Item = f64> + '_ {
        self.terms.iter().map(move |t| t.eval(v))
    }
}

/// Names of the task variables, in order.
pub const VARIABLES: [&str; 3] = ["x", "y", "z"];

/// The rule base: per-variable partitions and their Cartesian product.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleBase {
    /// Partitions of x, y and z.
    pub vars: [Partition; 3],
}

impl RuleBase {
    /// Number of rules: the product of the term counts.
    pub fn len(&self) -> usize {
        self.vars.iter().map(|p| p.terms.len()).product()
    }

    /// Always false: every variable has at least one term.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether the rule weights sum to exactly 1 at every point (in exact arithmetic):
    /// every variable's terms telescope ([`Partition::telescopes`]).
    pub fn is_partition_of_unity(&self) -> bool {
        self.vars.iter().all(Partition::telescopes)
    }

    /// Term indices `(tx, ty, tz)` of rule `i` (x outermost, z innermost).
    pub fn terms_of(&self, i: usize) -> [usize; 3] {
        let nz = self.vars[2].terms.len();
        let ny = self.vars[1].terms.len();
        [i / (ny * nz), (i / nz) % ny, i % nz]
    }

    /// Operating point of rule `i`.
    pub fn point(&self, i: usize) -> Vec3 {
        let t = self.terms_of(i);
        [0, 1, 2].map(|v| self.vars[v].values[t[v]])
    }

    /// Calls `visit(i, w_i(eta))` for every rule in order, eq. (25); allocates nothing.
    pub fn for_each_weight(&self, eta: &Vec3, mut visit: impl FnMut(usize, f64)) {
        let mut grades: [[f64; MAX_TERMS]; 3] = [[0.0; MAX_TERMS]; 3];
        for v in 0..3 {
            for (g, mu) in grades[v].iter_mut().zip(self.vars[v].eval(eta[v])) {
                *g = mu;
            }
        }
        let ny = self.vars[1].terms.len();
        let nz = self.vars[2].terms.len();
        for i in 0..self.len() {
            let (tx, ty, tz) = (i / (ny * nz), (i / nz) % ny, i % nz);
            visit(i, grades[0][tx] * grades[1][ty] * grades[2][tz]);
        }
    }

    /// Rule weights `w_i(eta)`, eq. (25), written into `out` (length [`RuleBase::len`]).
    pub fn weights_into(&self, eta: &Vec3, out: &mut [f64]) {
        self.for_each_weight(eta, |i, w| {
            if let Some(slot) = out.get_mut(i) {
                *slot = w;
            }
        });
    }

    /// Rule weights `w_i(eta)`, eq. (25).
    pub fn weights(&self, eta: &Vec3) -> Vec<f64> {
        let mut w = vec![0.0; self.len()];
        self.weights_into(eta, &mut w);
        w
    }
}

/// The most terms one variable may have.
pub const MAX_TERMS: usize = 64;

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's memberships, eqs. (20)-(25), with eqs. (23) and (24) attached to the
    /// terms they are high on (docs/conventions.md, erratum 2).
    fn paper() -> RuleBase {
        RuleBase {
            vars: [
                Partition::from_breaks(vec![0.015, 0.075], &[0.045], &[0.0045]),
                Partition::from_breaks(vec![-0.075, 0.0, 0.075], &[-0.03, 0.03], &[0.0075, 0.0075]),
                Partition::from_breaks(vec![0.075], &[], &[]),
            ],
        }
    }

    /// The partition form sums to one; terms whose edges do not meet, or a first term that
    /// rises, do not.
    #[test]
    fn partitions_telescope_and_loose_terms_do_not() {
        let rb = paper();
        assert!(rb.is_partition_of_unity());
        for eta in [[0.02, -0.05, 0.08], [0.045, 0.03, 0.1], [0.07, 0.074, 0.02]] {
            let sum: f64 = rb.weights(&eta).iter().sum();
            assert!((sum - 1.0).abs() < 1e-12, "{sum}");
        }
        let mut loose = paper();
        loose.vars[0].terms[1].rise = Some(Sigmoid {
            at: 0.046,
            width: 0.0045,
        });
        assert!(!loose.is_partition_of_unity());
        let mut rising = paper();
        rising.vars[1].terms[0].rise = Some(Sigmoid {
            at: -0.08,
            width: 0.001,
        });
        assert!(!rising.is_partition_of_unity());
    }

    #[test]
    fn reproduces_printed_equations() {
        let rb = paper();
        let s = |v: f64| 1.0 / (1.0 + (-v).exp());
        for &(x, y) in &[(0.02, -0.05), (0.05, 0.01), (0.07, 0.06), (0.045, -0.03)] {
            let mu1x = 1.0 - s((x - 0.045) / 0.0045); // (20)
            let mu4x = 1.0 - mu1x; // (21)
            let mu1y = 1.0 - s((y + 0.03) / 0.0075); // (22)
            let mu_high = s((y - 0.03) / 0.0075); // (23): high for y > 0.03
            let mu_mid = 1.0 - mu1y - mu_high; // (24): the bump around 0
            let expect = [
                mu1x * mu1y,
                mu1x * mu_mid,
                mu1x * mu_high,
                mu4x * mu1y,
                mu4x * mu_mid,
                mu4x * mu_high,
            ];
            let w = rb.weights(&[x, y, 0.1]);
            for i in 0..6 {
                assert!(
                    (w[i] - expect[i]).abs() < 1e-15,
                    "rule {i}: {} vs {}",
                    w[i],
                    expect[i]
                );
            }
        }
    }

    #[test]
    fn rule_numbering_follows_the_paper() {
        let rb = paper();
        assert_eq!(rb.len(), 6);
        assert_eq!(rb.point(0), [0.015, -0.075, 0.075]);
        assert_eq!(rb.point(2), [0.015, 0.075, 0.075]);
        assert_eq!(rb.point(3), [0.075, -0.075, 0.075]);
        assert_eq!(rb.point(5), [0.075, 0.075, 0.075]);
    }

    #[test]
    fn logistic_never_overflows() {
        assert_eq!(logistic(-1e308), 0.0);
        assert_eq!(logistic(1e308), 1.0);
        assert_eq!(logistic(0.0), 0.5);
        assert!((logistic(-800.0)).is_finite());
        assert!((logistic(3.0) + logistic(-3.0) - 1.0).abs() <= f64::EPSILON);
    }
}
