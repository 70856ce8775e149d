//! The loop with the arm's first bending mode, as matrices a certificate can be stated on
//! (docs/dynamics.md, "A certificate with the mode").
//!
//! With `p = eta_c - eta_r` (the commanded pose's error), `q = eta - eta_r` (the measured
//! tip's), the tip rate scaled by the mode's frequency `w = eta' / omega`, and for integral
//! action the integrator `z`, the law `u' = F q + K z` on the plant `B` gives (eq. D5)
//!
//! ```text
//! p' = B F q + B K z - B_r r
//! q' = omega w - B_r r
//! w' = omega (p - q) - 2 zeta omega w
//! z' = q
//! ```
//!
//! The state matrix is affine in `(omega, 2 zeta omega)` (the scaling `eta' / omega` makes it
//! so) and in the plant: a common Lyapunov matrix at the four corners of the mode's range
//! and every plant vertex holds on the whole range. The plant's rule is taken at the
//! commanded pose and the controller's at the tip, which differ while the mode rings, so
//! every ordered pair `(i, j)` is a vertex (not only the symmetric sums of Theorem 1).
//!
//! At a sample rate the controller holds `u` for a tick while the mode moves: the exact
//! zero-order-hold model of the tick (eq. D6) is `x[k+1] = (Phi (x) I + gamma e_q' (x) B F)
//! x[k] + gamma (x) B K z[k]`, `z[k+1] = z[k] + T q[k]`, with `Phi = exp(A_s T)` and `gamma =
//! int_0^T exp(A_s s) e_p ds` of the scalar mode matrix `A_s`. It is not affine in the mode,
//! so the sampled condition holds at samples of the range, and says so.
//!
//! The matrices here are plain data: the conditions and their check are in
//! [`crate::modal::check`], the SDP that finds a Lyapunov matrix in [`crate::lmi::family`].

mod check;

pub use check::{Condition, ModalCertificate, ModalProblem, Site, check, margins};

use crate::dense::Square;
use crate::dynamics::Mode;
use crate::mat3::{self, Mat3};
use crate::text::Num;

/// `exp(A)` by scaling and squaring a Taylor series (degree 20 after halving `A` until its
/// norm is at most 1/2: the truncation error is below `0.5^21 / 21!`, far under f64's
/// round-off); one fixed sequence of operations, so every machine gets the same bits.
pub fn expm(a: &Square) -> Square {
    let n = a.n;
    let norm = a.norm_inf();
    let mut squarings = 0u32;
    let mut scale = 1.0;
    while norm * scale > 0.5 && squarings < 64 {
        scale *= 0.5;
        squarings += 1;
    }
    let a = Square {
        n,
        v: a.v.iter().map(|x| x * scale).collect(),
    };
    let mut sum = Square::identity(n, 1.0);
    let mut term = Square::identity(n, 1.0);
    for k in 1..=20u32 {
        term = term.mul(&a);
        let inv = 1.0 / f64::from(k);
        term.v.iter_mut().for_each(|x| *x *= inv);
        sum.v.iter_mut().zip(&term.v).for_each(|(s, t)| *s += t);
    }
    for _ in 0..squarings {
        sum = sum.mul(&sum);
    }
    sum
}

/// The mode's range a certificate holds for: frequencies and damping ratios, each a closed
/// interval (`synthesis.mode`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ModeRange {
    /// `[f_lo, f_hi]` (Hz).
    pub frequency_hz: [f64; 2],
    /// `[zeta_lo, zeta_hi]`.
    pub damping_ratio: [f64; 2],
}

impl ModeRange {
    /// The corners of the range in `(omega, 2 zeta omega)`: for a fixed `zeta` the second is
    /// linear in `omega`, so the range is exactly the quadrilateral of these four points,
    /// and a condition affine in both holds on all of it when it holds here.
    pub fn vertices(&self) -> [Mode; 4] {
        let [f0, f1] = self.frequency_hz;
        let [z0, z1] = self.damping_ratio;
        [(f0, z0), (f1, z0), (f1, z1), (f0, z1)].map(|(f, z)| Mode {
            frequency_hz: f,
            damping_ratio: z,
        })
    }

