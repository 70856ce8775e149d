//! The integer-only controller (`output.float = "fixed"`): the generator picks every
//! Q-format from the workspace and the gains, builds the sigmoid table, proves in exact
//! integer arithmetic that no intermediate can overflow, and bounds the difference between
//! the integer controller and the exact eq. (29). `docs/fixed-point.md` derives each step.
//!
//! The arithmetic the generated code performs, for inputs within [`FixedDesign::input_limit`]:
//!
//! 1. `e = eta - eta_r` (i64; positions in units of `2^-position_shift` m);
//! 2. each sigmoid from `d = v 2^SUB_BITS - at` (the break point in a unit `2^SUB_BITS`
//!    times finer than the input's): `a = |d|`, `t = (a k) >> ks` (a table position with
//!    [`FRAC_BITS`] fraction bits), quadratic interpolation in [`FixedDesign::table`] (Q30,
//!    `sigma(s)` for `s = i S / N`, `i = 0..=N+1`), `ONE - value` for `d < 0`; `sigma(S)`
//!    for `a >= clamp`;
//! 3. grades as differences of sigmoids (Q30), weights as rounded products (Q30);
//! 4. blended gains `Fb = round(sum_j w_j F_j / 2^30)` (`F_j` in Q`gain_shift`);
//! 5. `u = round((Fb e + Gb eta_r) / 2^output_shift)` in units of `2^-speed_shift` m/s.
//!
//! Every rounding is half away from zero ([`shr_round`]), the same in Rust and C.

use crate::{Controller, Mat3, RenderError, Sigmoid};

/// Fraction bits of the weights: `1.0` is `2^WEIGHT_BITS`.
pub const WEIGHT_BITS: u32 = 30;
/// Fraction bits of the table position in the interpolation.
pub const FRAC_BITS: u32 = 24;
/// Break points are held in units `2^SUB_BITS` times finer than the inputs', so that their
/// rounding is negligible next to the table's error.
pub const SUB_BITS: u32 = 4;
/// The table covers `sigma(s)` for `s` in `[0, TABLE_SPAN]`; beyond, its last entry
/// (`1 - sigma(16) < 1.2e-7`).
pub const TABLE_SPAN: f64 = 16.0;
/// Magnitude bits of an input: positions within `+-2^INPUT_BITS` units are accepted.
pub const INPUT_BITS: u32 = 28;
/// The furthest workspace coordinate the position format serves (m).
const MIN_REACH: f64 = 1e-6;
const MAX_REACH: f64 = 1e3;
/// Table sizes tried (intervals `2^k`), smallest first.
const TABLE_BITS: std::ops::RangeInclusive<u32> = 5..=12;
/// The table is the smallest one whose error bound is at most this fraction of the
/// largest command sampled over the workspace (a hundred times below the 0.1 % a firmware
/// design is held to; the whole-workspace proof covers the remaining gain error).
pub const TARGET_RATIO: f64 = 1e-5;
/// `max |sigma'''| = 1/8` (at 0), and `max |f (f - 1) (f - 2)| = 2 / (3 sqrt 3)` on
/// `[0, 1]`, both rounded up: the quadratic interpolation's error is at most
/// `SIGMA_THIRD / 6 * NODE_PRODUCT * h^3`.
const SIGMA_THIRD: f64 = 0.125;
const NODE_PRODUCT: f64 = 0.384_900_2;

/// One sigmoid in integer form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FixedSigmoid {
    /// Axis it reads (0, 1, 2).
    pub axis: usize,
    /// The break point in units of `2^-SUB_BITS` position units.
    pub at: i64,
    /// Multiplier `k` of `|d|`.
    pub k: i64,
    /// Shift `ks` after the multiplication.
    pub ks: u32,
    /// `|d| >= clamp` reads the table's last entry.
    pub clamp: i64,
}

