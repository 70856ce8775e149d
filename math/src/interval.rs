//! Interval arithmetic with outward rounding, for the prover (`synth::prove`).
//!
//! An [`Interval`] `[lo, hi]` stands for every real number between its ends. Each
//! operation returns an interval that contains the exact result of the operation applied
//! to any members of its operands; nothing here trusts a floating-point result to be exact.
//!
//! # Why the rounding is safe
//!
//! IEEE 754 (which Rust's `f64` follows) rounds `+`, `-`, `*`, `/` and `sqrt` correctly:
//! the computed `fl(a op b)` is the representable number nearest to the exact `a op b`. So
//! the exact result lies strictly between the representable neighbours of `fl(a op b)`:
//! `fl(a op b).next_down() <= a op b <= fl(a op b).next_up()`. Every bound below is
//! computed by one correctly rounded operation and then moved one step outwards with
//! `next_down` / `next_up` (functions [`down`], [`up`]), which is at least as wide as
//! directed rounding. Overflow goes to an infinite bound (still a bound); an operation
//! with no meaningful result (`inf - inf`, `0 * inf`, division by an interval holding 0)
//! gives NaN ends, and every test the prover makes (`lo > 0.0`) is false on NaN, so such an
//! interval can never prove anything.
//!
//! `exp` and `atan` are not correctly rounded. The prover uses the `libm` crate's (a port
//! of musl's, documented accurate to within 1 ulp, and the same on every platform, so a
//! proof's boxes do not depend on the machine); [`exp`] and [`atan`] widen each result by
//! two ulps on each side, and rely on the functions' monotonicity for the range.
//!
//! Tests are written `!(x > 0.0)` on purpose, here and in `synth::prove`: they are true for
//! NaN, so that a NaN never passes for a proof.

#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::ops::{Add, Div, Mul, Neg, Sub};

/// One step towards minus infinity (the largest float below `x`).
#[inline]
pub fn down(x: f64) -> f64 {
    x.next_down()
}

/// One step towards plus infinity (the smallest float above `x`).
#[inline]
pub fn up(x: f64) -> f64 {
    x.next_up()
}

/// A closed interval `[lo, hi]` of reals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// `[0, 0]`.
    pub const ZERO: Interval = Interval { lo: 0.0, hi: 0.0 };

    /// The interval `[lo, hi]` (the caller guarantees `lo <= hi`).
    pub const fn new(lo: f64, hi: f64) -> Self {
        Interval { lo, hi }
    }

    /// The single number `v` (exact: `v` is representable).
    pub const fn point(v: f64) -> Self {
        Interval { lo: v, hi: v }
    }

    /// `[-r, r]`.
    pub const fn symmetric(r: f64) -> Self {
        Interval { lo: -r, hi: r }
    }

    /// Whether `v` is a member.
    pub fn contains(self, v: f64) -> bool {
        self.lo <= v && v <= self.hi
    }

    /// Whether every member of `other` is a member.
    pub fn encloses(self, other: Interval) -> bool {
        self.lo <= other.lo && other.hi <= self.hi
    }

    /// A float near the middle (any member would do; used as a centre).
    pub fn mid(self) -> f64 {
        0.5 * self.lo + 0.5 * self.hi
    }

    /// An upper bound on `|v - mid()|` for every member `v`.
    pub fn rad(self) -> f64 {
        let m = self.mid();
        up(self.hi - m).max(up(m - self.lo))
    }

    /// The largest `|v|` over the members (rounded up).
    pub fn mag(self) -> f64 {
        if self.is_nan() {
            return f64::NAN;
        }
        self.lo.abs().max(self.hi.abs())
    }

    /// Whether an end is NaN (`f64::min` and `max` would drop it: every operation that
    /// uses them checks this first).
    pub fn is_nan(self) -> bool {
        self.lo.is_nan() || self.hi.is_nan()
    }

    /// `v^2` for every member `v` (tighter than `self * self`, which forgets that both
    /// factors are the same number).
    pub fn sqr(self) -> Interval {
        if self.is_nan() {
            return Interval::new(f64::NAN, f64::NAN);
        }
        let (a, b) = (self.lo.abs(), self.hi.abs());
        let lo = if self.lo <= 0.0 && self.hi >= 0.0 {
            0.0
        } else {
            down(a.min(b) * a.min(b)).max(0.0)
        };
        Interval::new(lo, up(a.max(b) * a.max(b)))
    }

    /// `sqrt(v)`; members below 0 are dropped (the callers take roots of sums of squares),
    /// an interval wholly below 0 gives NaN.
    pub fn sqrt(self) -> Interval {
        if self.hi < 0.0 || self.hi.is_nan() || self.lo.is_nan() {
            return Interval::new(f64::NAN, f64::NAN);
        }
        Interval::new(down(self.lo.max(0.0).sqrt()).max(0.0), up(self.hi.sqrt()))
    }

    /// `1 / v`; NaN ends when the interval holds 0.
    pub fn recip(self) -> Interval {
        if !(self.lo > 0.0 || self.hi < 0.0) {
            return Interval::new(f64::NAN, f64::NAN);
        }
        Interval::new(down(1.0 / self.hi), up(1.0 / self.lo))
    }

    /// The smallest interval holding both.
    pub fn hull(self, b: Interval) -> Interval {
        if self.is_nan() || b.is_nan() {
            return Interval::new(f64::NAN, f64::NAN);
        }
        Interval::new(self.lo.min(b.lo), self.hi.max(b.hi))
    }

    /// `self` widened by `r >= 0` on both sides.
    pub fn widen(self, r: f64) -> Interval {
        if r == 0.0 {
            return self; // exact
        }
        Interval::new(down(self.lo - r), up(self.hi + r))
    }
}

