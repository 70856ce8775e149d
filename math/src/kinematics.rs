//! Constant-curvature kinematics of a three-tendon continuum section (paper Section II,
//! conventions in `docs/conventions.md`).
//!
//! - configuration `q = (k, phi, l)`: curvature, bending-plane angle, arc length;
//! - task space `eta = (x, y, z)`: tip position, eq. (4);
//! - actuator space `u = (tau1, tau2, tau3)`: tendon lengths.
//!
//! Internally every map goes through the *bending coordinates* `(l, a, b)` with
//! `(a, b) = k l (cos phi, sin phi)`, the bending angle `theta = k l` as a vector in the
//! base plane. Tendon lengths are linear in them, `u = T (l, a, b)` with rows
//! `T_i = (1, -d cos psi_i, -d sin psi_i)` (from `tau_i = l (1 - k d cos(psi_i - phi))`),
//! and the tip position is an even, entire function of `rho = |(a, b)| = theta`:
//!
//! ```text
//! x = l a f0(rho),  y = l b f0(rho),  z = l s0(rho),
//! f0 = (1 - cos rho) / rho^2,  s0 = sin rho / rho.
//! ```
//!
//! So `eta(u)` and its Jacobian are smooth through the straight arm (`k = 0`), where
//! `phi` alone is undefined: nothing here divides by `k` or by `|(a, b)|`, and the
//! functions of `rho` switch to their Taylor series near 0. `Jh` and `Jg` of eqs. (9) and
//! (10) are provided as the paper writes them (they are singular at `k = 0`), and tests
//! check `J = Jh Jg` wherever both are defined.

use crate::mat3::{self, Mat3, Vec3};

/// Configuration-space point `q = (k, phi, l)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    /// Curvature `k` (1/m), non-negative.
    pub k: f64,
    /// Bending-plane angle `phi` (rad), in `(-pi, pi]`; 0 by convention on the straight arm.
    pub phi: f64,
    /// Arc length `l` (m).
    pub l: f64,
}

/// Bending coordinates `(l, a, b)`, `(a, b) = k l (cos phi, sin phi)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bend {
    l: f64,
    a: f64,
    b: f64,
}

impl Bend {
    fn from_config(q: &Config) -> Self {
        let theta = q.k * q.l;
        Bend {
            l: q.l,
            a: theta * q.phi.cos(),
            b: theta * q.phi.sin(),
        }
    }

    fn to_config(self) -> Config {
        let rho = self.a.hypot(self.b);
        let phi = if rho == 0.0 {
            0.0
        } else {
            self.b.atan2(self.a)
        };
        Config {
            k: rho / self.l,
            phi,
            l: self.l,
        }
    }

    fn as_vec(self) -> Vec3 {
        [self.l, self.a, self.b]
    }
}

/// The even functions of the bending angle `rho` that the kinematics is built from:
/// `f0 = (1 - cos rho)/rho^2`, `f1 = f0'(rho)/rho`, `s0 = sin rho / rho`, `s1 = s0'(rho)/rho`.
/// Taylor series in `rho^2` below `rho = 1` (no cancellation near the straight arm),
/// closed forms above.
#[derive(Debug, Clone, Copy)]
struct Shape {
    f0: f64,
    f1: f64,
    s0: f64,
    s1: f64,
}

const SERIES_BELOW: f64 = 1.0;
const SERIES_TERMS: usize = 11;

/// Taylor coefficients in `x = rho^2`: `c[n] = (-1)^n / (2n + off)!` for `f0` (off 2) and
/// `s0` (off 1); the derivative series use `2 (n + 1) c[n + 1]`.
const fn series(off: u32, derivative: bool) -> [f64; SERIES_TERMS] {
    let mut c = [0.0; SERIES_TERMS];
    let mut n = 0;
    while n < SERIES_TERMS {
        let m = if derivative { n + 1 } else { n };
        let mut fact = 1.0;
        let mut k = 2;
        while k <= 2 * m as u32 + off {
            fact *= k as f64;
            k += 1;
        }
        let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
        c[n] = if derivative {
            sign * 2.0 * m as f64 / fact
        } else {
            sign / fact
        };
        n += 1;
    }
    c
}

const F0: [f64; SERIES_TERMS] = series(2, false);
const F1: [f64; SERIES_TERMS] = series(2, true);
const S0: [f64; SERIES_TERMS] = series(1, false);
const S1: [f64; SERIES_TERMS] = series(1, true);

