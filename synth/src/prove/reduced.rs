//! The conditions a design claims at one tip position, reduced exactly to 3 x 3 matrices in
//! `e` and enclosed over a box (docs/certification.md, "The prover").
//!
//! At a point the gains blend to `F = sum_j w_j F_j`, `G = sum_j w_j G_j`, the plant is
//! `B = J(eta) + D_k`, and `K = B F` is the closed loop:
//!
//! - Theorem 1 (docs/lmi.md, with the decay term of docs/synthesis.md), `2 Xi + eps2 I <= 0`.
//!   Its reference blocks are constant, `(eps2 - 2 sigma1^2) I` and `(eps2 - 2 sigma2^2) I`;
//!   a Schur complement removes them exactly, leaving
//!   `R = 2 He(K X) + (2 + eps2) I + 4 alpha X + C C' / (2 sigma1^2 - eps2) + 4 B_r B_r' /
//!   (2 sigma2^2 - eps2) <= 0` with `C = 2 (B G - A_r) X`.
//! - Sampled data at period `T` (docs/synthesis.md), `Phi - eps2 I >= 0` with `Phi = [[2X,
//!   2 A X], [*, 2X]]`, `A X = X + T K X`: the first block `W = 2X - eps2 I` is constant, so
//!   the condition is `W > 0` and `R = W - 4 (A X)' W^-1 (A X) >= 0`.
//!
//! Both are decided after the congruence `L R L'`, `L` the inverse of a (float) Cholesky
//! factor of `X`: any nonsingular `L` keeps the sign of a symmetric matrix, and this one
//! puts the matrices in `X`'s own coordinates, where the closed loop is `A~ = L K X L'`
//! (entries the size of `K`'s eigenvalues) and `X` is near `I`. Everything that varies
//! over a box is computed from `A~`: `L (K X) L' = A~`, and for the sampled condition
//! `L (A X) L' = X~ + T A~` with `X~ = L X L'`, `L (A X)' W^-1 (A X) L' = (X~ + T A~)' W~^-1
//! (X~ + T A~)` with `W~ = L W L'`. So no interval is multiplied by `X` and then by `X^-1`,
//! which would lose the cancellation between them.

use super::imat::{self, IMat3, M3};
use super::num::Num;
use crate::interval::Interval;
use crate::lmi::Problem;
use crate::mat3::{self, Mat3};

/// What every box shares: the congruence and the constant blocks in `X`'s coordinates,
/// enclosed once.
#[derive(Debug, Clone)]
pub struct Reduced {
    x: IMat3,
    l: IMat3,
    l_t: IMat3,
    /// `L X L'`.

    /// `L ((2 + eps2) I + 4 alpha X + 4 B_r B_r' / (2 sigma2^2 - eps2)) L'`.
    k0_s: IMat3,
    /// `1 / (2 sigma1^2 - eps2)`, when `C` is not identically 0.
    c_weight: Option<Interval>,
    a_r: IMat3,
    /// With a sample rate: `T` and `W~ = L W L'`, its inverse, `Z = W~^-1 X~` and `W~ - 4
    /// X~ W~^-1 X~` ([`Sampled`]).
    sampled: Option<Sampled>,
    /// Upper bounds on the spectral norms of `L`, `X`, `X~` and (with a sample rate)
    /// `W~^-1`, for a norm-bound model error ([`Reduced::ball_losses`]).
    norms: [f64; 4],
}

/// An upper bound on the Frobenius norm (hence the spectral norm) of every matrix of an
/// enclosure.
pub fn norm_bound<T: Num>(m: &M3<T>) -> f64 {
    m.iter()
        .flatten()
        .fold(Interval::ZERO, |acc, v| {
            acc + Interval::point(v.value().mag()).sqr()
        })
        .sqrt()
        .hi
}

/// The constant parts of the sampled-data condition in `X`'s coordinates. With `A X =
/// X~ + T A~` (after the congruence), `(A X)' W~^-1 (A X) = X~ W~^-1 X~ + T He(A~' Z) + T^2
/// A~' W~^-1 A~` (`X~`, `W~` symmetric), so that only the last term multiplies two
/// enclosures that vary over the box.
#[derive(Debug, Clone)]
struct Sampled {
    t: Interval,
    w: IMat3,
    w_inv: IMat3,
    z: IMat3,
    r0: IMat3,
}

