//! The numbers the enclosures are written in: plain intervals, and the third-order Taylor
//! models of [`super::model`]. The elementary functions are written once, as enclosures of
//! `g`, `g'`, `g''` and `g'''` over an interval; a NaN end marks where they do not exist,
//! and proves nothing.

use std::ops::{Add, Mul, Neg, Sub};

use crate::interval::{self, Interval, Series};

/// The derivative orders `lo..=hi` an elementary function's enclosures are asked for (a
/// closure may skip the others: plain intervals ask for the value only, a Taylor model for
/// the value and two derivatives at a point and the third over a range).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Wanted {
    /// The lowest order.
    pub lo: usize,
    /// The highest order.
    pub hi: usize,
}

impl Wanted {
    /// Whether order `k` is asked for.
    pub fn has(self, k: usize) -> bool {
        (self.lo..=self.hi).contains(&k)
    }
}

/// What the generic enclosures need of a number type. The elementary functions are
/// provided once, through [`Num::apply`]: each says how to enclose `g` and its first three
/// derivatives over an interval, and the type composes (a Taylor model by Taylor's theorem
/// about its constant term).
pub trait Num:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// A constant interval (zero derivatives).
    fn constant(v: Interval) -> Self;
    /// `self * c` for a constant `c` (cheaper than `self * constant(c)`).
    fn mul_const(self, c: Interval) -> Self;
    /// The value's enclosure.
    fn value(self) -> Interval;
    /// The value's enclosure at the box's centre (the value's, for a plain interval).
    fn centre(self) -> Interval {
        self.value()
    }
    /// `g(self)`, given `g4(u, w)` = enclosures of `g`, `g'`, `g''`, `g'''` over an
    /// interval `u` (those of the orders `w` asks for; the rest may be anything).
    fn apply(self, g4: impl Fn(Interval, Wanted) -> [Interval; 4]) -> Self;

    /// `self * s` for a float `s`.
    fn scale(self, s: f64) -> Self;

    /// `sum_k x_k c_k` for constants `c_k` (`x` and `c` of one length; a type may bound
    /// the rounding of the whole sum at once).
    fn lincomb(x: &[Self], c: &[Interval]) -> Self {
        x.iter()
            .zip(c)
            .fold(Self::constant(Interval::ZERO), |acc, (xk, ck)| {
                acc + xk.mul_const(*ck)
            })
    }
    /// `sum_k a_k b_k` (`a` and `b` of one length; a type may bound the rounding of the
    /// whole sum at once).
    fn sum_of_products(a: &[Self], b: &[Self]) -> Self {
        a.iter()
            .zip(b)
            .fold(Self::constant(Interval::ZERO), |acc, (x, y)| acc + *x * *y)
    }
    /// `sum_k a_k b_k`.
    fn dot(a: [Self; 3], b: [Self; 3]) -> Self {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    /// `self^2`.
    fn sqr(self) -> Self {
        self.apply(|u, _| [u.sqr(), u * 2.0, Interval::point(2.0), Interval::ZERO])
    }
    /// `sqrt(self)`: `1 / (2 sqrt u)`, `-1 / (4 u sqrt u)`, `3 / (8 u^2 sqrt u)`.
    fn sqrt(self) -> Self {
        self.apply(|u, w| {
            let r = u.sqrt();
            if w.hi == 0 {
                return [r, Interval::ZERO, Interval::ZERO, Interval::ZERO];
            }
            let ui = u.recip();
            let g1 = (r * 2.0).recip();
            let g2 = -(g1 * ui) * 0.5;
            [r, g1, g2, -(g2 * ui) * 1.5]
        })
    }
    /// `1 / self`: `-1 / u^2`, `2 / u^3`, `-6 / u^4`.
    fn recip(self) -> Self {
        self.apply(|u, _| {
            let r = u.recip();
            let sq = r.sqr();
            [r, -sq, sq * r * 2.0, -(sq.sqr() * 6.0)]
        })
    }
    /// `atan(self)`: with `q = 1 / (1 + u^2)`, `q`, `-2 u q^2`, `(6 u^2 - 2) q^3`.
    fn atan(self) -> Self {
        self.apply(|u, _| {
            let q = (u.sqr() + 1.0).recip();
            let q2 = q.sqr();
            [
                interval::atan(u),
                q,
                -(u * q2) * 2.0,
                (u.sqr() * 6.0 - Interval::point(2.0)) * q2 * q,
            ]
        })
    }
    /// `atan(self) / self` for `self >= 0` (1 at 0).
    fn atanc(self) -> Self {
        self.apply(|u, w| {
            if w.hi == 0 {
                return [atanc(u), Interval::ZERO, Interval::ZERO, Interval::ZERO];
            }
            let (g1, g2, g3) = atanc_slopes(u);
            [atanc(u), g1, g2, g3]
        })
    }
    /// The logistic sigmoid `s`: with `p = s (1 - s)`, `p`, `p (1 - 2 s)`, `p (1 - 6 p)`.
    fn logistic(self) -> Self {
        self.apply(|u, _| {
            let s = interval::logistic(u);
            // s (1 - s) = 1/4 - (s - 1/2)^2 over the enclosure of s.
            let p = Interval::point(0.25) - (s - Interval::point(0.5)).sqr();
            let one = Interval::point(1.0);
            [s, p, p * (one - s * 2.0), p * (one - p * 6.0)]
        })
    }
    /// A shape function from its series and those of its first three derivatives.
    fn series(self, s: &[Series]) -> Self {
        self.apply(|u, w| {
            [0, 1, 2, 3].map(|k| {
                if w.has(k) {
                    s.get(k)
                        .map_or(Interval::new(f64::NAN, f64::NAN), |sk| sk.eval(u))
                } else {
                    Interval::ZERO
                }
            })
        })
    }
}

