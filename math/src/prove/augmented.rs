//! The integrator's part of the reduced conditions, for designs with integral action
//! (docs/certification.md, "The prover"; the augmented loop of docs/synthesis.md).
//!
//! With `xi = [e; z]`, `X = [[X11, X12], [X21, X22]]` and the blended law `[F K]`, only the
//! `e` rows of `A X = [[B M_e, B M_z], [X11, X12]]` vary over the workspace (`M_e = F X11 +
//! K X21`, `M_z = F X12 + K X22`, `B = J(eta) + D_k`). Each condition is reduced to a 3 x 3
//! matrix in `e` by a Schur complement on its constant part:
//!
//! - Theorem 1, `R <= 0` (6 x 6, [`super::reduced`]): `R_zz = 2 He(X12) + (2 + eps2) I + 4
//!   alpha X22` is constant, so `-R > 0` exactly when `Q = -R_zz > 0` and `-R_ee - R_ez Q^-1
//!   R_ez' > 0`, with `R_ez = 2 B M_z + 2 X11 + 4 alpha X12` and `R_ee` the P design's
//!   matrix with `X11` for `X`.
//! - Sampled data, `[[W, 2Y], [2Y', W]] > 0` with `Y = X + T A X`, `W = 2X - eps2 I` (12 x
//!   12): only the first three rows and columns vary. With `S0` the constant rest (9 x 9, in
//!   the order `z`, second `e`, second `z`) and `c = [W_ez, 2 Y_ee, 2 Y_ez]` the varying
//!   rows outside their own block, the condition is `S0 > 0` and `W_ee - c S0^-1 c' > 0`.
//!
//! No constant inverse is enclosed: with a float `L_S` such that `L_S S L_S' = I + E`,
//! `||E||_F <= e < 1` (which proves `S > 0`), `S^-1 = L_S' (I + E)^-1 L_S <= gamma L_S' L_S`
//! with `gamma = 1 / (1 - e)`, so `c S^-1 c' <= gamma (c L_S') (c L_S')'`: the reduced
//! matrix is bounded below by one with `gamma (c L_S') (c L_S')'` subtracted, and that one
//! being positive definite proves the condition ([`whitening`]).

#![allow(clippy::needless_range_loop)] // block loops read as the math does

use super::imat::{self, IMat3, M3};
use super::num::Num;
use super::reduced::{NotReducible, eye, norm_bound};
use crate::dense::Dense;
use crate::interval::Interval;
use crate::lmi::Problem;
use crate::mat3::{self, Mat3};

/// The right factors `P_i` whose closed-loop products `L B P_i` the conditions need (`L`
/// the congruence of `X11`, [`super::reduced::Reduced::congruence`]): `M_e L'`, `M_z
/// L_Q'`, and with a sample rate `M_e L_S11'` and `M_e L_S21' + M_z L_S22'` (the varying
/// blocks of `c L_S'`). A P design has the first only (`F X L'`).
#[derive(Debug, Clone, Copy)]
pub struct Factors<T> {
    /// The factors; the first `len` are used.
    pub m: [M3<T>; MAX_FACTORS],
    /// How many there are.
    pub len: usize,
}

/// The most right factors a design needs.
pub const MAX_FACTORS: usize = 4;

impl<T: Num> Factors<T> {
    /// One factor.
    pub fn one(m: M3<T>) -> Self {
        let zero = [[T::constant(Interval::ZERO); 3]; 3];
        let mut out = Factors {
            m: [zero; MAX_FACTORS],
            len: 1,
        };
        out.m[0] = m;
        out
    }

    /// Appends a factor.
    fn push(&mut self, m: M3<T>) {
        self.m[self.len] = m;
        self.len += 1;
    }

    /// The used factors.
    pub fn as_slice(&self) -> &[M3<T>] {
        &self.m[..self.len]
    }
}

/// What every box shares for the integrator's part, enclosed once.
#[derive(Debug, Clone)]
pub struct Augmented {
    /// `X11`, `X12`, `X21`, `X22`.
    x: [Mat3; 4],
    /// `L_Q'` for `Q = -R_zz`, and its `gamma`.
    lq_t: Mat3,
    gamma_q: Interval,
    /// `L (2 X11 + 4 alpha X12) L_Q'`: the constant part of `L R_ez L_Q'`.
    y0: IMat3,
    sampled: Option<Sampled>,
}

