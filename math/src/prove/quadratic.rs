//! Second-order Taylor models in `N` variables, the number type an arm's prover encloses its
//! matrices in over a box of the sections' ends (docs/certification.md, "An arm's proof").
//!
//! A [`Quadratic`] stands for a function on the box `c + t`, `|t_k| <= r_k`: a quadratic
//! polynomial `c0 + sum_k g_k t_k + sum_(i <= j) h_ij t_i t_j` with float coefficients and
//! a remainder `rem`, such that the function lies within `rem` of the polynomial at every
//! point of the box. The polynomials are kept exactly (to rounding, which goes into the
//! remainder), so that variations that cancel in the true function cancel in the model:
//! the closed loop `J(eta) F(eta)`, nearly constant where both vary. The second order
//! matters: with first-order models the curvature of `J` alone, multiplied by `|F|`, fills
//! the margin of `two_section_line`'s sampled-data condition on boxes of 5 % of each side
//! (measured), where the third-order terms left here are far smaller.
//!
//! # Why the remainders hold
//!
//! Every coefficient is a float sum of float products of at most three floats, at most
//! [`MAX_TERMS`] of them: by the standard bound it is within `gamma_(3 n) sum |terms|` of
//! the exact sum, below `ROUND` times the sum of the terms' magnitudes, which times the
//! bound of the coefficient's monomial over the box (1, `r_k` or `r_i r_j`) goes into the
//! remainder. Bounds are sums of non-negative products computed in round-to-nearest and
//! inflated by a relative slack. A product keeps the terms up to degree 2
//! and bounds the rest (degrees 3 and 4, and the remainders' products) by the parts' bounds
//! by degree. An elementary function `g` is applied by Taylor's theorem with Lagrange's
//! remainder about the constant coefficient `c0`: with `d = p1 + p2 + A` (linear part,
//! quadratic part, remainder), `g(c0 + d) = g(c0) + g'(c0) d + g''(c0) d^2 / 2 + g'''(xi) d^3
//! / 6` with `xi` between `c0` and `c0 + d`, both in the model's range, so `g'''(xi)` lies in
//! the enclosure of `g'''` over that range; of `d^2` the square `p1^2` is kept and the rest
//! bounded. Where `g` is not three times differentiable on the range the enclosures are NaN
//! and so is the result: it proves nothing.

#![allow(clippy::needless_range_loop)] // coefficient loops read as the formulas do

use std::ops::{Add, Mul, Neg, Sub};

use super::num::{Num, Wanted};
use crate::interval::{Interval, up};

/// A function of `N` variables over a box: see the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadratic<const N: usize> {
    /// The constant coefficient.
    pub c: f64,
    /// The linear coefficients.
    pub g: [f64; N],
    /// The quadratic coefficients: `h[i][j]` of `t_i t_j` for `i <= j` (0 below the
    /// diagonal).
    pub h: [[f64; N]; N],
    /// Remainder bound: the function is within `rem` of the polynomial on the box.
    pub rem: f64,
    /// Upper bounds on `|t_k|` over the box: the box's for anything computed from its
    /// coordinates, 0 for a constant.
    pub r: [f64; N],
    /// Upper bounds on the linear and the quadratic part's magnitudes over the box.
    bounds: [f64; 2],
}

/// The most terms a coefficient is summed from (more: NaN, nothing proved).
pub const MAX_TERMS: u32 = 1 << 12;

/// `2^-40`: a float sum of `n <= MAX_TERMS` float products of at most three floats is
/// within `gamma_(3 n) sum |terms| < 2^-40 sum |terms|` of the exact sum (`3 n u < 2^-40`
/// with `u = 2^-53`, and the computed magnitudes are within `2u` of the exact ones).
const ROUND: f64 = 1.0 / (1u64 << 40) as f64;

/// Relative slack that covers the rounding of a bound computed in round-to-nearest: a sum
/// of at most `MAX_TERMS` non-negative products of at most 4 factors is within `(MAX_TERMS
/// + 4) u` of the exact one, below `2^-38`.
const SLACK: f64 = 1.0 + 1.0 / (1u64 << 38) as f64;

/// An upper bound on `v`, a non-negative bound computed in round-to-nearest (see
/// [`SLACK`]); `2^10 f64::MIN_POSITIVE` covers the underflow of its products.
fn inflate(v: f64) -> f64 {
    v * SLACK + 1024.0 * f64::MIN_POSITIVE
}

/// The box of a result: a constant's defers to the other operand's; two non-constant
/// operands must come from the same box (NaN otherwise: nothing is proved).
fn merge<const N: usize>(a: &[f64; N], b: &[f64; N]) -> [f64; N] {
    if a.iter().all(|v| *v == 0.0) || a == b {
        *b
    } else if b.iter().all(|v| *v == 0.0) {
        *a
    } else {
        [f64::NAN; N]
    }
}