    /// `n` frequencies by `n` damping ratios, evenly spaced, ends included (the sampled
    /// condition's samples; one point per axis where the interval is a point).
    pub fn samples(&self, n: usize) -> Vec<Mode> {
        let axis = |[lo, hi]: [f64; 2]| -> Vec<f64> {
            if lo == hi || n < 2 {
                return vec![lo];
            }
            let k = n - 1;
            (0..n)
                .map(|i| lo + (hi - lo) * (i as f64) / (k as f64))
                .collect()
        };
        let mut out = Vec::new();
        for f in axis(self.frequency_hz) {
            for z in axis(self.damping_ratio) {
                out.push(Mode {
                    frequency_hz: f,
                    damping_ratio: z,
                });
            }
        }
        out
    }

    /// The four cells of the range halved in frequency and in damping ratio (low
    /// frequencies first, then low damping ratios).
    pub fn split(&self) -> [ModeRange; 4] {
        let half = |[a, b]: [f64; 2]| [[a, 0.5 * (a + b)], [0.5 * (a + b), b]];
        let [f0, f1] = half(self.frequency_hz);
        let [z0, z1] = half(self.damping_ratio);
        [(f0, z0), (f0, z1), (f1, z0), (f1, z1)].map(|(f, z)| ModeRange {
            frequency_hz: f,
            damping_ratio: z,
        })
    }

    /// `6 to 12 Hz, damping ratio 0.2 to 1`.
    pub fn describe(&self) -> String {
        let span = |[a, b]: [f64; 2]| {
            if a == b {
                format!("{}", Num(a))
            } else {
                format!("{} to {}", Num(a), Num(b))
            }
        };
        format!(
            "{} Hz, damping ratio {}",
            span(self.frequency_hz),
            span(self.damping_ratio)
        )
    }
}

/// One gain set of the controller: `F_j`, and `K_j` with integral action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gain {
    /// `F_j`.
    pub f: Mat3,
    /// `K_j`.
    pub k: Option<Mat3>,
}

/// The order of the loop with the mode: 9, or 12 with an integrator.
pub fn order(integral: bool) -> usize {
    if integral { 12 } else { 9 }
}

/// The scalar mode matrix `A_s` in `(p, q, w)`: `q' = omega w`, `w' = omega (p - q) - 2 zeta
/// omega w` (eq. D5 without the control).
fn mode_block(mode: &Mode) -> [[f64; 3]; 3] {
    let w = mode.omega();
    let c = 2.0 * mode.damping_ratio * w;
    [[0.0, 0.0, 0.0], [0.0, 0.0, w], [w, -w, -c]]
}

/// Adds `s * m` to the 3 x 3 block with its top-left corner at `(r0, c0)`.
fn add_block(a: &mut Square, (r0, c0): (usize, usize), m: &Mat3, s: f64) {
    for (i, row) in m.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            a.set(r0 + i, c0 + j, a.at(r0 + i, c0 + j) + s * v);
        }
    }
}

/// `m (x) I_3` into the top-left 9 x 9: block `(r, c)` is `m[r][c] I`.
fn put_kron_identity(a: &mut Square, m: &[[f64; 3]; 3]) {
    for (br, row) in m.iter().enumerate() {
        for (bc, v) in row.iter().enumerate() {
            for i in 0..3 {
                a.set(3 * br + i, 3 * bc + i, *v);
            }
        }
    }
}