/// The sampled-data condition's constants.
#[derive(Debug, Clone)]
struct Sampled {
    t: Interval,
    gamma: Interval,
    /// `L_S11'`, `L_S21'`, `L_S22'` (blocks of `L_S`, lower triangular).
    ls_t: [Mat3; 3],
    /// `V0 = L c0 L_S'` by blocks, `c0 = [W_ez, 2 X11, 2 X12]` the constant part of `c`.
    v0: [IMat3; 3],
    /// `L W_ee L' - gamma V0 V0'`.
    r0: IMat3,
}

/// An interval matrix as rows.
pub(super) type Rows = Vec<Vec<Interval>>;

pub(super) fn rows_mul(a: &[Vec<Interval>], b: &[Vec<Interval>]) -> Rows {
    let cols = b.first().map_or(0, Vec::len);
    a.iter()
        .map(|row| {
            (0..cols)
                .map(|j| {
                    row.iter()
                        .zip(b)
                        .fold(Interval::ZERO, |acc, (x, brow)| acc + *x * brow[j])
                })
                .collect()
        })
        .collect()
}

pub(super) fn rows_transpose(a: &[Vec<Interval>]) -> Rows {
    let cols = a.first().map_or(0, Vec::len);
    (0..cols)
        .map(|j| a.iter().map(|row| row[j]).collect())
        .collect()
}

pub(super) fn rows_point(a: &[Vec<f64>]) -> Rows {
    a.iter()
        .map(|row| row.iter().map(|v| Interval::point(*v)).collect())
        .collect()
}

/// The 3 x 3 block at block position `(br, bc)`.
fn block(a: &[Vec<Interval>], br: usize, bc: usize) -> IMat3 {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| a[3 * br + r][3 * bc + c]))
}

/// Rows from a grid of 3 x 3 blocks.
fn from_blocks(b: &[Vec<IMat3>]) -> Rows {
    let mut out = Vec::with_capacity(3 * b.len());
    for brow in b {
        for r in 0..3 {
            out.push(brow.iter().flat_map(|m| m[r]).collect());
        }
    }
    out
}

/// For a symmetric interval matrix `s` (its members symmetric): a float `L` and `gamma` such
/// that every member is positive definite and `S^-1 <= gamma L' L` (see the module docs);
/// `None` when that is not proved. `L` is the inverse of the float Cholesky factor of the
/// midpoints.
pub fn whitening(s: &[Vec<Interval>]) -> Option<(Vec<Vec<f64>>, Interval)> {
    let mid: Vec<Vec<f64>> = s
        .iter()
        .map(|r| r.iter().map(|v| v.mid()).collect())
        .collect();
    let l = super::reduced::lower_inverse_n(&super::reduced::cholesky_n(&mid)?)?;
    let lp = rows_point(&l);
    let st = rows_mul(&rows_mul(&lp, s), &rows_transpose(&lp));
    let mut e2 = Interval::ZERO;
    for (i, row) in st.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let d = *v - Interval::point(if i == j { 1.0 } else { 0.0 });
            e2 = e2 + Interval::point(d.mag()).sqr();
        }
    }
    let e = e2.sqrt().hi;
    if !(e < 1.0) {
        return None;
    }
    // 1 / (1 - e), rounded up.
    let gamma = (Interval::point(1.0) - Interval::point(e)).recip().hi;
    Some((l, Interval::point(gamma)))
}

/// Whether `x - diag(floor)` is positive definite (proved, [`whitening`]).
pub fn at_least(x: &Dense, floor: &[f64]) -> bool {
    let n = x.rows();
    if x.cols() != n || floor.len() != n {
        return false;
    }
    let shifted: Rows = (0..n)
        .map(|r| {
            (0..n)
                .map(|c| {
                    let v = Interval::point(x.at(r, c));
                    if r == c {
                        v - Interval::point(floor[r])
                    } else {
                        v
                    }
                })
                .collect()
        })
        .collect();
    whitening(&shifted).is_some()
}

