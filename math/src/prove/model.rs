//! Third-order Taylor models over a box of tip positions, the number type the prover
//! encloses its matrices in (docs/certification.md, "The prover").
//!
//! A [`Model`] stands for a function of the tip position on the box `c + t`, `|t_k| <=
//! r_k`: a cubic polynomial in `t` with float coefficients and a remainder `rem`, such
//! that the function lies within `rem` of the polynomial at every point of the box.
//! Arithmetic on models keeps the polynomial parts exactly (to rounding, which goes into
//! the remainder), so that terms which cancel in the true function cancel in the model:
//! the closed loop `J(eta) F(eta)`, nearly constant because each `F_j` is close to a
//! multiple of `J(eta_j)^-1`, has a small model, where interval arithmetic on derivatives
//! multiplies the large enclosures of `J`'s and `F`'s derivatives separately (measured on
//! `firmware_line`: 100 to 1000 times the true Hessian). The third order matters too:
//! `J(eta) F(eta)` multiplies `J`'s remainder by `|F|`, much larger than `|J F|`, so `J`
//! must be modelled to a small fraction of its size.
//!
//! # Why the remainders hold
//!
//! Every coefficient is computed in interval arithmetic ([`crate::interval`]) from exact
//! float operands and replaced by its midpoint; the interval's radius times the bound of
//! its monomial over the box goes into the remainder. A product drops the polynomial's
//! terms of degree 4 to 6, bounded by the products of the parts' bounds by degree. An
//! elementary function `g` is applied by Taylor's theorem with Lagrange's remainder about
//! the constant coefficient `c0`: `g(c0 + d) = g(c0) + g'(c0) d + g''(c0) d^2 / 2 +
//! g'''(xi) d^3 / 6` with `xi` between `c0` and `c0 + d`, both inside the model's range, so
//! `g'''(xi)` lies in the enclosure of `g'''` over that range. Where `g` is not three times
//! differentiable on the range the enclosures are NaN and so is the result: it proves
//! nothing.

#![allow(clippy::needless_range_loop)] // coefficient loops read as the formulas do

use std::ops::{Add, Mul, Neg, Sub};

use super::num::{Num, Wanted};
use crate::interval::{Interval, up};

/// The models' degree.
pub const DEGREE: usize = 3;

/// Coefficients kept: the monomials `t0^a t1^b t2^c` with `a + b + c <= DEGREE`.
pub const TERMS: usize = 20;

/// The monomials' exponents, by degree, then lexicographically from the highest power of
/// `t0` (`1`, `t0`, `t1`, `t2`, `t0^2`, `t0 t1`, ...).
pub const EXPONENTS: [[u8; 3]; TERMS] = exponents();

/// Where each degree's coefficients start in [`EXPONENTS`], and the end.
const STARTS: [usize; DEGREE + 2] = [0, 1, 4, 10, 20];

const fn exponents() -> [[u8; 3]; TERMS] {
    let mut out = [[0u8; 3]; TERMS];
    let (mut n, mut d) = (0, 0u8);
    while d <= DEGREE as u8 {
        let mut a = d + 1;
        while a > 0 {
            a -= 1;
            let mut b = d - a + 1;
            while b > 0 {
                b -= 1;
                out[n] = [a, b, d - a - b];
                n += 1;
            }
        }
        d += 1;
    }
    out
}

const fn degree(i: usize) -> usize {
    let e = EXPONENTS[i];
    (e[0] + e[1] + e[2]) as usize
}

/// The index of the monomial with exponents `e` (`None` beyond [`DEGREE`]).
pub const fn index(e: [u8; 3]) -> Option<usize> {
    let mut i = 0;
    while i < TERMS {
        let x = EXPONENTS[i];
        if x[0] == e[0] && x[1] == e[1] && x[2] == e[2] {
            return Some(i);
        }
        i += 1;
    }
    None
}

/// The index of the coefficient of `t_k t_l`.
pub const fn quad(k: usize, l: usize) -> usize {
    let mut e = [0u8; 3];
    e[k] += 1;
    e[l] += 1;
    match index(e) {
        Some(i) => i,
        None => 0,
    }
}

/// `PRODUCT[i][j]`: the index of monomial `i` times monomial `j` (only read for degrees
/// that add up to at most [`DEGREE`]).
const PRODUCT: [[u8; TERMS]; TERMS] = product_table();