fn horner(c: &[f64; SERIES_TERMS], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, ci| acc * x + ci)
}

/// The shape functions from `rho^2` (no square root on the series side).
fn shape_sq(rho2: f64) -> Shape {
    if rho2 < SERIES_BELOW * SERIES_BELOW {
        shape_series(rho2)
    } else {
        shape_closed(rho2.sqrt())
    }
}

fn shape(rho: f64) -> Shape {
    shape_sq(rho * rho)
}

/// The series side, in `x = rho^2`.
fn shape_series(x: f64) -> Shape {
    Shape {
        f0: horner(&F0, x),
        f1: horner(&F1, x),
        s0: horner(&S0, x),
        s1: horner(&S1, x),
    }
}

fn shape_closed(rho: f64) -> Shape {
    {
        let (s, c) = rho.sin_cos();
        let r2 = rho * rho;
        let vers = 2.0 * (0.5 * rho).sin().powi(2); // 1 - cos rho without cancellation
        Shape {
            f0: vers / r2,
            f1: (rho * s - 2.0 * vers) / (r2 * r2),
            s0: s / rho,
            s1: (rho * c - s) / (r2 * rho),
        }
    }
}

/// Tip position from bending coordinates.
fn eta_of_bend(q: Bend) -> Vec3 {
    let sh = shape_sq(q.a * q.a + q.b * q.b);
    [q.l * q.a * sh.f0, q.l * q.b * sh.f0, q.l * sh.s0]
}

/// `d eta / d (l, a, b)`, smooth everywhere.
fn eta_bend_jacobian(q: Bend) -> Mat3 {
    let Bend { l, a, b } = q;
    let sh = shape_sq(a * a + b * b);
    [
        [a * sh.f0, l * (sh.f0 + a * a * sh.f1), l * a * b * sh.f1],
        [b * sh.f0, l * a * b * sh.f1, l * (sh.f0 + b * b * sh.f1)],
        [sh.s0, l * a * sh.s1, l * b * sh.s1],
    ]
}

/// Bending coordinates of a tip position, the inverse of eq. (4) written so that it is
/// smooth through the straight arm: `theta = 2 atan2(r, z)` (the chord to the tip makes
/// half the bending angle with the base tangent), `l = (r^2 + z^2) atan2(r, z) / r`.
/// `None` where no constant-curvature arc reaches `eta` with `l > 0` (on the axis at or
/// below the base).
fn bend_of_eta(eta: &Vec3) -> Option<Bend> {
    let [x, y, z] = *eta;
    if !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return None;
    }
    let r = x.hypot(y);
    // t = atan2(r, z) / r, with its limit 1/z on the axis.
    let t = if r == 0.0 {
        if z <= 0.0 {
            return None;
        }
        1.0 / z
    } else {
        r.atan2(z) / r
    };
    let l = (r * r + z * z) * t;
    (l > 0.0 && l.is_finite()).then_some(Bend {
        l,
        a: 2.0 * t * x,
        b: 2.0 * t * y,
    })
}

/// Tip position of one section in the frame of its base, from its bending coordinates
/// `m = (l, a, b)` (eq. 4 in the coordinates the module docs use; smooth through the
/// straight arm).
pub fn tip_of_bend(m: &Vec3) -> Vec3 {
    eta_of_bend(Bend {
        l: m[0],
        a: m[1],
        b: m[2],
    })
}

/// `d tip / d (l, a, b)` of [`tip_of_bend`], smooth everywhere.
pub fn tip_jacobian_of_bend(m: &Vec3) -> Mat3 {
    eta_bend_jacobian(Bend {
        l: m[0],
        a: m[1],
        b: m[2],
    })
}

/// The bending coordinates `(l, a, b)` of the arc from the base to `tip` (the inverse of
/// [`tip_of_bend`]); `None` where no arc reaches it.
pub fn bend_of_tip(tip: &Vec3) -> Option<Vec3> {
    bend_of_eta(tip).map(Bend::as_vec)
}

/// The orientation of a section's end in the frame of its base: the rotation by the
/// bending angle `rho = |(a, b)|` about the axis `(-b, a, 0) / rho`, no twist (Rodrigues:
/// `R = I + s0 [w]x + f0 [w]x^2` with `w = (-b, a, 0)`, smooth through the straight arm).
pub fn rotation_of_bend(m: &Vec3) -> Mat3 {
    let w = [-m[2], m[1], 0.0];
    let sh = shape_sq(m[1] * m[1] + m[2] * m[2]);
    let k = cross_matrix(&w);
    let k2 = mat3::mul(&k, &k);
    let mut r = mat3::IDENTITY;
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] += sh.s0 * k[i][j] + sh.f0 * k2[i][j];
        }
    }
    r
}