impl Add for Interval {
    type Output = Interval;
    #[inline]
    fn add(self, b: Interval) -> Interval {
        Interval::new(down(self.lo + b.lo), up(self.hi + b.hi))
    }
}

impl Sub for Interval {
    type Output = Interval;
    #[inline]
    fn sub(self, b: Interval) -> Interval {
        Interval::new(down(self.lo - b.hi), up(self.hi - b.lo))
    }
}

impl Neg for Interval {
    type Output = Interval;
    fn neg(self) -> Interval {
        Interval::new(-self.hi, -self.lo) // negation is exact
    }
}

impl Mul for Interval {
    type Output = Interval;
    #[inline]
    fn mul(self, b: Interval) -> Interval {
        // The exact product's range is spanned by the four end products; each is rounded
        // outwards on its own side. A NaN product (0 * inf) makes their sum NaN, and is
        // passed on (`min`/`max` would skip it).
        let (p0, p1, p2, p3) = (
            self.lo * b.lo,
            self.lo * b.hi,
            self.hi * b.lo,
            self.hi * b.hi,
        );
        if (p0 + p1 + p2 + p3).is_nan() {
            return Interval::new(f64::NAN, f64::NAN);
        }
        Interval::new(
            down(p0.min(p1).min(p2.min(p3))),
            up(p0.max(p1).max(p2.max(p3))),
        )
    }
}

impl Div for Interval {
    type Output = Interval;
    /// `a / b`; NaN ends when `b` holds 0.
    #[allow(clippy::suspicious_arithmetic_impl)] // a / b = a * (1 / b), both enclosed
    fn div(self, b: Interval) -> Interval {
        self * b.recip()
    }
}

impl Mul<f64> for Interval {
    type Output = Interval;
    #[inline]
    fn mul(self, s: f64) -> Interval {
        // With one factor exact, the ends map to the ends (swapped when s < 0).
        let (a, b) = (self.lo * s, self.hi * s);
        if (a + b).is_nan() {
            return Interval::new(f64::NAN, f64::NAN);
        }
        if a < b {
            Interval::new(down(a), up(b))
        } else {
            Interval::new(down(b), up(a))
        }
    }
}

impl Add<f64> for Interval {
    type Output = Interval;
    fn add(self, s: f64) -> Interval {
        self + Interval::point(s)
    }
}

/// `v` widened by two ulps on each side: covers a libm result within 1 ulp of the exact
/// value, with one ulp to spare.
fn libm_bounds(v: f64) -> (f64, f64) {
    (down(down(v)), up(up(v)))
}

/// `exp(v)` over the interval (exp is increasing).
pub fn exp(v: Interval) -> Interval {
    if v.is_nan() {
        return Interval::new(f64::NAN, f64::NAN);
    }
    let lo = libm_bounds(libm::exp(v.lo)).0.max(0.0);
    Interval::new(lo, libm_bounds(libm::exp(v.hi)).1)
}