/// The coefficients of a model being formed: float sums, the sums of their terms'
/// magnitudes, and the most terms any one holds.
struct Exact<const N: usize> {
    c: f64,
    g: [f64; N],
    h: [[f64; N]; N],
    size_c: f64,
    size_g: [f64; N],
    size_h: [[f64; N]; N],
    terms: u32,
    /// Everything dropped from the polynomial, bounded (before [`inflate`]).
    rest: f64,
}

impl<const N: usize> Exact<N> {
    fn new() -> Self {
        Exact {
            c: 0.0,
            g: [0.0; N],
            h: [[0.0; N]; N],
            size_c: 0.0,
            size_g: [0.0; N],
            size_h: [[0.0; N]; N],
            terms: 0,
            rest: 0.0,
        }
    }

    /// Adds `x * c` to the model being formed for a constant `c`: `x mid(c)` kept, `|mid(c)|
    /// rem + rad(c) |x|` bounded.
    fn add_scaled(&mut self, x: &Quadratic<N>, c: Interval) {
        let m = c.mid();
        self.c += m * x.c;
        self.size_c += (m * x.c).abs();
        for i in 0..N {
            self.g[i] += m * x.g[i];
            self.size_g[i] += (m * x.g[i]).abs();
            for j in i..N {
                self.h[i][j] += m * x.h[i][j];
                self.size_h[i][j] += (m * x.h[i][j]).abs();
            }
        }
        self.terms += 1;
        let rad = c.rad();
        self.rest += m.abs() * x.rem;
        if rad != 0.0 {
            self.rest += rad * (x.c.abs() + x.linear_bound() + x.quadratic_bound() + x.rem);
        }
    }

    /// Adds `a * b` to the model being formed: `(a0 + p1 + p2 + A)(b0 + q1 + q2 + B)` to
    /// degree 2 kept, `p1 q2 + p2 q1 + p2 q2` and the remainders' products bounded.
    fn add_product(&mut self, a: &Quadratic<N>, b: &Quadratic<N>) {
        let (a0, b0) = (a.c, b.c);
        self.c += a0 * b0;
        self.size_c += (a0 * b0).abs();
        for i in 0..N {
            let (x, y) = (a0 * b.g[i], b0 * a.g[i]);
            self.g[i] += x + y;
            self.size_g[i] += x.abs() + y.abs();
            for j in i..N {
                let (x, y) = (a0 * b.h[i][j], b0 * a.h[i][j]);
                let (z, size_z) = if i == j {
                    let z = a.g[i] * b.g[i];
                    (z, z.abs())
                } else {
                    let (u, v) = (a.g[i] * b.g[j], a.g[j] * b.g[i]);
                    (u + v, u.abs() + v.abs())
                };
                self.h[i][j] += x + y + z;
                self.size_h[i][j] += x.abs() + y.abs() + size_z;
            }
        }
        self.terms += 4;
        let (la, qa, lb, qb) = (
            a.linear_bound(),
            a.quadratic_bound(),
            b.linear_bound(),
            b.quadratic_bound(),
        );
        self.rest += la * qb + qa * lb + qa * qb;
        self.rest += (a0.abs() + la + qa) * b.rem + (b0.abs() + lb + qb) * a.rem + a.rem * b.rem;
    }

    /// The model on the box `r`: the coefficients' rounding, times their monomials' bounds,
    /// into the remainder with everything dropped.
    fn settle(&self, r: [f64; N]) -> Quadratic<N> {
        let mut round = self.size_c;
        for i in 0..N {
            round += self.size_g[i] * r[i];
            for j in i..N {
                round += self.size_h[i][j] * r[i] * r[j];
            }
        }
        let rem = if self.terms > MAX_TERMS {
            f64::NAN
        } else {
            inflate(self.rest + ROUND * round)
        };
        let mut out = Quadratic {
            c: self.c,
            g: self.g,
            h: self.h,
            rem,
            r,
            bounds: [0.0; 2],
        };
        out.bounds = [out.compute_linear_bound(), out.compute_quadratic_bound()];
        out
    }
}