/// Why a design cannot be reduced: `X` is not positive definite (as far as a float
/// Cholesky factorisation tells), or `W` is not invertible.
#[derive(Debug, Clone, PartialEq)]
pub struct NotReducible(pub &'static str);

/// `s I`.
fn eye(s: Interval) -> IMat3 {
    let mut m = imat::ZERO;
    for (k, row) in m.iter_mut().enumerate() {
        row[k] = s;
    }
    m
}

impl Reduced {
    /// The shared part for `problem` and the Lyapunov matrix `x`; `coupled` when some
    /// `G_j` is nonzero or `A_r != 0` (else `C = 0` exactly).
    pub fn new(problem: &Problem, x: &Mat3, coupled: bool) -> Result<Self, NotReducible> {
        let chol = cholesky(x).ok_or(NotReducible("X is not positive definite"))?;
        let l =
            imat::point(&lower_inverse(&chol).ok_or(NotReducible("X is not positive definite"))?);
        let l_t = imat::transpose(&l);
        let xi = imat::point(x);
        let eps2 = Interval::point(problem.eps2);
        // 2 sigma^2 - eps2, which must be positive (the reference blocks negative
        // definite); NaN otherwise, so that nothing is proved.
        let sq = |s: f64| {
            let v = Interval::point(s).sqr() * 2.0 - eps2;
            if v.lo > 0.0 {
                v
            } else {
                Interval::new(f64::NAN, f64::NAN)
            }
        };
        let mut br = imat::ZERO;
        for (r, row) in br.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = problem.b_r[r]
                    .iter()
                    .zip(&problem.b_r[c])
                    .fold(Interval::ZERO, |acc, (a, b)| acc + Interval::point(*a) * *b);
            }
        }
        // Without C the eta_r block stands alone and must not be positive: 2 sigma1^2 >=
        // eps2 (with C it is Schur-complemented, which needs the strict inequality, below).
        let block = Interval::point(problem.sigma1).sqr() * 2.0 - eps2;
        if !coupled && !(block.lo >= 0.0) {
            return Err(NotReducible("2 sigma1^2 < eps2: the eta_r block fails"));
        }
        let k0 = imat::add(
            &imat::add(&eye(eps2 + 2.0), &imat::scale(&xi, 4.0 * problem.decay)),
            &br.map(|row| row.map(|v| v * (sq(problem.sigma2).recip() * 4.0))),
        );
        let congruent = |m: &IMat3| imat::mul(&imat::mul(&l, m), &l_t);
        let x_s = congruent(&xi);
        let sampled = match problem.sample_period {
            Some(t) => {
                let w = congruent(&imat::sub(&imat::scale(&xi, 2.0), &eye(eps2)));
                let w_inv = imat::inverse(&w).ok_or(NotReducible("2X - eps2 I is singular"))?;
                let z = imat::mul(&w_inv, &x_s);
                let r0 = imat::sub(&w, &imat::scale(&imat::mul(&x_s, &z), 4.0));
                Some(Sampled {
                    t: Interval::point(t),
                    w,
                    w_inv,
                    z,
                    r0,
                })
            }
            None => None,
        };
        let norms = [
            norm_bound(&l),
            norm_bound(&xi),
            norm_bound(&x_s),
            sampled.as_ref().map_or(0.0, |s| norm_bound(&s.w_inv)),
        ];
        Ok(Reduced {
            norms,
            x: xi,
            l,
            l_t,
            k0_s: congruent(&k0),
            c_weight: coupled.then(|| sq(problem.sigma1).recip()),
            a_r: imat::point(&problem.a_r),
            sampled,
        })
    }

    /// `L`, `X` and `L'` as floats (exact: `L` is a float matrix): the closed loop in
    /// `X`'s coordinates is `A~ = L K X L' = L (J + D) (F X L')`, products by float
    /// matrices, the cheapest kind.
    pub fn congruence(&self) -> (Mat3, Mat3, Mat3) {
        let f = |m: &IMat3| m.map(|row| row.map(|v| v.lo));
        (f(&self.l), f(&self.x), f(&self.l_t))
    }

    /// Theorem 1's reduced matrix after the congruence, negated: positive definite
    /// exactly when the condition holds strictly. `a` is the closed loop `L B F X L'`,
    /// `bg` is `B G`.
    pub fn theorem1<T: Num>(&self, a: &M3<T>, bg: &M3<T>) -> M3<T> {
        let mut r = imat::add(&imat::scale(&imat::he(a), 2.0), &imat::constant(&self.k0_s));
        if let Some(wc) = self.c_weight {
            // L C = 2 L (B G - A_r) X.
            let lc = imat::scale(
                &imat::mul_const_right(
                    &imat::mul_const_left(&self.l, &imat::sub(bg, &imat::constant(&self.a_r))),
                    &self.x,
                ),
                2.0,
            );
            let cc = imat::mul(&lc, &imat::transpose(&lc));
            r = imat::add(&r, &cc.map(|row| row.map(|v| v.mul_const(wc))));
        }
        imat::scale(&r, -1.0)
    }

    /// The sampled-data condition's reduced matrix after the congruence: positive definite
    /// exactly when the condition holds strictly (`W > 0` is proved once, by the caller).
    /// `a` is the closed loop `L B F X L'` ([`Reduced::congruence`]).
    pub fn sampled<T: Num>(&self, a: &M3<T>) -> Option<M3<T>> {
        let s = self.sampled.as_ref()?;
        // R~ = W~ - 4 X~ W~^-1 X~ - 4 T He(A~' Z) - 4 T^2 A~' (W~^-1 A~).
        let a_t = imat::transpose(a);
        let lin = imat::he(&imat::mul_const_right(&a_t, &s.z));
        let quad = imat::mul(&a_t, &imat::mul_const_left(&s.w_inv, a));
        let varying = imat::add(
            &lin.map(|row| row.map(|v| v.mul_const(s.t * 4.0))),
            &quad.map(|row| row.map(|v| v.mul_const(s.t.sqr() * 4.0))),
        );
        Some(imat::sub(&imat::constant(&s.r0), &varying))
    }

    /// For a norm-bound model error `||dJ||_2 <= delta` added to the plant: scalars `s1`,
    /// `s2` such that Theorem 1's and the sampled-data condition's reduced matrices with any
    /// such `dJ` are at least the ones without it minus `s1 I` and `s2 I`. With `E = L dJ (F X
    /// L')`, `||E|| <= rho = ||L|| delta ||F X L'||`, and the closed loop `A~ + E`:
    ///
    /// - Theorem 1: `-2 He(E) >= -4 rho I`; the coupling `L C = L C0 + 2 L dJ G X` adds at
    ///   most `w (2 ||L C0|| k + k^2)`, `k = 2 ||L|| delta ||G|| ||X||`, `||L C0|| <= 2 ||L||
    ///   ||B G - A_r|| ||X||`, `w = 1 / (2 sigma1^2 - eps2)`;
    /// - sampled data: with `Y = X~ + T A~`, `(Y + T E)' W~^-1 (Y + T E) <= Y' W~^-1 Y + (2
    ///   ||W~^-1|| ||Y|| T rho + ||W~^-1|| T^2 rho^2) I`, times 4.
    ///
    /// `fx` is `F X L'`, `a` the closed loop `A~`, `g_norm` a bound on `||G||` and `c0_norm`
    /// on `||B G - A_r||` (both 0 without coupling). Rounded up.
    pub fn ball_losses<T: Num>(
        &self,
        delta: f64,
        fx: &M3<T>,
        a: &M3<T>,
        g_norm: f64,
        c0_norm: f64,
    ) -> (f64, f64) {
        let [l, x, x_s, w_inv] = self.norms.map(Interval::point);
        let d = Interval::point(delta);
        let rho = l * d * norm_bound(fx);
        let mut s1 = rho * 4.0;
        if let Some(w) = self.c_weight {
            let k = l * d * g_norm * x * 2.0;
            let lc0 = l * c0_norm * x * 2.0;
            s1 = s1 + w * (lc0 * k * 2.0 + k.sqr());
        }
        let s2 = match &self.sampled {
            Some(s) => {
                let y = x_s + s.t * norm_bound(a);
                (w_inv * y * s.t * rho * 2.0 + w_inv * s.t.sqr() * rho.sqr()) * 4.0
            }
            None => Interval::ZERO,
        };
        (s1.hi, s2.hi)
    }

    /// `X`.
    pub fn x(&self) -> &IMat3 {
        &self.x
    }

    /// `L W L'`, with a sample rate (positive definite exactly when `W` is).
    pub fn w(&self) -> Option<&IMat3> {
        self.sampled.as_ref().map(|s| &s.w)
    }
}

/// The lower Cholesky factor of a symmetric 3 x 3 matrix, or `None` if it is not
/// (numerically) positive definite.
pub fn cholesky(a: &Mat3) -> Option<Mat3> {
    let mut l = mat3::ZERO;
    for i in 0..3 {
        for j in 0..=i {
            let s = a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if !(s > 0.0) {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Some(l)
}

/// The inverse of a lower-triangular matrix with a nonzero diagonal (forward
/// substitution); any float result is a valid congruence as long as it is nonsingular,
/// which a nonzero diagonal guarantees.
fn lower_inverse(c: &Mat3) -> Option<Mat3> {
    let mut inv = mat3::ZERO;
    for col in 0..3 {
        for i in col..3 {
            let rhs = if i == col { 1.0 } else { 0.0 };
            let s = rhs - (col..i).map(|k| c[i][k] * inv[k][col]).sum::<f64>();
            inv[i][col] = s / c[i][i];
        }
    }
    let ok = (0..3).all(|k| inv[k][k].is_finite() && inv[k][k] != 0.0)
        && inv.iter().flatten().all(|v| v.is_finite());
    ok.then_some(inv)
}