const fn product_table() -> [[u8; TERMS]; TERMS] {
    let mut t = [[u8::MAX; TERMS]; TERMS];
    let mut i = 0;
    while i < TERMS {
        let mut j = 0;
        while j < TERMS {
            let (a, b) = (EXPONENTS[i], EXPONENTS[j]);
            if let Some(k) = index([a[0] + b[0], a[1] + b[1], a[2] + b[2]]) {
                t[i][j] = k as u8;
            }
            j += 1;
        }
        i += 1;
    }
    t
}

/// A function of the tip position over a box: see the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    /// Polynomial coefficients in `t`, in the order of [`EXPONENTS`].
    pub c: [f64; TERMS],
    /// Remainder bound: the function is within `rem` of the polynomial on the box.
    pub rem: f64,
    /// Upper bounds on `|t_k|` over the box: the box's for anything computed from its
    /// coordinates, 0 for a constant.
    pub r: [f64; 3],
}

/// Relative slack that covers the rounding of a bound computed in round-to-nearest: a sum
/// of at most 400 non-negative products (each at most 4 factors, the monomials' included)
/// is within `404 u` of the exact one, `u = 2^-53`, far below `2^-40`.
const SLACK: f64 = 1.0 + 1.0 / (1u64 << 40) as f64;

/// An upper bound on `v`, a non-negative bound computed in round-to-nearest (see
/// [`SLACK`]); `f64::MIN_POSITIVE` covers underflow (each product loses at most `2^-1075`).
fn inflate(v: f64) -> f64 {
    v * SLACK + f64::MIN_POSITIVE
}

/// `2^-52`: a correctly rounded sum or product `fl(x)` is within `2^-53 |x| <= 2^-52
/// |fl(x)|` of `x` (away from underflow, which [`inflate`] covers).
const ROUND: f64 = 1.0 / (1u64 << 52) as f64;

/// `2^-49`: a float sum of at most 8 float products, accumulated from 0, is within
/// `gamma_8 sum |a_i b_j|` of the exact sum, `gamma_8 = 8u / (1 - 8u) < 2^-49`.
const ROUND_DOT: f64 = 1.0 / (1u64 << 49) as f64;

/// The monomials' bounds over the box `|t_k| <= r_k`, in round-to-nearest (each a product
/// of at most 3 factors: its rounding is within the [`SLACK`] of every sum that uses it).
fn monomials(r: &[f64; 3]) -> [f64; TERMS] {
    let [x, y, z] = *r;
    let (xx, yy, zz) = (x * x, y * y, z * z);
    [
        1.0,
        x,
        y,
        z,
        xx,
        x * y,
        x * z,
        yy,
        y * z,
        zz,
        xx * x,
        xx * y,
        xx * z,
        x * yy,
        x * y * z,
        x * zz,
        yy * y,
        yy * z,
        y * zz,
        zz * z,
    ]
}

/// The range of monomial `i` over the box, `m` its bound: `[0, m]` when every exponent is
/// even, else `[-m, m]`.
fn monomial_range(i: usize, m: f64) -> Interval {
    if EXPONENTS[i].iter().all(|e| e % 2 == 0) {
        Interval::new(0.0, m)
    } else {
        Interval::symmetric(m)
    }
}

/// `sum_i |c_i| m_i`, an upper bound.
fn weighted(c: &[f64], m: &[f64]) -> f64 {
    inflate(c.iter().zip(m).map(|(ci, mi)| ci.abs() * mi).sum())
}

/// The box of a result: a constant's defers to the other operand's; two non-constant
/// operands must come from the same box (NaN otherwise: nothing is proved).
fn merge(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    if *a == [0.0; 3] || a == b {
        *b
    } else if *b == [0.0; 3] {
        *a
    } else {
        [f64::NAN; 3]
    }
}

impl Model {
    /// The tip coordinates on the box `[lo, hi]` about its centre `c` (a member): `eta_k =
    /// c_k + t_k`.
    pub fn variables(lo: [f64; 3], c: [f64; 3], hi: [f64; 3]) -> [Self; 3] {
        // A float difference is 0 only between equal floats (gradual underflow): a point
        // box has r = 0 exactly.
        let reach = |d: f64| if d == 0.0 { 0.0 } else { up(d) };
        let r = [0, 1, 2].map(|k| {
            let (a, b) = (reach(c[k] - lo[k]), reach(hi[k] - c[k]));
            // Boxes beyond 1 km are refused (NaN): below it every monomial bound is under
            // 2^30, so that `inflate`'s constant covers the underflow of every product.
            if a.is_nan() || b.is_nan() || a.max(b) > 1e3 {
                f64::NAN
            } else {
                a.max(b)
            }
        });
        [0, 1, 2].map(|k| {
            let mut v = Model::from_constant(c[k], 0.0);
            v.c[1 + k] = 1.0;
            v.r = r;
            v
        })
    }