impl<const N: usize> Quadratic<N> {
    /// The coordinates on the box `[lo, hi]` about its centre `c` (a member): `x_k = c_k +
    /// t_k`.
    pub fn variables(lo: [f64; N], c: [f64; N], hi: [f64; N]) -> [Self; N] {
        let reach = |d: f64| if d == 0.0 { 0.0 } else { up(d) };
        let r: [f64; N] = std::array::from_fn(|k| {
            let (a, b) = (reach(c[k] - lo[k]), reach(hi[k] - c[k]));
            // Boxes beyond 1 km are refused (NaN): below it every monomial bound is under
            // 2^20, so that `inflate`'s constant covers the underflow of every product.
            if a.is_nan() || b.is_nan() || a.max(b) > 1e3 {
                f64::NAN
            } else {
                a.max(b)
            }
        });
        std::array::from_fn(|k| {
            let mut g = [0.0; N];
            g[k] = 1.0;
            Quadratic {
                c: c[k],
                g,
                h: [[0.0; N]; N],
                rem: 0.0,
                r,
                bounds: [inflate(r[k]), 0.0],
            }
        })
    }

    /// An upper bound on `|sum_k g_k t_k|` over the box.
    fn linear_bound(&self) -> f64 {
        self.bounds[0]
    }

    /// An upper bound on the quadratic part's magnitude over the box.
    fn quadratic_bound(&self) -> f64 {
        self.bounds[1]
    }

    fn compute_linear_bound(&self) -> f64 {
        inflate((0..N).map(|k| self.g[k].abs() * self.r[k]).sum())
    }

    fn compute_quadratic_bound(&self) -> f64 {
        let mut v = 0.0;
        for i in 0..N {
            for j in i..N {
                v += self.h[i][j].abs() * self.r[i] * self.r[j];
            }
        }
        inflate(v)
    }

    /// The range over the box of the quadratic part and the remainder (`h_ii t_i^2` has
    /// the sign of `h_ii`).
    pub fn nonlinear(&self) -> Interval {
        let (mut lo, mut hi) = (0.0, 0.0);
        for i in 0..N {
            let sq = self.h[i][i] * self.r[i] * self.r[i];
            if sq > 0.0 {
                hi += sq;
            } else {
                lo += sq;
            }
            for j in i + 1..N {
                let m = (self.h[i][j] * self.r[i] * self.r[j]).abs();
                lo -= m;
                hi += m;
            }
        }
        Interval::new(-inflate(-lo), inflate(hi)).widen(self.rem)
    }

    /// The affine part at the box's offset `t`, in interval arithmetic.
    pub fn affine_at(&self, t: &[Interval; N]) -> Interval {
        (0..N).fold(Interval::point(self.c), |acc, k| acc + t[k] * self.g[k])
    }

    /// An enclosure of the function at the box's offset `t` (each `|t_k| <= r_k`).
    pub fn at(&self, t: &[Interval; N]) -> Interval {
        let mut v = self.affine_at(t);
        for i in 0..N {
            for j in i..N {
                v = v + t[i] * t[j] * self.h[i][j];
            }
        }
        v.widen(self.rem)
    }
}

impl<const N: usize> Add for Quadratic<N> {
    type Output = Self;
    fn add(self, b: Self) -> Self {
        let mut e = Exact::new();
        e.add_scaled(&self, Interval::point(1.0));
        e.add_scaled(&b, Interval::point(1.0));
        e.settle(merge(&self.r, &b.r))
    }
}

impl<const N: usize> Neg for Quadratic<N> {
    type Output = Self;
    fn neg(self) -> Self {
        Quadratic {
            c: -self.c,
            g: self.g.map(|v| -v),
            h: self.h.map(|row| row.map(|v| -v)),
            ..self
        }
    }
}

impl<const N: usize> Sub for Quadratic<N> {
    type Output = Self;
    fn sub(self, b: Self) -> Self {
        self + (-b)
    }
}

impl<const N: usize> Mul for Quadratic<N> {
    type Output = Self;
    fn mul(self, b: Self) -> Self {
        let mut e = Exact::new();
        e.add_product(&self, &b);
        e.settle(merge(&self.r, &b.r))
    }
}

impl<const N: usize> Num for Quadratic<N> {
    fn constant(v: Interval) -> Self {
        let mut e = Exact::new();
        e.c = v.mid();
        e.rest = v.rad();
        e.settle([0.0; N])
    }

    fn mul_const(self, c: Interval) -> Self {
        let mut e = Exact::new();
        e.add_scaled(&self, c);
        e.settle(self.r)
    }

    /// One sum, rounded and settled once.
    fn lincomb(x: &[Self], c: &[Interval]) -> Self {
        let mut e = Exact::new();
        let mut r = [0.0; N];
        for (xk, ck) in x.iter().zip(c) {
            e.add_scaled(xk, *ck);
            r = merge(&r, &xk.r);
        }
        e.settle(r)
    }