impl Augmented {
    /// The constants for the 6 x 6 `x` and the float congruence `l` of its `X11`.
    pub fn new(problem: &Problem, x: &Dense, l: &Mat3) -> Result<Self, NotReducible> {
        let xb = [(0, 0), (0, 3), (3, 0), (3, 3)].map(|(r, c)| x.block3(r, c));
        let [x11, x12, _, x22] = xb.map(|m| imat::point(&m));
        let eps2 = Interval::point(problem.eps2);
        let decay4 = Interval::point(4.0 * problem.decay);
        let times = |m: &IMat3, s: Interval| m.map(|row| row.map(|v| v * s));
        // Q = -(2 He(X12) + (2 + eps2) I + 4 alpha X22).
        let r_zz = imat::add(
            &imat::add(&imat::scale(&imat::he(&x12), 2.0), &eye(eps2 + 2.0)),
            &times(&x22, decay4),
        );
        let q = imat::scale(&r_zz, -1.0);
        let (lq, gamma_q) = whitening(&rows_of(&q)).ok_or(NotReducible(
            "Theorem 1's integrator block is not negative definite",
        ))?;
        let lq_t = mat3::transpose(&block_f(&lq, 0, 0));
        let lp = imat::point(l);
        let y0 = imat::mul(
            &imat::mul(
                &lp,
                &imat::add(&imat::scale(&x11, 2.0), &times(&x12, decay4)),
            ),
            &imat::point(&lq_t),
        );
        let sampled = match problem.sample_period {
            Some(t) => Some(Sampled::new(x, l, eps2, Interval::point(t))?),
            None => None,
        };
        Ok(Augmented {
            x: xb,
            lq_t,
            gamma_q,
            y0,
            sampled,
        })
    }

    /// The right factors for the blended gains `f`, `k` (see [`Factors`]); `l_t` is `L'`.
    pub fn factors<T: Num>(&self, f: &M3<T>, k: &M3<T>, l_t: &Mat3) -> Factors<T> {
        let [x11, x12, x21, x22] = &self.x;
        let m_e = imat::add(
            &imat::mul_point_right(f, x11),
            &imat::mul_point_right(k, x21),
        );
        let m_z = imat::add(
            &imat::mul_point_right(f, x12),
            &imat::mul_point_right(k, x22),
        );
        let mut out = Factors::one(imat::mul_point_right(&m_e, l_t));
        out.push(imat::mul_point_right(&m_z, &self.lq_t));
        if let Some(s) = &self.sampled {
            out.push(imat::mul_point_right(&m_e, &s.ls_t[0]));
            out.push(imat::add(
                &imat::mul_point_right(&m_e, &s.ls_t[1]),
                &imat::mul_point_right(&m_z, &s.ls_t[2]),
            ));
        }
        out
    }

    /// `Y = L R_ez L_Q' = Y0 + 2 L B M_z L_Q'`, from the products `lb` (`lb[i] = L B P_i`).
    fn y<T: Num>(&self, lb: &[M3<T>]) -> M3<T> {
        imat::add(&imat::constant(&self.y0), &imat::scale(&lb[1], 2.0))
    }

    /// Theorem 1's reduced matrix: the `e` block's `t1` (after the congruence, negated)
    /// lowered by `gamma_Q Y Y'`.
    pub fn theorem1<T: Num>(&self, t1: &M3<T>, lb: &[M3<T>]) -> M3<T> {
        let y = self.y(lb);
        let yy = imat::mul(&y, &imat::transpose(&y));
        imat::sub(t1, &yy.map(|row| row.map(|v| v.mul_const(self.gamma_q))))
    }

    /// The sampled-data condition's reduced matrix, `L W_ee L' - gamma V V'` with `V = V0 +
    /// T V1`, `V1 = [0, 2 lb[2], 2 lb[3]]`: `r0 - gamma (T He(V1 V0') + T^2 V1 V1')`.
    pub fn sampled<T: Num>(&self, lb: &[M3<T>]) -> Option<M3<T>> {
        let s = self.sampled.as_ref()?;
        let v1 = [imat::scale(&lb[2], 2.0), imat::scale(&lb[3], 2.0)];
        let mut lin = [[T::constant(Interval::ZERO); 3]; 3];
        let mut quad = lin;
        for (v, v0) in v1.iter().zip(&s.v0[1..]) {
            lin = imat::add(&lin, &imat::mul_const_right(v, &imat::transpose(v0)));
            quad = imat::add(&quad, &imat::mul(v, &imat::transpose(v)));
        }
        let varying = imat::add(
            &imat::he(&lin).map(|row| row.map(|v| v.mul_const(s.t * s.gamma))),
            &quad.map(|row| row.map(|v| v.mul_const(s.t.sqr() * s.gamma))),
        );
        Some(imat::sub(&imat::constant(&s.r0), &varying))
    }