    fn from_constant(v: f64, rem: f64) -> Self {
        let mut c = [0.0; TERMS];
        c[0] = v;
        Model {
            c,
            rem,
            r: [0.0; 3],
        }
    }

    /// The bounds of each degree's part over the box.
    fn degree_bounds(&self, m: &[f64; TERMS]) -> [f64; DEGREE + 1] {
        [0, 1, 2, 3].map(|d| weighted(&self.c[STARTS[d]..STARTS[d + 1]], &m[STARTS[d]..]))
    }

    /// An upper bound on the polynomial's magnitude over the box (remainder excluded).
    fn magnitude(&self) -> f64 {
        weighted(&self.c, &monomials(&self.r))
    }

    /// The function's range over the box.
    pub fn range(&self) -> Interval {
        let r = self.r;
        (0..3).fold(Interval::point(self.c[0]) + self.nonlinear(), |v, k| {
            v + Interval::symmetric(r[k]) * self.c[1 + k]
        })
    }

    /// An enclosure of the function at the point `c + t` of the box (`|t_k| <= r_k`): the
    /// polynomial in interval arithmetic, widened by the remainder.
    pub fn at(&self, t: [f64; 3]) -> Interval {
        (0..TERMS)
            .fold(Interval::ZERO, |acc, i| {
                let e = EXPONENTS[i];
                let mono = (0..3).fold(Interval::point(1.0), |m, k| {
                    (0..e[k]).fold(m, |m, _| m * t[k])
                });
                acc + mono * self.c[i]
            })
            .widen(self.rem)
    }

    /// The range over the box of everything but the constant and linear terms: the terms
    /// of degree 2 and more, and the remainder.
    pub fn nonlinear(&self) -> Interval {
        let m = monomials(&self.r).map(inflate);
        (STARTS[2]..TERMS)
            .fold(Interval::ZERO, |v, i| {
                v + monomial_range(i, m[i]) * self.c[i]
            })
            .widen(self.rem)
    }

    /// The model times a float `s`; `rem` is the remainder before rounding is added.
    fn scaled(self, s: f64, rem: f64) -> Self {
        let c = self.c.map(|ci| ci * s);
        let rem = inflate(rem + ROUND * weighted(&c, &monomials(&self.r)));
        Model { c, rem, r: self.r }
    }

    /// The model times an interval `s`: `self * mid(s)` kept, the rest in the remainder.
    pub fn mul_interval(self, s: Interval) -> Self {
        let (mid, rad) = (s.mid(), s.rad());
        let rem = self.rem * mid.abs() + rad * (self.magnitude() + self.rem);
        self.scaled(mid, inflate(rem))
    }

    /// The model without its constant coefficient.
    fn deviation(mut self) -> Self {
        self.c[0] = 0.0;
        self
    }
}

/// `2^-47`: a float sum of at most 24 float products, accumulated from 0, is within
/// `gamma_24 sum |a_i b_j|` of the exact sum, `gamma_24 = 24u / (1 - 24u) < 2^-47`.
const ROUND_DOT3: f64 = 1.0 / (1u64 << 47) as f64;

impl Model {
    /// `sum_k x_k c_k` for constants `c_k`: `sum_k x_k mid(c_k)` kept, each coefficient a
    /// float sum of `n` products (rounding within `gamma_n sum_k |mid(c_k) x_k|`, `gamma_n
    /// <= 2 n u`, over the box), and `sum_k (|mid(c_k)| rem_k + rad(c_k) (|x_k| +
    /// rem_k))` in the remainder.
    fn combine(x: &[Model], c: &[Interval]) -> Model {
        let r = x.iter().fold([0.0; 3], |acc, xk| merge(&acc, &xk.r));
        let m = monomials(&r);
        let (mut coef, mut size, mut rem) = ([0.0; TERMS], [0.0; TERMS], 0.0);
        for (xk, ck) in x.iter().zip(c) {
            let (mid, rad) = (ck.mid(), ck.rad());
            if rad != 0.0 {
                rem += rad * (weighted(&xk.c, &m) + xk.rem);
            }
            if mid == 0.0 {
                continue; // an exact zero adds exactly nothing
            }
            rem += mid.abs() * xk.rem;
            for i in 0..TERMS {
                let p = xk.c[i] * mid;
                coef[i] += p;
                size[i] += p.abs();
            }
        }
        // gamma_n <= 2 n u = n ROUND, and the float sums `size` and `rem` are within a
        // relative (n + 1) u of theirs: `2 n ROUND` and the factor `grow` cover both, for any
        // number of terms (`inflate`'s slack alone covers short sums only).
        let n = x.len() as f64;
        let grow = 1.0 + 2.0 * n * ROUND;
        let rem = inflate((rem + 2.0 * n * ROUND * weighted(&size, &m)) * grow);
        Model { c: coef, rem, r }
    }
}

