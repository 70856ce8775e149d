//! An arm's `d eta / d m` as a function of its sections' ends, each in the frame of its
//! base (docs/kinematics.md, eqs. K1-K3), written once for any [`Num`]: the enclosures an
//! arm's prover takes over a box of those ends. Property tests check it against
//! [`crate::arm::Arm::jacobian_of_bend`] at random points.
//!
//! Section `t`'s end `q_t = (x, y, z)` gives its bending coordinates `m_t = (l, a, b)` as
//! the paper's section does ([`super::enclose::Kinematics::jacobian`]), its orientation by
//! the rational form `R_t = I + (2 / |q_t|^2)(z [w]x + [w]x^2)`, `w = (-y, x, 0)`
//! ([`crate::kinematics::rotation_of_tip`]), and block `(s, t)` of `d eta / d m` is
//! `R_1 ... R_(t-1) (d q_t / d m_t + [0, d (R_t v) / d a, d (R_t v) / d b])` with `v = sum_(u =
//! t+1..s) R_(t+1) ... R_(u-1) q_u`, the rest of the chain in section `t`'s end frame.

use super::enclose::Arc;
use super::nmat::MatN;
use super::num::Num;
use crate::interval::{Interval, Series};

type V3<T> = [T; 3];
type M3<T> = [[T; 3]; 3];

/// What every box shares: the shape functions' series.
#[derive(Debug, Clone)]
pub struct Chain {
    /// `f0` and its first four derivatives in `x = rho^2`; the same for `s0`.
    f: [Series; 5],
    s: [Series; 5],
}

impl Default for Chain {
    fn default() -> Self {
        Chain {
            f: [0, 1, 2, 3, 4].map(|k| Series::shape(2, k)),
            s: [0, 1, 2, 3, 4].map(|k| Series::shape(1, k)),
        }
    }
}

fn zero<T: Num>() -> T {
    T::constant(Interval::ZERO)
}

fn cross<T: Num>(a: &V3<T>, b: &V3<T>) -> V3<T> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn mul3<T: Num>(a: &M3<T>, b: &M3<T>) -> M3<T> {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j])
    })
}

fn mul_vec<T: Num>(a: &M3<T>, v: &V3<T>) -> V3<T> {
    std::array::from_fn(|i| a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2])
}

fn identity<T: Num>() -> M3<T> {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| T::constant(Interval::point(f64::from(u8::from(i == j)))))
    })
}

/// One section's parts at its end `q`: `m = (l, a, b)`, `d q / d m`, `R`, and the shape
/// functions `(f0, f1, s0, s1)` at `rho^2`.
struct Section<T> {
    m: V3<T>,
    dq: M3<T>,
    rot: M3<T>,
    shape: [T; 4],
}

impl Chain {
    /// Section parts at `q` ([`Arc::of_end`]; NaN where `z <= 0` may hold).
    fn section<T: Num>(&self, q: V3<T>) -> Section<T> {
        let [x, y, z] = q;
        let nan = T::constant(Interval::new(f64::NAN, f64::NAN));
        let Some(arc) = Arc::of_end(q, &self.f, &self.s) else {
            return Section {
                m: [nan; 3],
                dq: [[nan; 3]; 3],
                rot: [[nan; 3]; 3],
                shape: [nan; 4],
            };
        };
        // R = I + (2 / |q|^2)(z K + K^2), K = [w]x for w = (-y, x, 0).
        let k = [[zero(), zero(), x], [zero(), zero(), y], [-x, -y, zero()]];
        let k2 = mul3(&k, &k);
        let sc = (x.sqr() + y.sqr() + z.sqr()).recip().scale(2.0);
        let mut rot = identity();
        for i in 0..3 {
            for j in 0..3 {
                rot[i][j] = rot[i][j] + sc * (z * k[i][j] + k2[i][j]);
            }
        }
        Section {
            m: arc.m,
            dq: arc.dq,
            rot,
            shape: arc.shape,
        }
    }

    /// `d eta / d m` (`N = 3 S`, block lower triangular) at the sections' ends `q` (section
    /// 1's first).
    pub fn jacobian_of_bend<T: Num, const N: usize>(&self, q: &[T; N]) -> MatN<T, N> {
        let count = N / 3;
        let ends: Vec<V3<T>> = (0..count)
            .map(|s| [q[3 * s], q[3 * s + 1], q[3 * s + 2]])
            .collect();
        let parts: Vec<Section<T>> = ends.iter().map(|e| self.section(*e)).collect();
        let mut j = [[zero::<T>(); N]; N];
        // before = R_1 ... R_(t-1).
        let mut before = identity::<T>();
        for t in 0..count {
            let mut v: V3<T> = [zero(); 3];
            // along = R_(t+1) ... R_(u-1), u the section whose block is written.
            let mut along = identity::<T>();
            for s in t..count {
                if s > t {
                    let step = mul_vec(&along, &ends[s]);
                    v = std::array::from_fn(|i| v[i] + step[i]);
                    along = mul3(&along, &parts[s].rot);
                }
                let mut local = parts[t].dq;
                if s > t {
                    let [da, db] = rotation_derivatives(&parts[t], &v);
                    for i in 0..3 {
                        local[i][1] = local[i][1] + da[i];
                        local[i][2] = local[i][2] + db[i];
                    }
                }
                let block = mul3(&before, &local);
                for i in 0..3 {
                    for k in 0..3 {
                        j[3 * s + i][3 * t + k] = block[i][k];
                    }
                }
            }
            before = mul3(&before, &parts[t].rot);
        }
        j
    }
}