/// Everything the integer-only templates need, and what the generator proved about it.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedDesign {
    /// Positions are integers in units of `2^-position_shift` m.
    pub position_shift: i32,
    /// Tendon speeds are integers in units of `2^-speed_shift` m/s.
    pub speed_shift: i32,
    /// Gains are integers in units of `2^-gain_shift`.
    pub gain_shift: u32,
    /// `u = round(acc / 2^output_shift)`.
    pub output_shift: u32,
    /// Inputs with a magnitude above this (position units) are refused.
    pub input_limit: i64,
    /// `sigma(i TABLE_SPAN / N)` in Q30, `i = 0..=N+1`.
    pub table: Vec<i32>,
    /// The distinct sigmoids, in order of first use.
    pub sigmoids: Vec<FixedSigmoid>,
    /// `F_j` in gain units.
    pub f: Vec<[[i32; 3]; 3]>,
    /// `G_j` in gain units.
    pub g: Vec<[[i32; 3]; 3]>,
    /// The proven bound on `|u_fixed - u_exact|` (m/s, every component) for `eta`, `eta_r`
    /// in the workspace.
    pub error_bound: f64,
    /// The largest `|u_k|` of the exact eq. (29) found on a grid of the workspace (a
    /// sampled lower bound of the largest command, so `error_bound / largest_command` is
    /// an upper bound of the true ratio).
    pub largest_command: f64,
    /// The bounds on the blended gains' errors (absolute), entry by entry, for `F` and
    /// for `G`: the part of [`Self::error_bound`] that scales with the error.
    pub gain_error: [[[f64; 3]; 3]; 2],
    /// The bound on `sum_j |w~_j - w_j|`.
    pub weight_error: f64,
}

impl FixedDesign {
    /// Number of table intervals `N` (the table has `N + 2` entries).
    pub fn intervals(&self) -> usize {
        self.table.len() - 2
    }

    /// The gains as the integer controller holds them, as reals.
    pub fn real_gains(&self) -> (Vec<Mat3>, Vec<Mat3>) {
        let scale = 2f64.powi(-(self.gain_shift as i32));
        let real = |m: &[[i32; 3]; 3]| m.map(|r| r.map(|v| f64::from(v) * scale));
        (
            self.f.iter().map(real).collect(),
            self.g.iter().map(real).collect(),
        )
    }
}

/// `x / 2^n`, rounded half away from zero (`n >= 1`); the generated code's rounding.
pub fn shr_round(x: i64, n: u32) -> i64 {
    let half = 1i64 << (n - 1);
    if x >= 0 {
        (x + half) >> n
    } else {
        -((half - x) >> n)
    }
}

fn logistic(s: f64) -> f64 {
    if s >= 0.0 {
        1.0 / (1.0 + (-s).exp())
    } else {
        let e = s.exp();
        e / (1.0 + e)
    }
}

/// The design for `c` (whose numbers [`crate::check`] accepted), or why none exists.
pub fn design(c: &Controller) -> Result<FixedDesign, RenderError> {
    let reach = c
        .workspace
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if !(MIN_REACH..=MAX_REACH).contains(&reach) {
        return invalid(format!(
            "a workspace reaching {reach} m from the base cannot be given fixed-point units (expected {MIN_REACH} to {MAX_REACH} m)"
        ));
    }
    let largest = largest_command(c);
    let mut last = None;
    for bits in TABLE_BITS {
        let d = design_with(c, 1 << bits, largest)?;
        if d.error_bound <= TARGET_RATIO * largest {
            return Ok(d);
        }
        last = Some(d);
    }
    last.ok_or_else(|| RenderError::Invalid("no table size".into()))
}

fn invalid<T>(m: String) -> Result<T, RenderError> {
    Err(RenderError::Invalid(m))
}

/// The position format: the largest workspace coordinate times 4, rounded up to a power of
/// two of metres, spans `2^INPUT_BITS` units.
fn position_shift(c: &Controller) -> i32 {
    let reach = c
        .workspace
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let metres_bits = (4.0 * reach).max(f64::MIN_POSITIVE).log2().ceil() as i32;
    INPUT_BITS as i32 - metres_bits
}

fn design_with(c: &Controller, n: usize, largest: f64) -> Result<FixedDesign, RenderError> {
    let p = position_shift(c);
    let lsb = 2f64.powi(-p - SUB_BITS as i32);
    let table: Vec<i32> = (0..=n + 1)
        .map(|i| (logistic(i as f64 * TABLE_SPAN / n as f64) * 2f64.powi(30)).round() as i32)
        .collect();
    let mut sigmoids: Vec<(FixedSigmoid, Sigmoid)> = Vec::new();
    for (axis, v) in c.variables.iter().enumerate() {
        if v.terms.len() < 2 {
            continue;
        }
        for s in v.terms.iter().flat_map(|t| [t.rise, t.fall]).flatten() {
            let same = |(f, t): &(FixedSigmoid, Sigmoid)| {
                f.axis == axis
                    && t.at.to_bits() == s.at.to_bits()
                    && t.width.to_bits() == s.width.to_bits()
            };
            if !sigmoids.iter().any(same) {
                sigmoids.push((fixed_sigmoid(axis, &s, lsb, n)?, s));
            }
        }
    }
    let d_sigma = |axis: usize| {
        sigmoids
            .iter()
            .filter(|(f, _)| f.axis == axis)
            .map(|(f, s)| sigmoid_error(s, f.k, lsb, n))
            .fold(0.0, f64::max)
    };
    let weight_error = weight_error(c, d_sigma);
    let (gain_shift, f, g) = gains(c)?;
    let (output_shift, speed_shift) = output_format(&f, &g, gain_shift, p)?;
    let gain_error = [&f, &g].map(|m| entry_errors(m, gain_shift, weight_error));
    let error_bound = error_bound(c, &gain_error, speed_shift, 2f64.powi(-p));
    Ok(FixedDesign {
        position_shift: p,
        speed_shift,
        gain_shift,
        output_shift,
        input_limit: 1 << INPUT_BITS,
        table,
        sigmoids: sigmoids.into_iter().map(|(f, _)| f).collect(),
        f,
        g,
        error_bound,
        largest_command: largest,
        gain_error,
        weight_error,
    })
}