/// `atan(v)` over the interval (atan is increasing).
pub fn atan(v: Interval) -> Interval {
    Interval::new(
        libm_bounds(libm::atan(v.lo)).0,
        libm_bounds(libm::atan(v.hi)).1,
    )
}

/// The logistic sigmoid `1 / (1 + exp(-s))` over the interval (it is increasing), each end
/// computed with every rounding directed the safe way: a larger denominator gives a
/// smaller quotient.
pub fn logistic(s: Interval) -> Interval {
    let one = Interval::point(1.0);
    // At one end s: 1 / (1 + exp(-s)), as an interval.
    let at = |s: f64| {
        if s >= 0.0 {
            one / (one + exp(Interval::point(-s)))
        } else {
            // e / (1 + e) with e = exp(s) <= 1 (no overflow for very negative s): it
            // increases with e, so the lower end uses the lower e and vice versa.
            let e = exp(Interval::point(s));
            let lo = down(e.lo / up(1.0 + e.lo));
            let hi = up(e.hi / down(1.0 + e.hi));
            Interval::new(lo, hi)
        }
    };
    let (a, b) = (at(s.lo), at(s.hi));
    if s.lo.is_nan() || s.hi.is_nan() {
        return Interval::new(f64::NAN, f64::NAN);
    }
    Interval::new(a.lo.max(0.0), b.hi.min(1.0))
}

/// A power series `sum_n c_n x^n` with interval coefficients, truncated after at most
/// [`SERIES_TERMS`] terms with a bound on the rest.
#[derive(Debug, Clone)]
pub struct Series {
    /// Enclosures of the first coefficients.
    pub coeffs: Vec<Interval>,
    /// `ratios[n]` bounds the ratio `|c_{m+1} / c_m|` for every `m >= n` (the rest after
    /// `n` terms is a geometric tail when `ratios[n] * |x| < 1`); one more entry than
    /// `coeffs`.
    pub ratios: Vec<f64>,
}

/// Terms kept in a [`Series`].
pub const SERIES_TERMS: usize = 24;

/// The tail below which a [`Series`] stops adding terms: far below every float the
/// shape functions take (they are at least about `1e-3` on any arc the prover sees), so
/// the cut costs nothing in tightness.
const SERIES_TAIL: f64 = 1e-19;

impl Series {
    /// The `order`-th derivative in `x` of `sum_{m >= 0} (-1)^m x^m / (2m + off)!`: the
    /// coefficient of `x^n` is `(-1)^(n+k) (n+k)! / (n! (2(n+k) + off)!)`, `k = order`,
    /// enclosed by interval arithmetic from exact integers. The shape functions of the
    /// constant-curvature arc (`synth::kinematics`) in `x = rho^2` are `f0 = (1 - cos rho) /
    /// rho^2` (off 2), `s0 = sin rho / rho` (off 1), and `f1 = 2 f0'(x)`, `s1 = 2 s0'(x)`.
    pub fn shape(off: u32, order: u32) -> Series {
        let fact = |k: u32| (2..=k).fold(Interval::point(1.0), |acc, j| acc * f64::from(j));
        let coeff = |n: u32| {
            let m = n + order;
            let sign = if m.is_multiple_of(2) { 1.0 } else { -1.0 };
            // (n + k)! / n! = (n + 1) (n + 2) ... (n + k).
            let falling = (n + 1..=m).fold(Interval::point(sign), |acc, j| acc * f64::from(j));
            falling / (fact(2 * m + off))
        };
        let coeffs = (0..SERIES_TERMS as u32).map(coeff).collect();
        // |c_{m+1} / c_m| = (m + k + 1) / (m + 1) / ((2(m+k) + off + 1)(2(m+k) + off + 2)),
        // which decreases with m: its value at m = n bounds every m >= n.
        let (k, o) = (f64::from(order), f64::from(off));
        let ratios = (0..=SERIES_TERMS)
            .map(|n| {
                let m = n as f64;
                let first = up((m + k + 1.0) / (m + 1.0));
                let mk = m + k;
                up(first / down((2.0 * mk + o + 1.0) * (2.0 * mk + o + 2.0)))
            })
            .collect();
        Series { coeffs, ratios }
    }