/// The orientation of a section's end in the frame of its base from the end's position
/// alone: `R = I + (2 / |p|^2) (z [w]x + [w]x^2)` with `w = (-y, x, 0)` (docs/kinematics.md,
/// "The end frame from the tip"). It equals [`rotation_of_bend`]`(`[`bend_of_tip`]`(p))`
/// (the chord makes half the bending angle with the base tangent, so `cos(rho/2) = z/|p|`
/// and `sin(rho/2) = r/|p|`), but takes no square root and no trigonometry: what a generated
/// module computes. `None` at the base (`p = 0`) or for a non-finite `p`.
pub fn rotation_of_tip(p: &Vec3) -> Option<Mat3> {
    let [x, y, z] = *p;
    let n2 = x * x + y * y + z * z;
    if !(n2 > 0.0 && n2.is_finite()) {
        return None;
    }
    let s = 2.0 / n2;
    let k = cross_matrix(&[-y, x, 0.0]);
    let k2 = mat3::mul(&k, &k);
    let mut r = mat3::IDENTITY;
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] += s * (z * k[i][j] + k2[i][j]);
        }
    }
    Some(r)
}

/// `d (R v) / d a` and `d (R v) / d b` for `R =` [`rotation_of_bend`]`(m)` and a fixed `v`
/// (`R` does not depend on `l`): with `w = (-b, a, 0)`, `d/da = d/dw_y` and `d/db =
/// -d/dw_x`, and `d (R v) / d w_i = s1 w_i (w x v) + s0 (e_i x v) + f1 w_i (w x (w x v)) +
/// f0 (e_i x (w x v) + w x (e_i x v))`.
pub fn rotation_derivatives(m: &Vec3, v: &Vec3) -> [Vec3; 2] {
    let w = [-m[2], m[1], 0.0];
    let sh = shape_sq(m[1] * m[1] + m[2] * m[2]);
    let wv = cross(&w, v);
    let wwv = cross(&w, &wv);
    let along = |i: usize| -> Vec3 {
        let mut e = [0.0; 3];
        e[i] = 1.0;
        let ev = cross(&e, v);
        let a = cross(&e, &wv);
        let b = cross(&w, &ev);
        [0, 1, 2].map(|r| {
            sh.s1 * w[i] * wv[r] + sh.s0 * ev[r] + sh.f1 * w[i] * wwv[r] + sh.f0 * (a[r] + b[r])
        })
    };
    let (dy, dx) = (along(1), along(0));
    [dy, dx.map(|x| -x)]
}

fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn cross_matrix(w: &Vec3) -> Mat3 {
    [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]]
}

/// Forward map `h`, eq. (4): tip position from `q = (k, phi, l)`.
pub fn h(q: &Config) -> Vec3 {
    eta_of_bend(Bend::from_config(q))
}

/// Inverse map `h^-1` (docs/conventions.md): `phi = atan2(y, x)`, `k = 2r/(r^2 + z^2)`,
/// `l = theta/k` with `theta` in `[0, 2 pi)` (in `(0, pi)` for `z > 0`). `None` where no
/// arc reaches `eta`.
pub fn h_inv(eta: &Vec3) -> Option<Config> {
    bend_of_eta(eta).map(Bend::to_config)
}

/// `Jh(q) = d eta / d q`, eq. (9), columns `(d/dk, d/dphi, d/dl)`. Row 3, column 1 is
/// `(k l cos(kl) - sin(kl)) / k^2` (the printed bracket is garbled). Written in
/// `theta = k l` so that it stays finite as `k -> 0`.
pub fn jh(q: &Config) -> Mat3 {
    let theta = q.k * q.l;
    let sh = shape(theta);
    let (sp, cp) = q.phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let l2 = q.l * q.l;
    // (kl sin kl + cos kl - 1)/k^2 = l^2 (s0 - f0);  (kl cos kl - sin kl)/k^2 = l^2 theta s1
    let dk_xy = l2 * (sh.s0 - sh.f0);
    let dphi = q.l * theta * sh.f0; // (1 - cos kl)/k
    [
        [cp * dk_xy, -sp * dphi, cp * st],
        [sp * dk_xy, cp * dphi, sp * st],
        [l2 * theta * sh.s1, 0.0, ct],
    ]
}