    /// One sum, rounded and settled once.
    fn sum_of_products(a: &[Self], b: &[Self]) -> Self {
        let mut e = Exact::new();
        let mut r = [0.0; N];
        for (ak, bk) in a.iter().zip(b) {
            e.add_product(ak, bk);
            r = merge(&merge(&r, &ak.r), &bk.r);
        }
        e.settle(r)
    }

    fn value(self) -> Interval {
        Interval::point(self.c) + Interval::symmetric(self.linear_bound()) + self.nonlinear()
    }

    fn centre(self) -> Interval {
        Interval::point(self.c).widen(self.rem)
    }

    fn apply(self, g4: impl Fn(Interval, Wanted) -> [Interval; 4]) -> Self {
        let at = g4(Interval::point(self.c), Wanted { lo: 0, hi: 2 });
        let over = g4(self.value(), Wanted { lo: 3, hi: 3 });
        let (l, q, a) = (self.linear_bound(), self.quadratic_bound(), self.rem);
        // g(c0) + g1 d + g2 d^2 / 2 + g3(xi) d^3 / 6 with d = p1 + p2 + A: of d^2 the
        // square p1^2 is kept, 2 p1 (p2 + A) + (p2 + A)^2 bounded; the enclosures of g(c0),
        // g1 and g2 / 2 are taken at their midpoints, their radii bounded.
        let (g0, g1, half) = (at[0], at[1], at[2] * 0.5);
        let (m1, m2) = (g1.mid(), half.mid());
        let mut e = Exact::new();
        e.c = g0.mid();
        e.size_c = e.c.abs();
        for i in 0..N {
            e.g[i] = m1 * self.g[i];
            e.size_g[i] = e.g[i].abs();
            for j in i..N {
                let sq = if i == j {
                    self.g[i] * self.g[i]
                } else {
                    2.0 * self.g[i] * self.g[j]
                };
                let (x, y) = (m1 * self.h[i][j], m2 * sq);
                e.h[i][j] = x + y;
                e.size_h[i][j] = x.abs() + y.abs();
            }
        }
        e.terms = 2;
        let qa = q + a;
        let d = inflate(l + qa);
        e.rest = g0.rad()
            + m1.abs() * a
            + g1.rad() * (l + q + a)
            + m2.abs() * (2.0 * l * qa + qa * qa)
            + half.rad() * (l * l + 2.0 * l * qa + qa * qa)
            + over[3].mag() / 6.0 * d * d * d;
        let bad = at.iter().take(3).any(|v| v.is_nan()) || over[3].is_nan();
        let mut out = e.settle(self.r);
        if bad {
            out.rem = f64::NAN;
        }
        out
    }

    fn scale(self, s: f64) -> Self {
        self.mul_const(Interval::point(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prove::stream;

    /// A function built from every operation, in models and in floats.
    fn f<T: Num>(x: [T; 2]) -> T {
        let [a, b] = x;
        let q = (a.sqr() + b.sqr() + T::constant(Interval::point(0.5))).sqrt();
        (a * b - q.recip()).logistic() * q.atan() + a.scale(3.0) * b.atanc()
    }

    #[test]
    fn models_enclose_the_function_at_every_point_of_their_box() {
        let mut rnd = stream(7);
        for _ in 0..200 {
            let h = [0.3 * rnd(), 0.3 * rnd()];
            let c = [rnd() - 0.5, h[1] + rnd()];
            let lo = [c[0] - h[0], c[1] - h[1]];
            let hi = [c[0] + h[0], c[1] + h[1]];
            let m = f(Quadratic::<2>::variables(lo, c, hi));
            assert!(m.rem.is_finite(), "{m:?}");
            for _ in 0..20 {
                let p = [
                    lo[0] + rnd() * (hi[0] - lo[0]),
                    lo[1] + rnd() * (hi[1] - lo[1]),
                ];
                let exact = f(p.map(Interval::point));
                let t = [0, 1].map(|k| Interval::point(p[k]) - Interval::point(c[k]));
                let model = m.at(&t);
                assert!(model.encloses(exact), "{model:?} misses {exact:?} at {p:?}");
            }
        }
    }

    #[test]
    fn remainders_shrink_with_the_cube_of_the_box() {
        let c = [0.2, 0.4];
        let rem = |h: f64| {
            f(Quadratic::<2>::variables(
                [0.2 - h, 0.4 - h],
                c,
                [0.2 + h, 0.4 + h],
            ))
            .rem
        };
        let (r1, r2) = (rem(0.02), rem(0.01));
        assert!(r2 < 0.15 * r1 && r2 > 0.1 * r1, "{r1} {r2}");
    }

    #[test]
    fn a_function_undefined_on_the_box_proves_nothing() {
        let x = Quadratic::<1>::variables([-0.1], [0.0], [0.1]);
        assert!(x[0].recip().rem.is_nan());
    }
}