    /// The series' value over `x`, by interval Horner on the first `n` terms plus a bound
    /// on the rest, `n` the fewest (at least 2) whose tail bound is below `SERIES_TAIL`
    /// (all of them if none is). NaN ends when the tail bound does not apply
    /// (`ratios[n] * |x| >= 1/2`: far beyond any bending angle of a constant-curvature
    /// section).
    pub fn eval(&self, x: Interval) -> Interval {
        let xm = x.mag();
        // |sum_{m >= n} c_m x^m| <= |c_n| |x|^n (1 + q + q^2 + ...) <= 2 |c_n| |x|^n with
        // q = ratios[n] |x| < 1/2, and |c_n| <= |c_{n-1}| ratios[n-1] beyond the table.
        let (mut pow, mut cut) = (1.0f64, None);
        for n in 0..=self.coeffs.len() {
            let cn = match self.coeffs.get(n) {
                Some(c) => c.mag(),
                None => up(self.coeffs[n - 1].mag() * self.ratios[n - 1]),
            };
            let tail = up(up(2.0 * cn) * pow);
            if n >= 2
                && up(self.ratios[n] * xm) < 0.5
                && (tail <= SERIES_TAIL || n == self.coeffs.len())
            {
                cut = Some((n, tail));
                break;
            }
            pow = up(pow * xm);
        }
        let Some((n, tail)) = cut else {
            return Interval::new(f64::NAN, f64::NAN);
        };
        let head = self.coeffs[..n]
            .iter()
            .rev()
            .fold(Interval::ZERO, |acc, c| acc * x + *c);
        head.widen(tail)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_encloses_the_exact_result() {
        // 0.1 + 0.2 is not 0.3 in floats; the enclosure holds the exact sum either way.
        let s = Interval::point(0.1) + Interval::point(0.2);
        assert!(s.lo < s.hi && s.contains(0.1 + 0.2));
        let p = Interval::new(-1.0, 2.0) * Interval::new(-3.0, 0.5);
        assert!(p.encloses(Interval::new(-6.0, 3.0)));
        assert_eq!(Interval::new(-2.0, 1.0).sqr().lo, 0.0);
        assert!(Interval::new(-1.0, 1.0).recip().lo.is_nan());
        let nan = Interval::new(0.0, f64::INFINITY) * Interval::ZERO;
        assert!(!(nan.lo > -1.0), "0 * inf proves nothing");
    }

    #[test]
    fn elementary_functions_enclose_known_values() {
        let e = exp(Interval::point(1.0));
        assert!(e.contains(std::f64::consts::E));
        let a = atan(Interval::point(1.0));
        assert!(a.contains(std::f64::consts::FRAC_PI_4));
        let l = logistic(Interval::new(-800.0, 0.0));
        assert!(l.contains(0.5) && l.lo >= 0.0);
        assert!(logistic(Interval::point(0.0)).contains(0.5));
        let big = logistic(Interval::point(-745.0));
        assert!(
            big.hi > 0.0,
            "a tiny positive value keeps a positive upper end"
        );
    }

    #[test]
    fn shape_series_enclose_the_closed_forms() {
        let f0 = Series::shape(2, 0);
        let s0 = Series::shape(1, 0);
        let f1 = Series::shape(2, 1);
        let s1 = Series::shape(1, 1);
        for rho in [0.0f64, 0.3, 1.0, 2.0, 2.9, 4.0] {
            let x = Interval::point(rho * rho).widen(0.0);
            let tol = 4e-16;
            if rho > 0.0 {
                let r2 = rho * rho;
                let vers = 2.0 * (0.5 * rho).sin().powi(2);
                let exact = [
                    (f0.eval(x), vers / r2),
                    (s0.eval(x), rho.sin() / rho),
                    (f1.eval(x) * 2.0, (rho * rho.sin() - 2.0 * vers) / (r2 * r2)),
                    (s1.eval(x) * 2.0, (rho * rho.cos() - rho.sin()) / (r2 * rho)),
                ];
                for (k, (enc, v)) in exact.iter().enumerate() {
                    assert!(
                        enc.widen(tol * 8.0).contains(*v),
                        "function {k} at rho {rho}: {enc:?} vs {v}"
                    );
                    assert!(enc.hi - enc.lo < 1e-12, "tight: {enc:?}");
                }
            } else {
                assert!(f0.eval(x).contains(0.5) && s0.eval(x).contains(1.0));
                assert!(f1.eval(x).contains(-1.0 / 24.0) && s1.eval(x).contains(-1.0 / 6.0));
            }
        }
        assert!(
            f0.eval(Interval::point(1e6)).lo.is_nan(),
            "no bound far out"
        );
    }
}