/// The workspace box, eq. (18): `[lo, hi]` per axis, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// x interval.
    pub x: [f64; 2],
    /// y interval.
    pub y: [f64; 2],
    /// z interval.
    pub z: [f64; 2],
}

impl Workspace {
    /// The intervals, in axis order.
    pub fn axes(&self) -> [[f64; 2]; 3] {
        [self.x, self.y, self.z]
    }

    /// Whether `eta` lies in the box (boundary included).
    pub fn contains(&self, eta: &Vec3) -> bool {
        self.axes()
            .iter()
            .zip(eta)
            .all(|([lo, hi], v)| lo <= v && v <= hi)
    }

    /// `n` evenly spaced values of axis `axis`, end points included.
    pub fn axis_grid(&self, axis: usize, n: usize) -> impl Iterator<Item = f64> {
        let [lo, hi] = self.axes()[axis];
        let n = n.max(2);
        (0..n).map(move |i| {
            if i + 1 == n {
                hi
            } else {
                lo + (hi - lo) * i as f64 / (n - 1) as f64
            }
        })
    }

    /// The `n x n x n` grid of the box, x outermost.
    pub fn grid(&self, n: usize) -> impl Iterator<Item = Vec3> + '_ {
        self.axis_grid(0, n).flat_map(move |x| {
            self.axis_grid(1, n)
                .flat_map(move |y| self.axis_grid(2, n).map(move |z| [x, y, z]))
        })
    }
}

/// Why a tendon geometry is refused ([`Manipulator::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GeometryError {
    /// The tendon distance `d` (m) is not positive and finite.
    Distance(f64),
    /// The tendon angles (degrees) do not determine the bending: two tendons coincide or
    /// are opposite.
    Angles([f64; 3]),
}

impl std::fmt::Display for GeometryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GeometryError::Distance(d) => write!(
                f,
                "tendon distance d must be positive and finite, found {}",
                crate::text::Num(*d)
            ),
            GeometryError::Angles(a) => write!(
                f,
                "tendon angles {a:?} do not determine the bending (two tendons coincide or are opposite)"
            ),
        }
    }
}

impl std::error::Error for GeometryError {}

/// The linear map from one section's bending coordinates to the coordinates its commands
/// are given in, `u = T (l, a, b)`, with the section's Jacobian in those coordinates. For
/// the paper's section `T` is [`Manipulator::t`], the tendon lengths' map; for an arm of more
/// tendons than task coordinates the commands are the law's rates `v` (tendon speeds `R v`)
/// and `T = R' C` (docs/kinematics.md, "Commands in the range of C"). The prover takes it:
/// its float entries define the section, and the prover encloses `T`'s exact inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandMap {
    t: Mat3,
    t_inv: Mat3,
}

impl CommandMap {
    /// The map `T`, with its inverse as computed; `None` when `T` is singular or its inverse
    /// not finite.
    pub fn new(t: Mat3) -> Option<Self> {
        let t_inv = mat3::inverse(&t)?;
        t_inv
            .iter()
            .flatten()
            .all(|v| v.is_finite())
            .then_some(CommandMap { t, t_inv })
    }

    /// `T`.
    pub fn t(&self) -> Mat3 {
        self.t
    }

    /// `T^-1` as computed (the prover bounds its distance to the exact inverse).
    pub fn t_inv(&self) -> Mat3 {
        self.t_inv
    }

    /// `J(eta) = (d eta / d (l, a, b)) T^-1`, the tip's velocity per unit command. `None`
    /// where no arc reaches `eta`.
    pub fn jacobian(&self, eta: &Vec3) -> Option<Mat3> {
        bend_of_eta(eta).map(|q| mat3::mul(&eta_bend_jacobian(q), &self.t_inv))
    }
}

/// A three-tendon continuum section: tendons at distance `d` from the backbone, at angles
/// `psi_i` around it.
#[derive(Debug, Clone, PartialEq)]
pub struct Manipulator {
    d: f64,
    psi: [f64; 3],
    psi_deg: [f64; 3],
    /// `u = T (l, a, b)`.
    t: Mat3,
    /// `(l, a, b) = T^-1 u`.
    t_inv: Mat3,
}