impl Add for Model {
    type Output = Model;
    fn add(self, b: Model) -> Model {
        let r = merge(&self.r, &b.r);
        let mut c = self.c;
        for (ci, bi) in c.iter_mut().zip(&b.c) {
            *ci += bi;
        }
        let rem = inflate(self.rem + b.rem + ROUND * weighted(&c, &monomials(&r)));
        Model { c, rem, r }
    }
}

impl Neg for Model {
    type Output = Model;
    fn neg(mut self) -> Model {
        self.c = self.c.map(|v| -v);
        self
    }
}

impl Sub for Model {
    type Output = Model;
    fn sub(self, b: Model) -> Model {
        self + (-b)
    }
}

impl Mul for Model {
    type Output = Model;
    /// The product's polynomial to [`DEGREE`] (each coefficient a float sum of at most 8
    /// products: rounding within `2^-49 |a| |b|` over the box, [`ROUND_DOT`]); the dropped
    /// terms of higher degree are bounded by `sum_{p + q > DEGREE} A_p B_q` (`A_p` the
    /// bound of `a`'s degree-`p` part), the remainders by `|a| rem_b + |b| rem_a + rem_a
    /// rem_b`.
    fn mul(self, b: Model) -> Model {
        let r = merge(&self.r, &b.r);
        let m = monomials(&r);
        let c = product_into([0.0; TERMS], &self, &b);
        let (ab, bb) = (self.degree_bounds(&m), b.degree_bounds(&m));
        let rem = product_rem(&ab, &bb, self.rem, b.rem, ROUND_DOT);
        Model {
            c,
            rem: inflate(rem),
            r,
        }
    }
}

/// `c` plus the coefficients of `a b` up to [`DEGREE`], accumulated in floats.
fn product_into(mut c: [f64; TERMS], a: &Model, b: &Model) -> [f64; TERMS] {
    for i in 0..TERMS {
        let ai = a.c[i];
        if ai == 0.0 {
            continue; // an exact zero adds exactly nothing
        }
        for j in 0..STARTS[DEGREE + 1 - degree(i)] {
            c[PRODUCT[i][j] as usize] += ai * b.c[j];
        }
    }
    c
}

/// The remainder of a product with parts' bounds `ab`, `bb` by degree and remainders
/// `ra`, `rb`: the dropped terms `sum_{p + q > DEGREE} A_p B_q`, `|a| rb + |b| ra + ra
/// rb`, and the coefficients' rounding, `round |a| |b|` (before [`inflate`]).
fn product_rem(
    ab: &[f64; DEGREE + 1],
    bb: &[f64; DEGREE + 1],
    ra: f64,
    rb: f64,
    round: f64,
) -> f64 {
    let (na, nb) = (ab.iter().sum::<f64>(), bb.iter().sum::<f64>());
    let mut dropped = 0.0f64;
    for p in 1..=DEGREE {
        for q in (DEGREE + 1 - p)..=DEGREE {
            dropped += ab[p] * bb[q];
        }
    }
    dropped + na * rb + nb * ra + ra * rb + round * na * nb
}