/// `k` and `ks` with `k 2^-ks ~ N 2^FRAC_BITS lsb / (S width)` (the table position per
/// break-point unit `lsb`), `k` below `2^31` and as large as `a k < 2^61` allows (at least
/// `2^20`); and the clamp: the smallest `a` with
/// `a k >= N 2^(FRAC_BITS + ks)`, so that every `a` below it reads entries `i, i+1, i+2`
/// with `i < N`.
fn fixed_sigmoid(
    axis: usize,
    s: &Sigmoid,
    lsb: f64,
    n: usize,
) -> Result<FixedSigmoid, RenderError> {
    let at = (s.at / lsb).round();
    if at.abs() > f64::from(1u32 << INPUT_BITS) * 2f64.powi(SUB_BITS as i32) {
        return invalid(format!(
            "a sigmoid's break point {} m lies outside the fixed-point input range",
            s.at
        ));
    }
    let per_unit = n as f64 * 2f64.powi(FRAC_BITS as i32) * lsb / (TABLE_SPAN * s.width);
    // `k` as precise as `a k < 2^61` allows (below the clamp `a k < N 2^(FRAC_BITS + ks)`).
    let ks = (30 - per_unit.log2().floor() as i32)
        .min(61 - FRAC_BITS as i32 - n.trailing_zeros() as i32);
    let top = FRAC_BITS as i32 + ks + n.trailing_zeros() as i32;
    if !(0..=60).contains(&ks) || top > 61 || per_unit * 2f64.powi(ks) < 2f64.powi(20) {
        return invalid(format!(
            "a sigmoid of width {} m cannot be evaluated at the fixed-point resolution",
            s.width
        ));
    }
    let k = (per_unit * 2f64.powi(ks)).round() as i64;
    let limit = 1i128 << top;
    let clamp = (limit + i128::from(k) - 1) / i128::from(k);
    Ok(FixedSigmoid {
        axis,
        at: at as i64,
        k,
        ks: ks as u32,
        clamp: clamp as i64,
    })
}

/// The bound on `|sigma~ - sigma|` for one sigmoid (docs/fixed-point.md, "Memberships"):
/// quadratic interpolation `max|sigma'''| / 6 max|f (f-1) (f-2)| h^3`; the table's
/// rounding (through the Lagrange basis, whose absolute values sum to at most 1.25 on
/// `[0, 1]`), the interpolation's two roundings and `f (f - 1)`'s, together at most
/// `2^-29`; and the argument's errors (break point rounded, `k` rounded, the position's
/// fraction truncated) through `|sigma'| <= 1/4`. Beyond the table, `1 - sigma(S)`.
fn sigmoid_error(s: &Sigmoid, k: i64, lsb: f64, n: usize) -> f64 {
    let h = TABLE_SPAN / n as f64;
    let q30 = 2f64.powi(-30);
    let at_error = 0.5 * lsb / s.width;
    let k_error = TABLE_SPAN * 0.5 / k as f64;
    let arg_error = at_error + k_error + h * 2f64.powi(-(FRAC_BITS as i32));
    let inside = SIGMA_THIRD / 6.0 * NODE_PRODUCT * h.powi(3) + 2.0 * q30 + 0.25 * arg_error;
    let beyond = (-(TABLE_SPAN - 1e-6)).exp() + q30 + 0.25 * at_error;
    (inside.max(beyond)) * (1.0 + 1e-9)
}