/// `d (R v) / d a` and `d (R v) / d b` ([`crate::kinematics::rotation_derivatives`]): with
/// `w = (-b, a, 0)`, `d (R v) / d w_i = s1 w_i (w x v) + s0 (e_i x v) + f1 w_i (w x (w x
/// v)) + f0 (e_i x (w x v) + w x (e_i x v))`, `d/da = d/dw_y`, `d/db = -d/dw_x`.
fn rotation_derivatives<T: Num>(sec: &Section<T>, v: &V3<T>) -> [V3<T>; 2] {
    let [_, a, b] = sec.m;
    let [f0, f1, s0, s1] = sec.shape;
    let w = [-b, a, zero()];
    let wv = cross(&w, v);
    let wwv = cross(&w, &wv);
    let along = |i: usize| -> V3<T> {
        let mut e = [zero::<T>(); 3];
        e[i] = T::constant(Interval::point(1.0));
        let ev = cross(&e, v);
        let p = cross(&e, &wv);
        let q = cross(&w, &ev);
        std::array::from_fn(|r| {
            s1 * w[i] * wv[r] + s0 * ev[r] + f1 * w[i] * wwv[r] + f0 * (p[r] + q[r])
        })
    };
    let (dy, dx) = (along(1), along(0));
    [dy, dx.map(|x| -x)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{Arm, Section as ArmSection};
    use crate::prove::quadratic::Quadratic;
    use crate::prove::stream;

    fn arm(sections: usize) -> Arm {
        let sec = |d: f64, first: f64| ArmSection {
            d,
            tendon_angles_deg: [0.0, 120.0, 240.0].map(|a| first + a).to_vec(),
        };
        Arm::new(
            [0.0, 1.0, 2.0][..sections]
                .iter()
                .map(|s| sec(0.005 - 0.001 * s, 30.0 * s))
                .collect(),
        )
        .unwrap()
    }

    /// Ends in the frames of their bases, each `(x, y, z)` near a bent section of 0.1 m.
    fn end(rnd: &mut impl FnMut() -> f64) -> [f64; 3] {
        [
            0.01 + 0.04 * rnd(),
            -0.04 + 0.08 * rnd(),
            0.06 + 0.03 * rnd(),
        ]
    }

    #[test]
    fn the_chain_matches_the_arms_own_jacobian() {
        let mut rnd = stream(3);
        let chain = Chain::default();
        for _ in 0..100 {
            let (a2, a3) = (arm(2), arm(3));
            let q2: [f64; 6] = {
                let (e1, e2) = (end(&mut rnd), end(&mut rnd));
                [e1[0], e1[1], e1[2], e2[0], e2[1], e2[2]]
            };
            let mut q3 = [0.0; 9];
            for s in 0..3 {
                let e = end(&mut rnd);
                q3[3 * s..3 * s + 3].copy_from_slice(&e);
            }
            check(&chain, &a2, &q2);
            check(&chain, &a3, &q3);
        }
    }

    fn check<const N: usize>(chain: &Chain, arm: &Arm, q: &[f64; N]) {
        let ends: Vec<[f64; 3]> = q.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        let m: Vec<[f64; 3]> = ends
            .iter()
            .map(|e| crate::kinematics::bend_of_tip(e).unwrap())
            .collect();
        let want = arm.jacobian_of_bend(&m);
        let got = chain.jacobian_of_bend(&q.map(Interval::point));
        for r in 0..N {
            for c in 0..N {
                let g = got[r][c];
                let w = want.at(r, c);
                assert!(
                    (g.mid() - w).abs() <= 1e-12 * (1.0 + w.abs()) && g.rad() < 1e-9,
                    "({r}, {c}): {g:?} vs {w}"
                );
            }
        }
        // The model over a small box about q encloses the values at its points.
        let h = 2e-4;
        let (lo, hi) = (q.map(|v| v - h), q.map(|v| v + h));
        let model = chain.jacobian_of_bend(&Quadratic::<N>::variables(lo, *q, hi));
        let p: [f64; N] = std::array::from_fn(|k| q[k] + h * if k % 2 == 0 { 0.7 } else { -0.4 });
        let exact = chain.jacobian_of_bend(&p.map(Interval::point));
        let t: [Interval; N] =
            std::array::from_fn(|k| Interval::point(p[k]) - Interval::point(q[k]));
        for r in 0..N {
            for c in 0..N {
                assert!(model[r][c].at(&t).encloses(exact[r][c]), "({r}, {c})");
            }
        }
    }
}