impl Num for Model {
    fn constant(v: Interval) -> Self {
        Model::from_constant(v.mid(), v.rad())
    }
    fn mul_const(self, c: Interval) -> Self {
        self.mul_interval(c)
    }
    fn value(self) -> Interval {
        self.range()
    }
    fn centre(self) -> Interval {
        Interval::point(self.c[0]).widen(self.rem)
    }
    fn scale(self, s: f64) -> Self {
        self.scaled(s, inflate(self.rem * s.abs()))
    }
    fn lincomb(x: &[Self], c: &[Interval]) -> Self {
        Model::combine(x, c)
    }
    /// The three products at once: the coefficients a float sum of at most 24 products
    /// ([`ROUND_DOT3`]), and each product's dropped terms and remainders as in `a * b`.
    fn dot(a: [Self; 3], b: [Self; 3]) -> Self {
        let r = merge(
            &merge(&merge(&a[0].r, &a[1].r), &merge(&a[2].r, &b[0].r)),
            &merge(&b[1].r, &b[2].r),
        );
        let m = monomials(&r);
        let mut c = [0.0; TERMS];
        let mut rem = 0.0;
        for k in 0..3 {
            c = product_into(c, &a[k], &b[k]);
            let (ab, bb) = (a[k].degree_bounds(&m), b[k].degree_bounds(&m));
            rem += product_rem(&ab, &bb, a[k].rem, b[k].rem, ROUND_DOT3);
        }
        Model {
            c,
            rem: inflate(rem),
            r,
        }
    }
    /// `g(c0) + g'(c0) d + g''(c0) d^2 / 2 + g'''(range) d^3 / 6`, `d = self - c0` (module
    /// docs).
    fn apply(self, g: impl Fn(Interval, Wanted) -> [Interval; 4]) -> Self {
        let c0 = Interval::point(self.c[0]);
        let [gc, g1, g2, _] = g(c0, Wanted { lo: 0, hi: 2 });
        let [.., g3] = g(self.range(), Wanted { lo: 3, hi: 3 });
        let d = self.deviation();
        let d2 = d * d;
        let d3 = d2 * d;
        Model::constant(gc)
            + d.mul_interval(g1)
            + d2.mul_interval(g2 * 0.5)
            + d3.mul_interval(g3 / Interval::point(6.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `f(x, y) = x^2 sqrt(x) atan(y) / (1 + logistic(x y))`, written once for any `Num`.
    fn f<T: Num>(x: T, y: T) -> T {
        let one = T::constant(Interval::point(1.0));
        x.sqr() * x.sqrt() * y.atan() * (one + (x * y).logistic()).recip()
    }

    fn f64_f(x: f64, y: f64) -> f64 {
        x * x * x.sqrt() * y.atan() / (1.0 + 1.0 / (1.0 + (-x * y).exp()))
    }

    #[test]
    fn the_tables_list_every_monomial_once() {
        for d in 0..=DEGREE {
            for i in STARTS[d]..STARTS[d + 1] {
                assert_eq!(degree(i), d);
                assert_eq!(index(EXPONENTS[i]), Some(i));
            }
        }
        assert_eq!(EXPONENTS[quad(0, 1)], [1, 1, 0]);
        assert_eq!(EXPONENTS[quad(2, 2)], [0, 0, 2]);
    }

    /// The model's polynomial plus remainder holds the function at points of the box, and
    /// the remainder shrinks like the fourth power of the box.
    #[test]
    fn models_hold_the_function_and_shrink() {
        let mut rems = Vec::new();
        for h in [0.1, 0.05, 0.025] {
            let (x0, y0) = (1.3, 0.7);
            let [x, y, _] =
                Model::variables([x0 - h, y0 - h, 0.0], [x0, y0, 0.0], [x0 + h, y0 + h, 0.0]);
            let m = f(x, y);
            for i in 0..=10 {
                for j in 0..=10 {
                    let t = [
                        -h + 0.2 * h * f64::from(i),
                        -h + 0.2 * h * f64::from(j),
                        0.0,
                    ];
                    let v = f64_f(x0 + t[0], y0 + t[1]);
                    assert!(m.at(t).widen(1e-14).contains(v), "h {h} at {t:?}: {v}");
                    assert!(m.range().contains(v));
                }
            }
            rems.push(m.rem);
        }
        assert!(
            rems[1] < rems[0] / 10.0 && rems[2] < rems[1] / 10.0,
            "{rems:?}"
        );
    }

    /// Cancellation is exact in the polynomial: `(x + 1) (x - 1) - x^2` is the constant -1.
    #[test]
    fn cancellation_is_kept() {
        let [x, ..] = Model::variables([1.0; 3], [2.0; 3], [3.0; 3]);
        let one = Model::constant(Interval::point(1.0));
        let m = (x + one) * (x - one) - x * x;
        assert!(m.range().encloses(Interval::point(-1.0)));
        assert!(m.range().hi - m.range().lo < 1e-12, "{:?}", m.range());
    }

    /// Models of two different boxes do not combine.
    #[test]
    fn boxes_do_not_mix() {
        let [a, ..] = Model::variables([0.0; 3], [1.0; 3], [2.0; 3]);
        let [b, ..] = Model::variables([0.0; 3], [1.0; 3], [3.0; 3]);
        assert!((a + b).rem.is_nan() || (a + b).r.iter().any(|v| v.is_nan()));
        assert!(!((a * b).range().lo > f64::NEG_INFINITY));
    }

    /// Where the function is not three times differentiable on the range, nothing is
    /// claimed.
    #[test]
    fn singular_ranges_give_nan() {
        let [x, ..] = Model::variables([-0.5; 3], [0.25; 3], [1.0; 3]);
        assert!(!(x.recip().range().lo > f64::NEG_INFINITY));
        assert!(!(x.sqrt().range().lo > f64::NEG_INFINITY));
    }
}