impl Manipulator {
    /// The section for tendon distance `d` (m) and tendon angles `psi_deg` (degrees).
    /// Fails when `d` is not positive and finite or the angles do not determine the
    /// bending (two tendons at the same angle).
    pub fn new(d: f64, psi_deg: [f64; 3]) -> Result<Self, GeometryError> {
        if !(d > 0.0 && d.is_finite()) {
            return Err(GeometryError::Distance(d));
        }
        let psi = psi_deg.map(f64::to_radians);
        let t = psi.map(|p| [1.0, -d * p.cos(), -d * p.sin()]);
        let cond = mat3::condition_number(&t) * d; // scale-free: columns 2, 3 carry d
        if !(cond.is_finite() && cond < 1e6) {
            return Err(GeometryError::Angles(psi_deg));
        }
        let t_inv = mat3::inverse(&t).ok_or(GeometryError::Angles(psi_deg))?;
        Ok(Manipulator {
            d,
            psi,
            psi_deg,
            t,
            t_inv,
        })
    }

    /// Tendon distance from the backbone (m).
    pub fn d(&self) -> f64 {
        self.d
    }

    /// Tendon angles (rad).
    pub fn psi(&self) -> [f64; 3] {
        self.psi
    }

    /// Tendon angles (degrees), as given.
    pub fn psi_deg(&self) -> [f64; 3] {
        self.psi_deg
    }

    /// `T`, with `u = T (l, a, b)`: rows `(1, -d cos psi_i, -d sin psi_i)`.
    pub fn t(&self) -> Mat3 {
        self.t
    }

    /// `T^-1` as computed (the prover bounds its distance to the exact inverse).
    pub fn t_inv(&self) -> Mat3 {
        self.t_inv
    }

    fn bend_of_u(&self, u: &Vec3) -> Bend {
        let [l, a, b] = mat3::mul_vec(&self.t_inv, u);
        Bend { l, a, b }
    }

    fn u_of_bend(&self, q: Bend) -> Vec3 {
        mat3::mul_vec(&self.t, &q.as_vec())
    }

    /// Forward map `g`: configuration from tendon lengths (for the default angles this is
    /// Webster and Jones' eqs. 17-19: `l = mean(tau)`, `phi = atan2(sqrt(3)(tau2 + tau3 -
    /// 2 tau1), 3 (tau2 - tau3))`, `k = 2 tau_sqrt / (d tau_sum)`).
    pub fn g(&self, u: &Vec3) -> Config {
        self.bend_of_u(u).to_config()
    }

    /// Inverse map `g^-1`: `tau_i = l (1 - k d cos(psi_i - phi))`.
    pub fn g_inv(&self, q: &Config) -> Vec3 {
        self.u_of_bend(Bend::from_config(q))
    }

    /// Tip position from tendon lengths, `f = h o g`, eq. (6).
    pub fn forward(&self, u: &Vec3) -> Vec3 {
        eta_of_bend(self.bend_of_u(u))
    }

    /// Tendon lengths that put the tip at `eta`, `u = g^-1(h^-1(eta))`. `None` where no
    /// arc reaches `eta`.
    pub fn tendon_lengths(&self, eta: &Vec3) -> Option<Vec3> {
        bend_of_eta(eta).map(|q| self.u_of_bend(q))
    }

    /// `Jg(u) = dq/du`, eq. (10), rows `(k, phi, l)`. Singular on the straight arm, where
    /// `phi` is undefined: entries there are not finite.
    pub fn jg(&self, u: &Vec3) -> Mat3 {
        let Bend { l, a, b } = self.bend_of_u(u);
        let rho = a.hypot(b);
        let dq_dbend = [
            [-rho / (l * l), a / (rho * l), b / (rho * l)],
            [0.0, -b / (rho * rho), a / (rho * rho)],
            [1.0, 0.0, 0.0],
        ];
        mat3::mul(&dq_dbend, &self.t_inv)
    }

    /// Jacobian `J(u) = d eta / d u`, eq. (8), from tendon lengths; equals `Jh(g(u)) Jg(u)`
    /// and stays finite on the straight arm.
    pub fn jacobian_u(&self, u: &Vec3) -> Mat3 {
        mat3::mul(&eta_bend_jacobian(self.bend_of_u(u)), &self.t_inv)
    }

    /// Jacobian `J(eta) = J(g^-1(h^-1(eta)))`, eq. (17). `None` where no arc reaches `eta`.
    pub fn jacobian(&self, eta: &Vec3) -> Option<Mat3> {
        self.command_map().jacobian(eta)
    }