/// The continuous loop's state matrix with plant `b`, gain `g` and `mode` (eq. D5), in the
/// state `[p; q; w; z]` (three entries each).
pub fn continuous(b: &Mat3, g: &Gain, mode: &Mode) -> Square {
    let mut a = Square::zeros(order(g.k.is_some()));
    put_kron_identity(&mut a, &mode_block(mode));
    add_block(&mut a, (0, 3), &mat3::mul(b, &g.f), 1.0);
    if let Some(k) = &g.k {
        add_block(&mut a, (0, 9), &mat3::mul(b, k), 1.0);
        add_block(&mut a, (9, 3), &mat3::IDENTITY, 1.0); // z' = q
    }
    a
}

/// The zero-order hold of the mode over one tick `T` (eq. D6): `Phi = exp(A_s T)` and
/// `gamma = int_0^T exp(A_s s) e_p ds`, from the exponential of `[[A_s, e_p], [0, 0]] T`.
pub fn hold(mode: &Mode, period: f64) -> ([[f64; 3]; 3], [f64; 3]) {
    let s = mode_block(mode);
    let mut m = Square::zeros(4);
    for (r, row) in s.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            m.set(r, c, v * period);
        }
    }
    m.set(0, 3, period);
    let e = expm(&m);
    let phi = [0, 1, 2].map(|r| [0, 1, 2].map(|c| e.at(r, c)));
    (phi, [e.at(0, 3), e.at(1, 3), e.at(2, 3)])
}

/// The sampled loop's matrix over one tick (eq. D6) with plant `b`, gain `g`, `mode` and
/// period `T`: `z` steps by `T q` after the command used it.
pub fn discrete(b: &Mat3, g: &Gain, mode: &Mode, period: f64) -> Square {
    let (phi, gamma) = hold(mode, period);
    let mut a = Square::zeros(order(g.k.is_some()));
    put_kron_identity(&mut a, &phi);
    let bf = mat3::mul(b, &g.f);
    let bk = g.k.as_ref().map(|k| mat3::mul(b, k));
    for (br, gam) in gamma.iter().enumerate() {
        add_block(&mut a, (3 * br, 3), &bf, *gam);
        if let Some(bk) = &bk {
            add_block(&mut a, (3 * br, 9), bk, *gam);
        }
    }
    if bk.is_some() {
        add_block(&mut a, (9, 3), &mat3::IDENTITY, period);
        add_block(&mut a, (9, 9), &mat3::IDENTITY, 1.0);
    }
    a
}