/// The bound on `sum_j |w~_j - w_j|`: the grades' errors summed per axis (a sigmoid's
/// error for every edge of every term), combined through the products of eq. (25), each rounded by
/// at most `2^-31`.
fn weight_error(c: &Controller, d_sigma: impl Fn(usize) -> f64) -> f64 {
    let mut acc: Option<(f64, f64)> = None; // (error bound, number of products)
    for (axis, v) in c.variables.iter().enumerate() {
        let n = v.terms.len() as f64;
        if v.terms.len() < 2 {
            continue;
        }
        // Each edge of a term adds its sigmoid's error to that term's grade.
        let edges: usize = v
            .terms
            .iter()
            .map(|t| usize::from(t.rise.is_some()) + usize::from(t.fall.is_some()))
            .sum();
        let d_axis = edges as f64 * d_sigma(axis);
        acc = Some(match acc {
            None => (d_axis, n),
            // |w~ g~ - w g| <= |w~ - w| |g~| + |w| |g~ - g|, every |w|, |g| <= 1.
            Some((d, count)) => (
                d * n + count * d_axis + count * n * 2f64.powi(-31),
                count * n,
            ),
        });
    }
    acc.map_or(0.0, |(d, _)| d * (1.0 + 1e-9))
}

type Gains = Vec<[[i32; 3]; 3]>;

/// The largest gain shift `q` with `sum_k sum_j (|round(F_j[i][k] 2^q)| +
/// |round(G_j[i][k] 2^q)|)` at most `2^31 - 1` for every row `i`: then every blended gain
/// fits an `i32`, every blend sum is below `2^61`, and a row's accumulator, with `|e_k| <=
/// 2^29` and `|eta_r,k| <= 2^28`, stays below `2^60`.
fn gains(c: &Controller) -> Result<(u32, Gains, Gains), RenderError> {
    let fits = |q: u32| {
        (0..3).all(|i| {
            let sum: f64 = (c.f.iter().chain(&c.g))
                .flat_map(|m| m[i])
                .map(|v| (v * 2f64.powi(q as i32)).round().abs())
                .sum();
            sum <= f64::from(i32::MAX)
        })
    };
    let Some(q) = (0..=40u32).rev().find(|q| fits(*q)) else {
        return invalid("the gains are too large for a fixed-point controller".into());
    };
    let round = |ms: &[[[f64; 3]; 3]]| -> Gains {
        ms.iter()
            .map(|m| m.map(|r| r.map(|v| (v * 2f64.powi(q as i32)).round() as i32)))
            .collect()
    };
    Ok((q, round(&c.f), round(&c.g)))
}

/// `sum_j |M_j[i][k]|`, exactly.
fn abs_sum(ms: &[[[i32; 3]; 3]], i: usize, k: usize) -> i128 {
    ms.iter().map(|m| i128::from(m[i][k]).abs()).sum()
}

/// The output shift: the smallest `>= 1` for which the largest possible accumulator
/// (`|e| <= 2^(INPUT_BITS+1)`, `|eta_r| <= 2^INPUT_BITS`) rounds into an `i32`; proves the
/// accumulator itself stays below `2^62`. Returns it and the speed unit's shift.
fn output_format(f: &Gains, g: &Gains, q: u32, p: i32) -> Result<(u32, i32), RenderError> {
    let e_max = 1i128 << (INPUT_BITS + 1);
    let r_max = 1i128 << INPUT_BITS;
    let acc = (0..3)
        .map(|i| {
            (0..3)
                .map(|k| abs_sum(f, i, k) * e_max + abs_sum(g, i, k) * r_max)
                .sum::<i128>()
        })
        .max()
        .unwrap_or(0);
    if acc >= 1i128 << 62 {
        return invalid("the fixed-point accumulator could overflow (a bug)".into());
    }
    let shift = (1..62u32)
        .find(|s| (acc + (1i128 << (s - 1))) >> s <= i128::from(i32::MAX))
        .unwrap_or(61);
    Ok((shift, q as i32 + p - shift as i32))
}

/// The blended-gain error of every entry (docs/fixed-point.md, "Error bound"): the
/// weights' error times the entry's largest rule gain, the gains' rounding (half a unit,
/// `sum_j |w_j| <= RULES`) and the blend's own rounding (half a unit); 0 for an entry that
/// is 0 in every rule (the blend of zeros is exact).
fn entry_errors(ms: &Gains, q: u32, weight_error: f64) -> [[f64; 3]; 3] {
    let unit = 2f64.powi(-(q as i32));
    let rules = ms.len() as f64;
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().enumerate() {
            let largest = ms
                .iter()
                .map(|m| f64::from(m[i][k]).abs())
                .fold(0.0, f64::max);
            if largest > 0.0 {
                *v = (weight_error * largest * unit + (rules + 1.0) * 0.5 * unit) * (1.0 + 1e-9);
            }
        }
    }
    out
}

