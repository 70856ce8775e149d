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

use super::augmented::{Augmented, Factors};
use super::imat::{self, IMat3, M3};
use super::num::Num;
use crate::dense::Dense;
use crate::interval::Interval;
use crate::lmi::Problem;
use crate::mat3::Mat3;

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
    /// With integral action: the integrator's part ([`Augmented`]); `X` above is then
    /// `X11`, and the sampled-data condition is the augmented one.
    augmented: Option<Augmented>,
    /// With feedforward: what the `r` column needs, which varies over a box.
    feedforward: Option<Feedforward>,
}

/// The feedforward's parts (docs/synthesis.md, "Feedforward"): the reference's channel
/// `D = B_r - B L` at a point varies with the plant and the blended `L`, so Theorem 1's `r`
/// block is Schur-complemented over the box, `w2 (L D)(L D)'` with `w2 = 4 / (2 sigma2^2 -
/// eps2)`, and the ellipsoid's invariance (eq. FF4) is a condition of its own.
#[derive(Debug, Clone)]
struct Feedforward {
    /// `B_r` as a 3 x 3 matrix (columns past `m` zero).
    b_r: IMat3,
    /// `4 / (2 sigma2^2 - eps2)`.
    w2: Interval,
    /// Eq. FF4: `L (2 beta X + eps2 I) L'` and the weight `4 c^2 / (1 - eps2)`, `c^2 = 1 /
    /// (2 beta s / r_max^2)`; `None` when the invariance is not the feedforward's.
    invariance: Option<(IMat3, Interval)>,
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
pub(super) fn eye(s: Interval) -> IMat3 {
    let mut m = imat::ZERO;
    for (k, row) in m.iter_mut().enumerate() {
        row[k] = s;
    }
    m
}

impl Reduced {
    /// The shared part for `problem` and the Lyapunov matrix `x` (3 x 3, or 6 x 6 with
    /// integral action); `coupled` when some `G_j` is nonzero or `A_r != 0` (else `C = 0`
    /// exactly).
    pub fn new(problem: &Problem, x_full: &Dense, coupled: bool) -> Result<Self, NotReducible> {
        let integral = match (x_full.rows(), x_full.cols()) {
            (3, 3) => false,
            (6, 6) => true,
            _ => return Err(NotReducible("X is neither 3 x 3 nor 6 x 6")),
        };
        let x = &x_full.block3(0, 0);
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
                *v = (0..problem.inputs()).fold(Interval::ZERO, |acc, k| {
                    acc + Interval::point(problem.b_r.at(r, k)) * problem.b_r.at(c, k)
                });
            }
        }
        // Without C the eta_r block stands alone and must not be positive: 2 sigma1^2 >=
        // eps2 (with C it is Schur-complemented, which needs the strict inequality, below).
        let block = Interval::point(problem.sigma1).sqr() * 2.0 - eps2;
        if !coupled && !(block.lo >= 0.0) {
            return Err(NotReducible("2 sigma1^2 < eps2: the eta_r block fails"));
        }
        let fed = !problem.feedforward.is_empty();
        // Without feedforward the r block is constant, 4 B_r B_r' / (2 sigma2^2 - eps2); with
        // it, it varies over a box ([`Reduced::theorem1`]).
        let r_block = if fed { 0.0 } else { 1.0 };
        let k0 = imat::add(
            &imat::add(&eye(eps2 + 2.0), &imat::scale(&xi, 4.0 * problem.decay)),
            &br.map(|row| row.map(|v| v * (sq(problem.sigma2).recip() * 4.0 * r_block))),
        );
        let congruent = |m: &IMat3| imat::mul(&imat::mul(&l, m), &l_t);
        let x_s = congruent(&xi);
        let augmented = if integral {
            Some(Augmented::new(
                problem,
                x_full,
                &l.map(|row| row.map(|v| v.lo)),
            )?)
        } else {
            None
        };
        let sampled = match problem.sample_period {
            Some(t) if !integral => {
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
            _ => None,
        };
        let norms = [
            norm_bound(&l),
            norm_bound(&xi),
            norm_bound(&x_s),
            sampled.as_ref().map_or(0.0, |s| norm_bound(&s.w_inv)),
        ];
        let feedforward = fed.then(|| feedforward_part(problem, &l, &xi, eps2, sq(problem.sigma2)));
        Ok(Reduced {
            feedforward,
            norms,
            x: xi,
            l,
            l_t,
            k0_s: congruent(&k0),
            c_weight: coupled.then(|| sq(problem.sigma1).recip()),
            a_r: imat::point(&problem.a_r.block3(0, 0)),
            sampled,
            augmented,
        })
    }