    /// The tendon lengths' map `T` as a [`CommandMap`].
    pub fn command_map(&self) -> CommandMap {
        CommandMap {
            t: self.t,
            t_inv: self.t_inv,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> Manipulator {
        Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap()
    }

    #[test]
    fn shape_series_and_closed_forms_agree() {
        for rho in [0.3, 0.7, SERIES_BELOW, 1.3, 2.0] {
            let (a, b) = (shape_series(rho * rho), shape_closed(rho));
            for (p, q) in [(a.f0, b.f0), (a.f1, b.f1), (a.s0, b.s0), (a.s1, b.s1)] {
                assert!((p - q).abs() <= 1e-12 * q.abs(), "rho = {rho}: {p} vs {q}");
            }
        }
        let z = shape(0.0);
        assert_eq!(
            (z.f0, z.f1, z.s0, z.s1),
            (0.5, -1.0 / 12.0, 1.0, -1.0 / 3.0)
        );
    }

    #[test]
    fn webster_jones_closed_form_matches_general_g() {
        let m = paper();
        let u: Vec3 = [0.081, 0.0745, 0.0778];
        let q = m.g(&u);
        let [t1, t2, t3] = u;
        let l = (t1 + t2 + t3) / 3.0;
        let phi = (3f64.sqrt() * (t2 + t3 - 2.0 * t1)).atan2(3.0 * (t2 - t3));
        let sq = (t1 * t1 + t2 * t2 + t3 * t3 - t1 * t2 - t1 * t3 - t2 * t3).sqrt();
        let k = 2.0 * sq / (0.005 * (t1 + t2 + t3));
        assert!(
            (q.l - l).abs() < 1e-15 && (q.phi - phi).abs() < 1e-12 && (q.k - k).abs() < 1e-10 * k
        );
    }

    #[test]
    fn paper_jg_eq10_matches() {
        let m = paper();
        let u: Vec3 = [0.081, 0.0745, 0.0778];
        let [t1, t2, t3] = u;
        let d = 0.005;
        let sum = t1 + t2 + t3;
        let sq = (t1 * t1 + t2 * t2 + t3 * t3 - t1 * t2 - t1 * t3 - t2 * t3).sqrt();
        let den = d * sum * sum * sq;
        let s3 = 3f64.sqrt();
        let printed = [
            [
                3.0 * (t1 * t2 + t1 * t3 - t2 * t2 - t3 * t3) / den,
                -3.0 * (t1 * t1 - t1 * t2 - t2 * t3 + t3 * t3) / den,
                -3.0 * (t1 * t1 - t1 * t3 - t2 * t3 + t2 * t2) / den,
            ],
            [
                s3 * (t3 - t2) / (2.0 * sq * sq),
                s3 * (t1 - t3) / (2.0 * sq * sq),
                s3 * (t2 - t1) / (2.0 * sq * sq),
            ],
            [1.0 / 3.0; 3],
        ];
        let jg = m.jg(&u);
        for i in 0..3 {
            for j in 0..3 {
                let tol = 1e-10 * printed[i][j].abs().max(1.0);
                assert!(
                    (jg[i][j] - printed[i][j]).abs() < tol,
                    "Jg[{i}][{j}] = {} vs {}",
                    jg[i][j],
                    printed[i][j]
                );
            }
        }
    }

    #[test]
    fn straight_arm_is_finite_and_nonsingular() {
        let m = paper();
        let eta = [0.0, 0.0, 0.1];
        let q = h_inv(&eta).unwrap();
        assert_eq!((q.k, q.phi), (0.0, 0.0));
        assert!((q.l - 0.1).abs() < 1e-15);
        let j = m.jacobian(&eta).unwrap();
        assert!(mat3::is_finite(&j));
        assert!(mat3::condition_number(&j).is_finite());
        let back = h(&q);
        assert!(back[0] == 0.0 && back[1] == 0.0 && (back[2] - 0.1).abs() < 1e-16);
        // Approaching the axis, J converges to its value on it.
        let near = m.jacobian(&[1e-9, -2e-9, 0.1]).unwrap();
        assert!(mat3::max_abs(&mat3::add_scaled(&near, -1.0, &j)) < 1e-6);
        assert!(mat3::is_finite(&jh(&q)));
    }

    #[test]
    fn unreachable_points_are_refused() {
        assert!(h_inv(&[0.0, 0.0, 0.0]).is_none());
        assert!(h_inv(&[0.0, 0.0, -0.1]).is_none());
        assert!(h_inv(&[f64::NAN, 0.0, 0.1]).is_none());
        assert!(Manipulator::new(0.0, [90.0, 210.0, 330.0]).is_err());
        assert!(Manipulator::new(0.005, [90.0, 90.0, 330.0]).is_err());
    }
}
