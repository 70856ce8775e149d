//! The numbers the enclosures are written in: plain intervals, and intervals carrying
//! enclosures of their first and second derivatives with respect to the tip position
//! (forward-mode automatic differentiation), for the Taylor form of `synth::prove`.
//!
//! A [`Taylor`] computed from a box encloses the value and gradient at the box's centre
//! and, for every point `eta` of the box, the value, gradient and Hessian. Every rule below
//! is the chain rule (or the product rule) with each factor enclosed over the box, so the
//! enclosures hold wherever the function is twice differentiable (everywhere the
//! enclosures are finite: a NaN end marks where they are not).

use std::ops::{Add, Mul, Neg, Sub};

use crate::interval::{self, Interval, Series};

/// What the generic enclosures need of a number type. The elementary functions are
/// provided once, through [`Num::apply`]: each says how to enclose `g`, `g'`, `g''` over
/// an interval, and the type applies the chain rule.
pub trait Num:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// Derivatives carried: 0, 1 or 2.
    const ORDER: usize;
    /// A constant interval (zero derivatives).
    fn constant(v: Interval) -> Self;
    /// `self * c` for a constant `c` (cheaper than `self * constant(c)`).
    fn mul_const(self, c: Interval) -> Self;
    /// The value's enclosure.
    fn value(self) -> Interval;
    /// `g(self)`, given `g3(u)` = enclosures of `g`, `g'`, `g''` over an interval `u` (the
    /// derivatives only as far as [`Num::ORDER`] asks).
    fn apply(self, g3: impl Fn(Interval) -> [Interval; 3]) -> Self;

    /// The same number with its enclosures tightened where the type can (see
    /// [`Taylor`]); the identity otherwise.
    fn tighten(self) -> Self {
        self
    }

    /// `self * s` for a float `s`.
    fn scale(self, s: f64) -> Self;
    /// `self^2`.
    fn sqr(self) -> Self {
        self.apply(|u| [u.sqr(), u * 2.0, Interval::point(2.0)])
    }
    /// `sqrt(self)`: `1 / (2 sqrt u)`, `-1 / (4 u sqrt u)`.
    fn sqrt(self) -> Self {
        self.apply(|u| {
            let r = u.sqrt();
            if Self::ORDER == 0 {
                return [r, Interval::ZERO, Interval::ZERO];
            }
            let g1 = (r * 2.0).recip();
            [r, g1, -(g1 * u.recip()) * 0.5]
        })
    }
    /// `1 / self`: `-1 / u^2`, `2 / u^3`.
    fn recip(self) -> Self {
        self.apply(|u| {
            let r = u.recip();
            let sq = r.sqr();
            [r, -sq, sq * r * 2.0]
        })
    }
    /// `atan(self)`: `1 / (1 + u^2)`, `-2u / (1 + u^2)^2`.
    fn atan(self) -> Self {
        self.apply(|u| {
            let g1 = (u.sqr() + 1.0).recip();
            [interval::atan(u), g1, -(u * g1.sqr()) * 2.0]
        })
    }
    /// `atan(self) / self` for `self >= 0` (1 at 0).
    fn atanc(self) -> Self {
        self.apply(|u| {
            if Self::ORDER == 0 {
                return [atanc(u), Interval::ZERO, Interval::ZERO];
            }
            let (g1, g2) = atanc_slopes(u);
            [atanc(u), g1, g2]
        })
    }
    /// The logistic sigmoid `s`: `s (1 - s)`, `s (1 - s) (1 - 2 s)`.
    fn logistic(self) -> Self {
        self.apply(|u| {
            let s = interval::logistic(u);
            // s (1 - s) = 1/4 - (s - 1/2)^2 over the enclosure of s.
            let g1 = Interval::point(0.25) - (s - Interval::point(0.5)).sqr();
            [s, g1, g1 * (Interval::point(1.0) - s * 2.0)]
        })
    }
    /// A shape function from its series and those of its first two derivatives.
    fn series(self, s: &[Series]) -> Self {
        self.apply(|u| {
            [0, 1, 2].map(|k| {
                if k <= Self::ORDER {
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
    const ORDER: usize = 0;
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
    fn apply(self, g3: impl Fn(Interval) -> [Interval; 3]) -> Self {
        g3(self)[0]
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
    if !(s.lo >= 0.0) {
        return Interval::new(f64::NAN, f64::NAN);
    }
    Interval::new(at(s.hi).lo, at(s.lo).hi)
}

/// The first two derivatives of `g(s) = atan(s) / s`: `g' = (1 / (1 + s^2) - g) / s` and
/// `g'' = (-2s / (1 + s^2)^2 - 2 g') / s`. Near 0, where those cancel, the series `g = 1 -
/// s^2/3 + s^4/5 - ...` (alternating, terms decreasing for `s < 1/2`) bounds them: `g' in
/// [-2s/3, 0]` and `g'' in [-2/3, -2/3 + 12 s^2 / 5]`.
fn atanc_slopes(s: Interval) -> (Interval, Interval) {
    if !(s.lo >= 0.0) {
        let nan = Interval::new(f64::NAN, f64::NAN);
        return (nan, nan);
    }
    let two_thirds = Interval::point(2.0) / (Interval::point(3.0));
    if s.lo < 0.05 && s.hi < 0.5 {
        let g1 = Interval::new(-(s * two_thirds).hi, 0.0);
        let g2 = Interval::new(-two_thirds.hi, (-two_thirds + s.sqr() * 2.4).hi);
        return (g1, g2);
    }
    let one = Interval::point(1.0);
    let q = (one + s.sqr()).recip();
    let g1 = (q - atanc(s)) / (s);
    let g2 = (-(s * q.sqr()) * 2.0 - g1 * 2.0) / (s);
    (g1, g2)
}

/// The index of the Hessian entry `(k, l)` in [`Taylor::h`].
pub const fn hess(k: usize, l: usize) -> usize {
    let (a, b) = if k <= l { (k, l) } else { (l, k) };
    [[0, 1, 2], [1, 3, 4], [2, 4, 5]][a][b]
}

/// The pairs `(k, l)`, `k <= l`, in the order of [`Taylor::h`].
const PAIRS: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

/// A function of the tip position over a box `c + t`: its value `cv` and gradient `cd` at
/// the centre `c`, its value `v`, gradient `d` and Hessian `h` over the box, all enclosed,
/// and the box's offsets `t` about `c`.
///
/// After each elementary function, and where [`Num::tighten`] is called, the box
/// enclosures are tightened by Taylor's theorem from the centre: `d_k in cd_k + sum_l h_kl t_l` and `v in cv + sum_k cd_k t_k + 1/2 sum_kl h_kl
/// t_k t_l` (each holds for every point of the box; so does their intersection with the
/// plain enclosure). Without it, a long chain such as `J(eta)` multiplies box-wide
/// enclosures that overestimate their range, and the Hessian's enclosure grows with the
/// box instead of staying near the true Hessian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Taylor {
    /// Value at the centre.
    pub cv: Interval,
    /// Gradient at the centre.
    pub cd: [Interval; 3],
    /// Value over the box.
    pub v: Interval,
    /// Gradient over the box.
    pub d: [Interval; 3],
    /// Hessian over the box, at [`hess`]`(k, l)`.
    pub h: [Interval; 6],
    /// The box's offsets about the centre along the axes the value depends on (zero for a
    /// constant; a binary operation takes the hull of its operands').
    pub t: [Interval; 3],
}

impl Taylor {
    /// Tip coordinate `k` on the box `[lo, hi]` about the centre `c` (a member).
    pub fn variable(lo: f64, c: f64, hi: f64, k: usize) -> Self {
        let mut d = [Interval::ZERO; 3];
        d[k] = Interval::point(1.0);
        let t = Interval::point(lo) - Interval::point(c);
        let t = t.hull(Interval::point(hi) - Interval::point(c));
        let mut tt = [Interval::ZERO; 3];
        tt[k] = t;
        Taylor {
            cv: Interval::point(c),
            cd: d,
            v: Interval::new(lo, hi),
            d,
            h: [Interval::ZERO; 6],
            t: tt,
        }
    }

    /// Tightens `v` and `d` from the centre (see the type's docs).
    fn tightened(mut self) -> Self {
        let t = self.t;
        for k in 0..3 {
            let from_centre = (0..3).fold(self.cd[k], |acc, l| acc + self.h[hess(k, l)] * t[l]);
            self.d[k] = meet(self.d[k], from_centre);
        }
        let mut quad = Interval::ZERO;
        for (q, (k, l)) in PAIRS.iter().enumerate() {
            let w = if k == l { 0.5 } else { 1.0 };
            quad = quad + self.h[q] * t[*k] * t[*l] * w;
        }
        let lin = (0..3).fold(self.cv, |acc, k| acc + self.cd[k] * t[k]);
        self.v = meet(self.v, lin + quad);
        self
    }
}

/// The intersection of two enclosures of the same numbers (NaN ends are ignored: the other
/// enclosure stands).
fn meet(a: Interval, b: Interval) -> Interval {
    Interval::new(a.lo.max(b.lo), a.hi.min(b.hi))
}

/// The offsets of a result: every operand's offsets cover the same box (a constant's are 0).
fn merge(a: &[Interval; 3], b: &[Interval; 3]) -> [Interval; 3] {
    [0, 1, 2].map(|k| a[k].hull(b[k]))
}

impl Add for Taylor {
    type Output = Taylor;
    fn add(self, b: Taylor) -> Taylor {
        Taylor {
            cv: self.cv + b.cv,
            cd: [0, 1, 2].map(|k| self.cd[k] + b.cd[k]),
            v: self.v + b.v,
            d: [0, 1, 2].map(|k| self.d[k] + b.d[k]),
            h: [0, 1, 2, 3, 4, 5].map(|k| self.h[k] + b.h[k]),
            t: merge(&self.t, &b.t),
        }
    }
}

impl Sub for Taylor {
    type Output = Taylor;
    fn sub(self, b: Taylor) -> Taylor {
        self + (-b)
    }
}

impl Neg for Taylor {
    type Output = Taylor;
    fn neg(self) -> Taylor {
        Taylor {
            cv: -self.cv,
            cd: self.cd.map(|x| -x),
            v: -self.v,
            d: self.d.map(|x| -x),
            h: self.h.map(|x| -x),
            t: self.t,
        }
    }
}

impl Mul for Taylor {
    type Output = Taylor;
    fn mul(self, b: Taylor) -> Taylor {
        // (uv)_k = u v_k + u_k v, (uv)_kl = u v_kl + u_kl v + u_k v_l + u_l v_k.
        Taylor {
            cv: self.cv * b.cv,
            cd: [0, 1, 2].map(|k| self.cv * b.cd[k] + self.cd[k] * b.cv),
            v: self.v * b.v,
            d: [0, 1, 2].map(|k| self.v * b.d[k] + self.d[k] * b.v),
            h: PAIRS.map(|(k, l)| {
                self.v * b.h[hess(k, l)]
                    + self.h[hess(k, l)] * b.v
                    + self.d[k] * b.d[l]
                    + self.d[l] * b.d[k]
            }),
            t: merge(&self.t, &b.t),
        }
    }
}

impl Num for Taylor {
    const ORDER: usize = 2;
    fn scale(self, s: f64) -> Self {
        Taylor {
            cv: self.cv * s,
            cd: self.cd.map(|x| x * s),
            v: self.v * s,
            d: self.d.map(|x| x * s),
            h: self.h.map(|x| x * s),
            t: self.t,
        }
    }
    fn constant(v: Interval) -> Self {
        Taylor {
            cv: v,
            cd: [Interval::ZERO; 3],
            v,
            d: [Interval::ZERO; 3],
            h: [Interval::ZERO; 6],
            t: [Interval::ZERO; 3],
        }
    }
    fn mul_const(self, c: Interval) -> Self {
        Taylor {
            cv: self.cv * c,
            cd: self.cd.map(|x| x * c),
            v: self.v * c,
            d: self.d.map(|x| x * c),
            h: self.h.map(|x| x * c),
            t: self.t,
        }
    }
    fn value(self) -> Interval {
        self.v
    }
    fn tighten(self) -> Self {
        self.tightened()
    }
    fn apply(self, g3: impl Fn(Interval) -> [Interval; 3]) -> Self {
        // (g o u)_k = g'(u) u_k, (g o u)_kl = g'(u) u_kl + g''(u) u_k u_l.
        let [gc, gc1, _] = g3(self.cv);
        let [g, g1, g2] = g3(self.v);
        Taylor {
            cv: gc,
            cd: self.cd.map(|dk| dk * gc1),
            v: g,
            d: self.d.map(|dk| dk * g1),
            h: PAIRS.map(|(k, l)| self.h[hess(k, l)] * g1 + self.d[k] * self.d[l] * g2),
            t: self.t,
        }
        .tightened()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `f(x) = x^2 sqrt(x) atan(x) / (1 + logistic(x))`, written once for any `Num`.
    fn f<T: Num>(x: T) -> T {
        let one = T::constant(Interval::point(1.0));
        x.sqr() * x.sqrt() * x.atan() * (one + x.logistic()).recip()
    }

    fn f64_f(x: f64) -> f64 {
        x * x * x.sqrt() * x.atan() / (1.0 + 1.0 / (1.0 + (-x).exp()))
    }

    fn fd(g: impl Fn(f64) -> f64, x: f64) -> (f64, f64) {
        let h = 1e-4;
        (
            (g(x + h) - g(x - h)) / (2.0 * h),
            (g(x + h) - 2.0 * g(x) + g(x - h)) / (h * h),
        )
    }

    #[test]
    fn derivatives_enclose_finite_differences() {
        for x0 in [0.3, 1.0, 2.5] {
            let (d1, d2) = fd(f64_f, x0);
            let p = f(Taylor::variable(x0, x0, x0, 0));
            assert!(p.cv.widen(1e-15).contains(f64_f(x0)));
            assert!(
                p.cd[0].widen(1e-6).contains(d1),
                "f' at {x0}: {:?} vs {d1}",
                p.cd[0]
            );
            assert!(
                p.h[hess(0, 0)].widen(1e-4).contains(d2),
                "f'' at {x0}: {:?} vs {d2}",
                p.h[0]
            );
            assert!(p.d[1].mag() < 1e-300, "no dependence on y");
            // Over a box the enclosures hold the values at every point inside.
            let b = f(Taylor::variable(x0 - 0.1, x0, x0 + 0.1, 0));
            for i in 0..=10 {
                let x = x0 - 0.1 + 0.02 * f64::from(i);
                let (d1, d2) = fd(f64_f, x);
                assert!(b.v.contains(f64_f(x)), "f at {x}: {:?}", b.v);
                assert!(
                    b.d[0].widen(1e-6).contains(d1),
                    "f' at {x}: {:?} vs {d1}",
                    b.d[0]
                );
                assert!(b.h[0].widen(1e-4).contains(d2));
            }
        }
    }

    #[test]
    fn atanc_near_and_away_from_zero() {
        let g = |s: f64| {
            if s == 0.0 {
                1.0
            } else {
                s.abs().atan() / s.abs()
            }
        };
        for s in [0.0, 0.01, 0.3, 2.0] {
            let p = Taylor::variable(s, s, s, 0).atanc();
            let (d1, d2) = fd(g, s);
            let d1 = if s == 0.0 { 0.0 } else { d1 };
            assert!(
                p.cd[0].widen(1e-7).contains(d1),
                "g' at {s}: {:?} vs {d1}",
                p.cd[0]
            );
            assert!(
                p.h[0].widen(1e-4).contains(d2),
                "g'' at {s}: {:?} vs {d2}",
                p.h[0]
            );
        }
    }
}