    /// The right factors `P_i` for the blended gains `f` (and `k` with integral action)
    /// whose products `L B P_i` the conditions take ([`Factors`]): `F X L'` for a P design.
    pub fn factors<T: Num>(&self, f: &M3<T>, k: &M3<T>) -> Factors<T> {
        let (_, x, l_t) = self.congruence();
        match &self.augmented {
            Some(aug) => aug.factors(f, k, &l_t),
            None => Factors::one(imat::mul_point_right(&imat::mul_point_right(f, &x), &l_t)),
        }
    }

    /// `L`, `X` and `L'` as floats (exact: `L` is a float matrix): the closed loop in
    /// `X`'s coordinates is `A~ = L K X L' = L (J + D) (F X L')`, products by float
    /// matrices, the cheapest kind.
    pub fn congruence(&self) -> (Mat3, Mat3, Mat3) {
        let f = |m: &IMat3| m.map(|row| row.map(|v| v.lo));
        (f(&self.l), f(&self.x), f(&self.l_t))
    }

    /// Theorem 1's reduced matrix after the congruence, negated: positive definite
    /// exactly when the condition holds strictly (with integral action: when it does, see
    /// [`Augmented`]). `lb` are the products `L B P_i` of [`Reduced::factors`], the first
    /// the closed loop `L B F X L'`; `bg` is `B G`, `bl` is `B L` (with feedforward).
    pub fn theorem1<T: Num>(&self, lb: &[M3<T>], bg: &M3<T>, bl: &M3<T>) -> M3<T> {
        let a = &lb[0];
        let mut r = imat::add(&imat::scale(&imat::he(a), 2.0), &imat::constant(&self.k0_s));
        if let Some(ff) = &self.feedforward {
            // L D D' L' w2 with D = B_r - B L.
            let ld = self.channel(ff, bl);
            let dd = imat::mul(&ld, &imat::transpose(&ld));
            r = imat::add(&r, &dd.map(|row| row.map(|v| v.mul_const(ff.w2))));
        }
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
        let t1 = imat::scale(&r, -1.0);
        match &self.augmented {
            Some(aug) => aug.theorem1(&t1, lb),
            None => t1,
        }
    }

    /// `L (B_r - B L_ff)` for `bl = B L_ff`.
    fn channel<T: Num>(&self, ff: &Feedforward, bl: &M3<T>) -> M3<T> {
        imat::mul_const_left(&self.l, &imat::sub(&imat::constant(&ff.b_r), bl))
    }

    /// Eq. FF4's reduced matrix after the congruence, negated: `-(2 He(A~) + L (2 beta X +
    /// eps2 I) L' + 4 c^2 / (1 - eps2) (L D)(L D)')`, positive definite exactly when the
    /// invariance holds strictly at the point (the input block `1 - eps2` is checked once);
    /// `None` unless the design has the feedforward's invariance.
    pub fn invariance<T: Num>(&self, lb: &[M3<T>], bl: &M3<T>) -> Option<M3<T>> {
        let ff = self.feedforward.as_ref()?;
        let (k, weight) = ff.invariance.as_ref()?;
        let ld = self.channel(ff, bl);
        let dd = imat::mul(&ld, &imat::transpose(&ld));
        let r = imat::add(
            &imat::add(&imat::scale(&imat::he(&lb[0]), 2.0), &imat::constant(k)),
            &dd.map(|row| row.map(|v| v.mul_const(*weight))),
        );
        Some(imat::scale(&r, -1.0))
    }