    /// For a norm-bound model error `||dJ||_2 <= delta` (`l_norm` bounds `||L||`): what it
    /// can take from Theorem 1's reduced matrix through `Y` (`dY = 2 L dJ M_z L_Q'`, `||dY||
    /// <= k = 2 ||L|| delta ||P_1||`: `gamma_Q (2 ||Y|| k + k^2)`), and from the sampled-data
    /// one (`dV = 2 T L dJ [0, P_2, P_3]`, `||dV|| <= k`: `gamma (2 ||V|| k + k^2)`). Rounded
    /// up.
    pub fn ball_losses<T: Num>(
        &self,
        delta: Interval,
        l_norm: Interval,
        p: &[M3<T>],
        lb: &[M3<T>],
    ) -> (f64, f64) {
        let loss = |gamma: Interval, v: Interval, k: Interval| gamma * (v * k * 2.0 + k.sqr());
        let k1 = l_norm * delta * norm_bound(&p[1]) * 2.0;
        let s1 = loss(self.gamma_q, Interval::point(norm_bound(&self.y(lb))), k1);
        let s2 = match &self.sampled {
            Some(s) => {
                let k2 = l_norm
                    * delta
                    * s.t
                    * (Interval::point(norm_bound(&p[2])) + norm_bound(&p[3]))
                    * 2.0;
                let v = [
                    imat::constant::<T>(&s.v0[0]),
                    imat::add(
                        &imat::constant(&s.v0[1]),
                        &imat::scale(&lb[2], 2.0).map(|r| r.map(|x| x.mul_const(s.t))),
                    ),
                    imat::add(
                        &imat::constant(&s.v0[2]),
                        &imat::scale(&lb[3], 2.0).map(|r| r.map(|x| x.mul_const(s.t))),
                    ),
                ];
                let v_norm = v.iter().fold(Interval::ZERO, |acc, b| {
                    acc + Interval::point(norm_bound(b)).sqr()
                });
                loss(s.gamma, v_norm.sqrt(), k2).hi
            }
            None => 0.0,
        };
        (s1.hi, s2)
    }
}

impl Sampled {
    /// `S0`, `c0`, their whitening and `r0` for `x` at period `t`.
    fn new(x: &Dense, l: &Mat3, eps2: Interval, t: Interval) -> Result<Self, NotReducible> {
        let w = |r0: usize, c0: usize| {
            [0, 1, 2].map(|r| {
                [0, 1, 2].map(|c| {
                    let v = Interval::point(x.at(r0 + r, c0 + c)) * 2.0;
                    if r0 + r == c0 + c { v - eps2 } else { v }
                })
            })
        };
        let xb = |r0: usize, c0: usize| imat::point(&x.block3(r0, c0));
        let [w_ee, w_ez, w_ze, w_zz] = [(0, 0), (0, 3), (3, 0), (3, 3)].map(|(r, c)| w(r, c));
        // 2 Y_ze = 2 (X21 + T X11), 2 Y_zz = 2 (X22 + T X12).
        let two_y =
            |a: IMat3, b: IMat3| imat::scale(&imat::add(&a, &b.map(|row| row.map(|v| v * t))), 2.0);
        let y_ze = two_y(xb(3, 0), xb(0, 0));
        let y_zz = two_y(xb(3, 3), xb(0, 3));
        let s0 = from_blocks(&[
            vec![w_zz, y_ze, y_zz],
            vec![imat::transpose(&y_ze), w_ee, w_ez],
            vec![imat::transpose(&y_zz), w_ze, w_zz],
        ]);
        let (ls, gamma) = whitening(&s0).ok_or(NotReducible(
            "the sampled-data condition's constant block is not positive definite",
        ))?;
        let lsp = rows_point(&ls);
        let c0 = from_blocks(&[vec![
            w_ez,
            imat::scale(&xb(0, 0), 2.0),
            imat::scale(&xb(0, 3), 2.0),
        ]]);
        let v0 = rows_mul(
            &rows_mul(&rows_of(&imat::point(l)), &c0),
            &rows_transpose(&lsp),
        );
        let v0 = [0, 1, 2].map(|b| block(&v0, 0, b));
        let lp = imat::point(l);
        let mut r0 = imat::mul(&imat::mul(&lp, &w_ee), &imat::transpose(&lp));
        for b in &v0 {
            let vv = imat::mul(b, &imat::transpose(b));
            r0 = imat::sub(&r0, &vv.map(|row| row.map(|v| v * gamma)));
        }
        let ls_block = |br: usize, bc: usize| mat3::transpose(&block_f(&ls, br, bc));
        Ok(Sampled {
            t,
            gamma,
            ls_t: [ls_block(1, 1), ls_block(2, 1), ls_block(2, 2)],
            v0,
            r0,
        })
    }
}

fn rows_of(m: &IMat3) -> Rows {
    m.iter().map(|row| row.to_vec()).collect()
}

fn block_f(a: &[Vec<f64>], br: usize, bc: usize) -> Mat3 {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| a[3 * br + r][3 * bc + c]))
}