/// ERROR_BOUND: per tendon `i`, half a speed unit, plus, for every column `k`, the blended
/// `F` entry's error times the largest `|e_k|` (the workspace's width) and the blended `G`
/// entry's times the largest `|eta_r,k|`, each widened by a position unit so that inputs
/// rounded to the units from points of the workspace are covered too.
fn error_bound(
    c: &Controller,
    gain_error: &[[[f64; 3]; 3]; 2],
    speed_shift: i32,
    position_unit: f64,
) -> f64 {
    let mut worst: f64 = 0.0;
    for (ef, eg) in gain_error[0].iter().zip(&gain_error[1]) {
        let mut b = 0.5 * 2f64.powi(-speed_shift);
        for (k, [lo, hi]) in c.workspace.iter().enumerate() {
            b += ef[k] * (hi - lo + position_unit)
                + eg[k] * (lo.abs().max(hi.abs()) + position_unit);
        }
        worst = worst.max(b);
    }
    worst * (1.0 + 1e-9)
}

/// The largest `|u_k|` of eq. (29) in f64 over a 5^3 grid of `eta` and the 8 corners of
/// the workspace for `eta_r`.
fn largest_command(c: &Controller) -> f64 {
    let grid = |k: usize, i: usize| {
        let [lo, hi] = c.workspace[k];
        lo + (hi - lo) * i as f64 / 4.0
    };
    let mut largest: f64 = 0.0;
    for i in 0..125 {
        let eta = [grid(0, i / 25), grid(1, i / 5 % 5), grid(2, i % 5)];
        let w = weights(c, &eta);
        for corner in 0..8 {
            let r = [0, 1, 2].map(|k| c.workspace[k][(corner >> k) & 1]);
            for row in 0..3 {
                let u: f64 = w
                    .iter()
                    .zip(c.f.iter().zip(&c.g))
                    .map(|(wj, (f, g))| {
                        wj * (0..3)
                            .map(|k| f[row][k] * (eta[k] - r[k]) + g[row][k] * r[k])
                            .sum::<f64>()
                    })
                    .sum();
                largest = largest.max(u.abs());
            }
        }
    }
    largest
}

/// Rule weights of eq. (25) in f64 (x outermost).
fn weights(c: &Controller, eta: &[f64; 3]) -> Vec<f64> {
    let grade =
        |s: Option<Sigmoid>, v: f64, none: f64| s.map_or(none, |s| logistic((v - s.at) / s.width));
    let mut w = vec![1.0];
    for (axis, v) in c.variables.iter().enumerate() {
        if v.terms.len() < 2 {
            continue;
        }
        let g: Vec<f64> = v
            .terms
            .iter()
            .map(|t| grade(t.rise, eta[axis], 1.0) - grade(t.fall, eta[axis], 0.0))
            .collect();
        w = w
            .iter()
            .flat_map(|a| g.iter().map(move |b| a * b))
            .collect();
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_is_half_away_from_zero() {
        assert_eq!(shr_round(3, 1), 2);
        assert_eq!(shr_round(-3, 1), -2);
        assert_eq!(shr_round(5, 2), 1);
        assert_eq!(shr_round(-5, 2), -1);
        assert_eq!(shr_round(6, 2), 2);
        assert_eq!(shr_round(-6, 2), -2);
    }

    #[test]
    fn the_table_is_monotone_and_ends_below_one() {
        let c = crate::tests::tiny();
        let d = design(&c).unwrap();
        assert_eq!(d.table.len(), d.intervals() + 2);
        assert_eq!(d.table[0], 1 << 29);
        assert!(d.table.windows(2).all(|p| p[0] <= p[1]));
        assert!(*d.table.last().unwrap() < 1 << 30);
    }

    #[test]
    fn degenerate_workspaces_are_refused() {
        for scale in [0.0, 1e-9, 1e6] {
            let mut c = crate::tests::tiny();
            c.workspace = c.workspace.map(|r| r.map(|v| v * scale));
            assert!(design(&c).is_err(), "{scale}");
        }
    }

    #[test]
    fn clamps_keep_the_table_index_in_range() {
        let c = crate::tests::tiny();
        let d = design(&c).unwrap();
        for s in &d.sigmoids {
            let below = ((s.clamp - 1) * s.k) >> s.ks;
            assert!((below >> FRAC_BITS) < d.intervals() as i64, "{s:?}");
            let at = (s.clamp * s.k) >> s.ks;
            assert!((at >> FRAC_BITS) >= d.intervals() as i64, "{s:?}");
        }
    }
}