    /// The sampled-data condition's reduced matrix after the congruence: positive definite
    /// exactly when the condition holds strictly (`W > 0` is proved once, by the caller).
    /// `lb` are the products of [`Reduced::factors`], the first the closed loop `L B F X L'`.
    pub fn sampled<T: Num>(&self, lb: &[M3<T>]) -> Option<M3<T>> {
        if let Some(aug) = &self.augmented {
            return aug.sampled(lb);
        }
        let a = &lb[0];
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
    /// `p` are the right factors of [`Reduced::factors`] and `lb` their products (`p[0] = F X
    /// L'`, `lb[0]` the closed loop `A~`), `g_norm` a bound on `||G||` and `c0_norm` on `||B
    /// G - A_r||` (both 0 without coupling). With integral action the integrator's part adds
    /// its own ([`Augmented::ball_losses`]). Rounded up.
    pub fn ball_losses<T: Num>(
        &self,
        delta: f64,
        p: &[M3<T>],
        lb: &[M3<T>],
        g_norm: f64,
        c0_norm: f64,
    ) -> (f64, f64) {
        let (fx, a) = (&p[0], &lb[0]);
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
        match &self.augmented {
            Some(aug) => {
                let (a1, a2) = aug.ball_losses(d, l, p, lb);
                ((s1 + a1).hi, (s2 + a2).hi)
            }
            None => (s1.hi, s2.hi),
        }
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

/// The feedforward's constant parts for `problem` with the congruence `l` and `X` (`xi`);
/// `sq2 = 2 sigma2^2 - eps2` (NaN when not positive, so that nothing is proved).
fn feedforward_part(
    problem: &Problem,
    l: &IMat3,
    xi: &IMat3,
    eps2: Interval,
    sq2: Interval,
) -> Feedforward {
    let mut b_r = imat::ZERO;
    for (r, row) in b_r.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            let inside = c < problem.inputs();
            *v = Interval::point(if inside { problem.b_r.at(r, c) } else { 0.0 });
        }
    }
    let congruent = |m: &IMat3| imat::mul(&imat::mul(l, m), &imat::transpose(l));
    let invariance = problem.ff_invariance().then(|| {
        let beta = Interval::point(problem.decay);
        let k = imat::add(&imat::scale(xi, 2.0 * problem.decay), &eye(eps2));
        // 4 c^2 / (1 - eps2), c^2 = 1 / (2 beta s / r_max^2); NaN unless 1 - eps2 > 0.
        let level = Interval::point(problem.invariance_level());
        let block = Interval::point(1.0) - eps2;
        let weight = if block.lo > 0.0 {
            (beta * level * 2.0).recip() * 4.0 * block.recip()
        } else {
            Interval::new(f64::NAN, f64::NAN)
        };
        (congruent(&k), weight)
    });
    Feedforward {
        b_r,
        w2: sq2.recip() * 4.0,
        invariance,
    }
}

/// The lower Cholesky factor of a symmetric 3 x 3 matrix, or `None` if it is not
/// (numerically) positive definite.
pub fn cholesky(a: &Mat3) -> Option<Mat3> {
    cholesky_n(&rows(a)).map(|l| to_mat3(&l))
}

/// The inverse of a lower-triangular 3 x 3 matrix with a nonzero diagonal
/// ([`lower_inverse_n`]).
fn lower_inverse(c: &Mat3) -> Option<Mat3> {
    lower_inverse_n(&rows(c)).map(|l| to_mat3(&l))
}

fn rows(a: &Mat3) -> Vec<Vec<f64>> {
    a.iter().map(|r| r.to_vec()).collect()
}

fn to_mat3(a: &[Vec<f64>]) -> Mat3 {
    [0, 1, 2].map(|r| [0, 1, 2].map(|c| a[r][c]))
}

pub use crate::dense::{cholesky_n, lower_inverse_n};