impl Num for Interval {
    fn scale(self, s: f64) -> Self {
        self * s
    }
    fn constant(v: Interval) -> Self {
        v
    }
    fn mul_const(self, c: Interval) -> Self {
        self * c
    }
    fn value(self) -> Interval {
        self
    }
    fn apply(self, g4: impl Fn(Interval, Wanted) -> [Interval; 4]) -> Self {
        g4(self, Wanted { lo: 0, hi: 0 })[0]
    }
}

/// `atan(s) / s` over `s >= 0` (1 at 0): decreasing, so its range over `[s.lo, s.hi]` is
/// `[atanc(s.hi), atanc(s.lo)]`, each end with the atan enclosure and the division rounded
/// the safe way.
fn atanc(s: Interval) -> Interval {
    let at = |v: f64| {
        if v == 0.0 {
            Interval::point(1.0)
        } else {
            let a = interval::atan(Interval::point(v));
            Interval::new(interval::down(a.lo / v), interval::up(a.hi / v).min(1.0))
        }
    };
    if !(s.lo >= 0.0 && s.hi >= s.lo) {
        return Interval::new(f64::NAN, f64::NAN);
    }
    Interval::new(at(s.hi).lo, at(s.lo).hi)
}

/// The first three derivatives of `g(s) = atan(s) / s`. From `s g = atan(s)`, with
/// `q = 1 / (1 + s^2)`:
///
/// ```text
/// g'   = (q - g) / s
/// g''  = (-2 s q^2 - 2 g') / s
/// g''' = ((6 s^2 - 2) q^3 - 3 g'') / s
/// ```
///
/// Near 0, where those cancel, the series `g = 1 - s^2/3 + s^4/5 - s^6/7 + ...` bounds
/// them: for `s < 1/2` each derivative's series alternates with decreasing terms, so it
/// lies between any two consecutive partial sums:
///
/// ```text
/// g'   in [-2s/3, -2s/3 + 4 s^3 / 5]
/// g''  in [-2/3 + 12 s^2 / 5 - 30 s^4 / 7, -2/3 + 12 s^2 / 5]
/// g''' in [24 s / 5 - 120 s^3 / 7, 24 s / 5]
/// ```
fn atanc_slopes(s: Interval) -> (Interval, Interval, Interval) {
    if !(s.lo >= 0.0 && s.hi >= s.lo) {
        let nan = Interval::new(f64::NAN, f64::NAN);
        return (nan, nan, nan);
    }
    if s.lo < 0.05 && s.hi < 0.5 {
        let frac = |a: f64, b: f64| Interval::point(a) / Interval::point(b);
        let (s2, s3) = (s.sqr(), s.sqr() * s);
        let between = |a: Interval, b: Interval| Interval::new(a.lo.min(b.lo), a.hi.max(b.hi));
        let g1a = -(s * frac(2.0, 3.0));
        let g2a = s2 * frac(12.0, 5.0) - frac(2.0, 3.0);
        let g3a = s * frac(24.0, 5.0);
        return (
            between(g1a, g1a + s3 * frac(4.0, 5.0)),
            between(g2a, g2a - s2.sqr() * frac(30.0, 7.0)),
            between(g3a, g3a - s3 * frac(120.0, 7.0)),
        );
    }
    let one = Interval::point(1.0);
    let q = (one + s.sqr()).recip();
    let g1 = (q - atanc(s)) / s;
    let g2 = (-(s * q.sqr()) * 2.0 - g1 * 2.0) / s;
    let g3 = ((s.sqr() * 6.0 - Interval::point(2.0)) * q.sqr() * q - g2 * 3.0) / s;
    (g1, g2, g3)
}

#[cfg(test)]
mod tests {
    use super::super::model::{Model, quad};
    use super::*;

    fn fd(g: impl Fn(f64) -> f64, x: f64) -> (f64, f64) {
        let h = 1e-4;
        (
            (g(x + h) - g(x - h)) / (2.0 * h),
            (g(x + h) - 2.0 * g(x) + g(x - h)) / (h * h),
        )
    }

    /// At a point, a model's coefficients are `g`, `g'` and `g'' / 2`.
    #[test]
    fn atanc_near_and_away_from_zero() {
        let g = |s: f64| {
            if s == 0.0 {
                1.0
            } else {
                s.abs().atan() / s.abs()
            }
        };
        // (Not at 0 itself: a model's range there reaches one float below 0, where the
        // enclosures of `atanc` are not defined.)
        for s in [1e-3, 0.01, 0.3, 2.0] {
            let p = Model::variables([s; 3], [s; 3], [s; 3])[0].atanc();
            let (d1, d2) = fd(g, s);
            assert!((p.c[0] - g(s)).abs() < 1e-12, "g at {s}: {p:?}");
            assert!((p.c[1] - d1).abs() < 1e-6, "g' at {s}: {} vs {d1}", p.c[1]);
            assert!(
                (2.0 * p.c[quad(0, 0)] - d2).abs() < 1e-4,
                "g'' at {s}: {} vs {d2}",
                2.0 * p.c[quad(0, 0)]
            );
            // Over a box the polynomial and remainder hold g at every point.
            let h = (0.5 * s).min(0.05);
            let m = Model::variables([s - h; 3], [s; 3], [s + h; 3])[0].atanc();
            for i in 0..=10 {
                let t = -h + 0.2 * h * f64::from(i);
                assert!(
                    m.at([t, 0.0, 0.0]).widen(1e-15).contains(g(s + t)),
                    "at {s} + {t}"
                );
            }
        }
    }
}
