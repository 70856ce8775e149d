//! The memberships of an arm's rules as the prover of several sections takes them: the
//! sigmoids the rule weights are multilinear in, their ranges over a box, and the weights at
//! given sigmoid values (docs/certification.md, "Two or three sections").

use crate::arm::fuzzy::ArmModel;
use crate::interval::Interval;
use crate::membership::Sigmoid;

/// The memberships' sigmoids, the parameters the rule weights are multilinear in: a term's
/// grade is its rise minus its fall (eq. 25 per variable), each a sigmoid of one section's
/// coordinate, and a rule's weight the product of one grade per coordinate of every
/// section.
#[derive(Debug, Clone)]
pub(super) struct Premises {
    /// Each distinct sigmoid: the box coordinate it reads (`3 s + v`) and the sigmoid.
    pub(super) sigmoids: Vec<(usize, Sigmoid)>,
    /// Per rule, per box coordinate, its term's rise and fall as indices into `sigmoids`
    /// (`None`: the constant 1 and 0).
    terms: Vec<Vec<(Option<usize>, Option<usize>)>>,
}

/// The most sigmoids a proof takes: every box is checked at `2^MAX_SIGMOIDS` vertices at
/// most.
pub const MAX_SIGMOIDS: usize = 12;

impl Premises {
    pub(super) fn new(model: &ArmModel) -> Self {
        let mut sigmoids: Vec<(usize, Sigmoid)> = Vec::new();
        let mut index = |k: usize, s: &Option<Sigmoid>| {
            s.as_ref().map(|s| {
                let same =
                    |(j, t): &(usize, Sigmoid)| *j == k && t.at == s.at && t.width == s.width;
                sigmoids.iter().position(same).unwrap_or_else(|| {
                    sigmoids.push((k, *s));
                    sigmoids.len() - 1
                })
            })
        };
        let terms = model
            .local
            .iter()
            .map(|rule| {
                let mut out = Vec::new();
                for (s, t) in rule.terms.iter().enumerate() {
                    let rb = &model.rules[s];
                    for (v, tv) in rb.terms_of(*t).iter().enumerate() {
                        let term = &rb.vars[v].terms[*tv];
                        out.push((index(3 * s + v, &term.rise), index(3 * s + v, &term.fall)));
                    }
                }
                out
            })
            .collect();
        Premises { sigmoids, terms }
    }

    /// The rule weights at the sigmoids' values `theta`.
    pub(super) fn weights(&self, theta: &[Interval]) -> Vec<Interval> {
        let value = |i: Option<usize>, none: f64| i.map_or(Interval::point(none), |i| theta[i]);
        self.terms
            .iter()
            .map(|rule| {
                rule.iter().fold(Interval::point(1.0), |w, (rise, fall)| {
                    w * (value(*rise, 1.0) - value(*fall, 0.0))
                })
            })
            .collect()
    }

    /// Each sigmoid's range over the box `b` (a sigmoid increases).
    pub(super) fn ranges<const N: usize>(&self, b: &[Interval; N]) -> Vec<Interval> {
        self.sigmoids
            .iter()
            .map(|(k, s)| {
                let arg = (b[*k] - Interval::point(s.at)) * Interval::point(s.width).recip();
                crate::interval::logistic(arg)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{Arm, Section};
    use crate::membership::{Partition, RuleBase};

    /// Two sections, 3 x 2 and 2 x 2 terms: weights multilinear in 1 + 1 + 1 + 1 + 1 = 5
    /// distinct sigmoids (x of the first has two terms, y three, and so on).
    fn model() -> ArmModel {
        let sec = |first: f64| Section {
            d: 0.005,
            tendon_angles_deg: vec![first, first + 120.0, first + 240.0],
        };
        let arm = Arm::new(vec![sec(90.0), sec(30.0)]).unwrap();
        let rules = |ny: bool| RuleBase {
            vars: [
                Partition::from_breaks(vec![0.02, 0.05], &[0.035], &[0.004]),
                if ny {
                    Partition::from_breaks(vec![-0.04, 0.0, 0.04], &[-0.02, 0.02], &[0.005, 0.006])
                } else {
                    Partition::from_breaks(vec![-0.02, 0.02], &[0.0], &[0.005])
                },
                Partition::from_breaks(vec![0.075], &[], &[]),
            ],
        };
        ArmModel::new(arm, vec![rules(true), rules(false)]).unwrap()
    }

    /// At the sigmoids' values at a point the weights are the model's own there, and the
    /// weights over a box, from the sigmoids' ranges, enclose those at its points.
    #[test]
    fn the_weights_are_the_models_at_the_sigmoids_values() {
        let m = model();
        let p = Premises::new(&m);
        assert_eq!(p.sigmoids.len(), 1 + 2 + 1 + 1);
        let mut rnd = crate::prove::stream(9);
        for _ in 0..200 {
            let q: [f64; 6] = std::array::from_fn(|k| match k % 3 {
                0 => 0.02 + 0.03 * rnd(),
                1 => -0.04 + 0.08 * rnd(),
                _ => 0.07 + 0.01 * rnd(),
            });
            let theta: Vec<Interval> = p
                .sigmoids
                .iter()
                .map(|(k, sig)| Interval::point(sig.eval(q[*k])))
                .collect();
            let local = [[q[0], q[1], q[2]], [q[3], q[4], q[5]]];
            let want = m.weights_at_local(&local);
            let got = p.weights(&theta);
            for (g, w) in got.iter().zip(&want) {
                assert!((g.mid() - w).abs() < 1e-14, "{g:?} vs {w}");
            }
            let b: [Interval; 6] = std::array::from_fn(|k| Interval::new(q[k] - 1e-3, q[k] + 1e-3));
            let over = p.weights(&p.ranges(&b));
            for (o, w) in over.iter().zip(&want) {
                assert!(o.lo <= *w && *w <= o.hi, "{o:?} misses {w}");
            }
        }
    }
}