/// The reference input's matrix (`order x m`, row-major): `-B_r` in the `p` and `q` rows.
pub fn input(b_r: &[Vec<f64>; 3], integral: bool) -> Vec<f64> {
    let (n, m) = (order(integral), b_r[0].len());
    let mut out = vec![0.0; n * m];
    for blk in 0..2 {
        for i in 0..3 {
            for c in 0..m {
                out[(3 * blk + i) * m + c] = -b_r[i][c];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diag(v: f64) -> Mat3 {
        [[v, 0.0, 0.0], [0.0, v, 0.0], [0.0, 0.0, v]]
    }

    /// `B F = -lambda I`: the continuous loop is Hurwitz exactly when `lambda < 2 zeta omega`
    /// (eq. D3; the scaling of the tip rate is a similarity).
    #[test]
    fn the_continuous_loop_obeys_the_routh_bound() {
        let mode = Mode {
            frequency_hz: 7.0,
            damping_ratio: 0.27,
        };
        let bound = 2.0 * mode.damping_ratio * mode.omega();
        for (lambda, stable) in [(0.9 * bound, true), (1.1 * bound, false), (1.0, true)] {
            let g = Gain {
                f: diag(-lambda),
                k: None,
            };
            let a = continuous(&diag(1.0), &g, &mode).spectral_abscissa();
            assert_eq!(a < 0.0, stable, "lambda {lambda}: {a}");
        }
    }

    /// The hold's matrices against a fine Runge-Kutta integration of one tick with the
    /// command held: an independent construction of eq. (D6).
    #[test]
    fn the_hold_matches_an_integration_of_the_tick() {
        let mode = Mode {
            frequency_hz: 11.0,
            damping_ratio: 0.2,
        };
        let t = 0.025;
        let b = [[0.9, 0.1, -0.2], [0.05, 1.1, 0.3], [-0.1, 0.2, 0.8]];
        let g = Gain {
            f: [[-3.0, 0.5, 0.0], [0.2, -4.0, 0.1], [0.0, 0.3, -2.5]],
            k: Some(diag(-1.5)),
        };
        let ad = discrete(&b, &g, &mode, t);
        let ac = continuous(&b, &g, &mode);
        for col in 0..12 {
            let mut x: Vec<f64> = (0..12).map(|k| f64::from(u8::from(k == col))).collect();
            // u held: the p rows' rate B (F q0 + K z0) is constant over the tick, z too.
            let held: Vec<f64> = (0..3)
                .map(|i| (3..6).chain(9..12).map(|k| ac.at(i, k) * x[k]).sum())
                .collect();
            let z0: Vec<f64> = x[9..12].to_vec();
            let q0: Vec<f64> = x[3..6].to_vec();
            let rate = |x: &[f64]| -> Vec<f64> {
                let mut d = vec![0.0; 12];
                d[..3].copy_from_slice(&held);
                for (r, dr) in d.iter_mut().enumerate().take(9).skip(3) {
                    *dr = (0..9).map(|k| ac.at(r, k) * x[k]).sum();
                }
                d
            };
            let steps = 4000;
            let h = t / f64::from(steps);
            for _ in 0..steps {
                let k1 = rate(&x);
                let x2: Vec<f64> = x.iter().zip(&k1).map(|(a, b)| a + 0.5 * h * b).collect();
                let k2 = rate(&x2);
                let x3: Vec<f64> = x.iter().zip(&k2).map(|(a, b)| a + 0.5 * h * b).collect();
                let k3 = rate(&x3);
                let x4: Vec<f64> = x.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
                let k4 = rate(&x4);
                for k in 0..12 {
                    x[k] += h / 6.0 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k]);
                }
            }
            for i in 0..3 {
                x[9 + i] = z0[i] + t * q0[i];
            }
            for (r, xr) in x.iter().enumerate() {
                assert!(
                    (ad.at(r, col) - xr).abs() < 1e-10,
                    "({r}, {col}): {} against {xr}",
                    ad.at(r, col)
                );
            }
        }
    }

    #[test]
    fn the_exponential_of_a_rotation_is_a_rotation() {
        let th = 2.5;
        let a = Square {
            n: 2,
            v: vec![0.0, -th, th, 0.0],
        };
        let e = expm(&a);
        let want = [th.cos(), -th.sin(), th.sin(), th.cos()];
        for (got, w) in e.v.iter().zip(want) {
            assert!((got - w).abs() < 1e-14, "{got} {w}");
        }
    }

    /// A condition affine in `(omega, 2 zeta omega)` on the four vertices covers the range:
    /// every sample is a convex combination of them in those coordinates.
    #[test]
    fn the_vertices_span_every_sample() {
        let range = ModeRange {
            frequency_hz: [6.0, 12.0],
            damping_ratio: [0.2, 1.0],
        };
        let coords = |m: &Mode| (m.omega(), 2.0 * m.damping_ratio * m.omega());
        let v = range.vertices().map(|m| coords(&m));
        for m in range.samples(7) {
            let (w, c) = coords(&m);
            // The quadrilateral's edges: omega within range; c between the two rays.
            assert!(w >= v[0].0 - 1e-9 && w <= v[1].0 + 1e-9);
            let (lo, hi) = (v[0].1 / v[0].0, v[3].1 / v[3].0);
            assert!(c >= lo * w - 1e-9 && c <= hi * w + 1e-9);
        }
        assert_eq!(range.samples(7).len(), 49);
        assert_eq!(range.describe(), "6 to 12 Hz, damping ratio 0.2 to 1");
    }
}
