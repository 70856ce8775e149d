//! Enclosures over a box of tip positions: the manipulator's own Jacobian `J(eta)` and the
//! rule weights `w_j(eta)`, written once for any [`Num`]: with intervals they hold the
//! exact values at every point of the box; with [`super::model::Model`] as quadratic
//! polynomials in the offset from the box's centre, within a remainder.
//! Property tests in `synth::prove` check them against `synth::kinematics` and
//! `synth::membership` at random points.

use super::imat::{self, IMat3, M3};
use super::num::Num;
use crate::interval::{Interval, Series, down, up};
use crate::mat3::Mat3;
use crate::membership::{RuleBase, Term};

/// A box of tip positions: one interval per axis x, y, z.
pub type Box3 = [Interval; 3];

/// What `J(eta)` is built from, enclosed once.
#[derive(Debug, Clone)]
pub struct Kinematics {
    /// An enclosure of the exact `T^-1`.
    t_inv: IMat3,
    /// `f0` and its first four derivatives in `x = rho^2`; the same for `s0`.
    f: [Series; 5],
    s: [Series; 5],
}

impl Kinematics {
    /// From the manipulator's `T` (the model: its float entries define the section) and the
    /// computed `T^-1`. With `E = I - T T^-1_computed` and `e = ||E||_inf < 1`, the exact
    /// inverse is `T^-1_computed (I - E)^-1`, so `||T^-1 - T^-1_computed||_inf <=
    /// ||T^-1_computed||_inf e / (1 - e)`, which bounds every entry; `None` if `e >= 1/2`.
    pub fn new(t: &Mat3, t_inv: &Mat3) -> Option<Self> {
        let (ti, tii) = (imat::point(t), imat::point(t_inv));
        let resid = imat::sub(&imat::point(&crate::mat3::IDENTITY), &imat::mul(&ti, &tii));
        let norm_inf = |m: &IMat3| {
            m.iter()
                .map(|row| {
                    row.iter()
                        .fold(Interval::ZERO, |a, v| a + Interval::point(v.mag()))
                        .hi
                })
                .fold(0.0f64, f64::max)
        };
        let e = norm_inf(&resid);
        if !(e < 0.5) {
            return None;
        }
        let bound = up(norm_inf(&tii) * up(e / down(1.0 - e)));
        Some(Kinematics {
            t_inv: tii.map(|row| row.map(|v| v.widen(bound))),
            f: [0, 1, 2, 3, 4].map(|k| Series::shape(2, k)),
            s: [0, 1, 2, 3, 4].map(|k| Series::shape(1, k)),
        })
    }

    /// `J(eta)` over the box (`synth::kinematics::Manipulator::jacobian`: `d eta / d (l, a,
    /// b)` times `T^-1`). NaN entries when the box reaches `z <= 0`, where the arc's
    /// parametrisation used here does not apply.
    pub fn jacobian<T: Num>(&self, b: &[T; 3]) -> M3<T> {
        let Some(arc) = Arc::of_end(*b, &self.f, &self.s) else {
            return [[T::constant(Interval::new(f64::NAN, f64::NAN)); 3]; 3];
        };
        imat::mul_const_right(&arc.dq, &self.t_inv)
    }
}

/// A section's arc from its end `q = (x, y, z)` (in the frame of its base), for any
/// [`Num`]: its bending coordinates `m = (l, a, b)`, `d q / d m`, and the shape functions
/// `(f0, f1, s0, s1)` at `rho^2`.
pub struct Arc<T> {
    /// `(l, a, b)`.
    pub m: [T; 3],
    /// `d q / d (l, a, b)`.
    pub dq: M3<T>,
    /// `f0`, `f1 = 2 f0'`, `s0`, `s1 = 2 s0'` at `rho^2`.
    pub shape: [T; 4],
}

impl<T: Num> Arc<T> {
    /// The arc to `q`, given the series of `f0`, `s0` and their first four derivatives;
    /// `None` where `z <= 0` may hold, where the parametrisation used here does not apply.
    pub fn of_end(q: [T; 3], f: &[Series; 5], s: &[Series; 5]) -> Option<Self> {
        let [x, y, z] = q;
        if !(z.value().lo > 0.0) {
            return None;
        }
        // r = |(x, y)|, s = r / z; the half bending angle is atan(s) (docs/conventions.md),
        // and t = atan2(r, z) / r = atanc(s) / z with atanc(s) = atan(s) / s.
        let r2 = x.sqr() + y.sqr();
        let zi = z.recip();
        let sr = r2.sqrt() * zi;
        let t = sr.atanc() * zi;
        let l = (r2 + z.sqr()) * t;
        let (a, b) = ((t * x).scale(2.0), (t * y).scale(2.0));
        // rho^2 = (2 atan(s))^2, the shape functions' argument; f1 = 2 f0'(x), s1 = 2 s0'(x).
        let rho2 = sr.atan().scale(2.0).sqr();
        let f0 = rho2.series(&f[0..4]);
        let f1 = rho2.series(&f[1..5]).scale(2.0);
        let s0 = rho2.series(&s[0..4]);
        let s1 = rho2.series(&s[1..5]).scale(2.0);
        let ab = a * b;
        let dq = [
            [a * f0, l * (f0 + a.sqr() * f1), l * ab * f1],
            [b * f0, l * ab * f1, l * (f0 + b.sqr() * f1)],
            [s0, l * a * s1, l * b * s1],
        ];
        Some(Arc {
            m: [l, a, b],
            dq,
            shape: [f0, f1, s0, s1],
        })
    }
}

/// A fuzzy term's grade over `v`: rise minus fall.
fn grade<T: Num>(term: &Term, v: T) -> T {
    let sig = |s: &crate::membership::Sigmoid| {
        (v - T::constant(Interval::point(s.at)))
            .mul_const(Interval::point(s.width).recip())
            .logistic()
    };
    let rise = term
        .rise
        .as_ref()
        .map_or(T::constant(Interval::point(1.0)), sig);
    let fall = term.fall.as_ref().map_or(T::constant(Interval::ZERO), sig);
    rise - fall
}

/// The rule weights over the box, eq. (25), into `out` (length `rules.len()`); `grades`
/// is scratch space, one entry per term of each variable (nothing is allocated).
pub fn weights<T: Num>(rules: &RuleBase, b: &[T; 3], grades: &mut [Vec<T>; 3], out: &mut [T]) {
    for (v, g) in grades.iter_mut().enumerate() {
        for (slot, term) in g.iter_mut().zip(&rules.vars[v].terms) {
            *slot = grade(term, b[v]);
        }
    }
    for (i, w) in out.iter_mut().enumerate() {
        let [tx, ty, tz] = rules.terms_of(i);
        *w = grades[0][tx] * grades[1][ty] * grades[2][tz];
    }
}

/// Scratch space for [`weights`].
pub fn grade_space<T: Num>(rules: &RuleBase) -> [Vec<T>; 3] {
    [0, 1, 2].map(|v| vec![T::constant(Interval::ZERO); rules.vars[v].terms.len()])
}
