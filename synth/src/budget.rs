//! Work budgets: every run estimates its work before doing it and refuses what would not
//! finish on the machine arcsynth is made for (2 cores, 24 GB) within minutes, with the
//! estimate and the field to change in the message. `specs/README.md` states the limits.
//!
//! The SDP estimate is a model calibrated on the 2-core CI machine: Clarabel's KKT
//! factorisation makes the cost grow as the cube of the number of decision variables,
//! plus, per PSD cone, its dense block times the variables it names (a robust cone names
//! every rule's gains), plus the rows and nonzeros handed over. Measured with `synth
//! solve` (release build, one process each, wall time and peak RSS; `synth check` prints
//! the estimate) on x-by-y-by-z grids of rules in the paper's workspace and on
//! `firmware_line` with its robust grid of 5^3 and 9^3 points:
//!
//! | problem | measured | estimated | measured memory | estimated |
//! | --- | --- | --- | --- | --- |
//! | 48 rules | 0.39 s | 0.91 s | 0.033 GB | 0.045 GB |
//! | 96 rules | 2.59 s | 4.84 s | 0.105 GB | 0.119 GB |
//! | 144 rules | 7.68 s | 13.6 s | 0.224 GB | 0.242 GB |
//! | 216 rules | 21.5 s | 40.0 s | 0.492 GB | 0.519 GB |
//! | 256 rules | 35.8 s | 63.4 s | 0.688 GB | 0.720 GB |
//! | `firmware_line`, 5^3 robust grid | 1.34 s | 2.03 s | 0.036 GB | 0.065 GB |
//! | `firmware_line`, 9^3 robust grid | 10.8 s | 11.7 s | 0.160 GB | 0.276 GB |
//! | `firmware_line_pi` (integral), one solve, 3^3 robust grid | 1.74 s | 8.30 s | 0.045 GB | 0.062 GB |
//! | `firmware_line_pi` (integral), one solve, 5^3 robust grid | 9.68 s | 35.5 s | 0.142 GB | 0.199 GB |
//! | `firmware_line_pi` (integral), one solve, 7^3 robust grid | 34.7 s | 95.8 s | 0.359 GB | 0.505 GB |
//!
//! It errs on the high side: by up to a factor of 2.3 for P designs, and by 2.8 to 4.8 for
//! integral action (`firmware_line_pi` rows: its grid design, `robust = "grid"` at 0.1 1/s,
//! one solve each, measured 2026-12-16), whose 12 x 12 sampled-data cones are counted as if
//! every entry named every gain (the integrator's rows name only `X`). 512 rules are
//! estimated at 440 s and refused.

use crate::diag::Num;
use crate::lmi::SdpSize;

/// Largest estimated time of one `synth solve` (s): six minutes. `firmware_line_pi_mode`'s
/// plan of 8 refinement rounds on its 4^3 grid is estimated at 315 s (measured: 182 s in
/// the 4 rounds it took, its proofs and the certificate with the mode included).
pub const MAX_SOLVE_SECONDS: f64 = 360.0;
/// Largest estimated memory of one SDP solve (bytes).
pub const MAX_SOLVE_BYTES: f64 = 16e9;
/// Interior-point iterations the estimate assumes per solve (Clarabel takes 5 to 40 on
/// the shipped specs).
const ITERATIONS: f64 = 40.0;
/// Floating-point operations per second the estimate assumes (one core, measured).
const FLOPS: f64 = 3.5e9;
/// Bytes per nonzero of `A` while it is built and handed over (triplets, affine
/// expressions, the CSC copy and Clarabel's KKT entries).
const BYTES_PER_NONZERO: f64 = 200.0;
/// Bytes of the process besides the SDP (code, the spec and its model).
const BASE_BYTES: f64 = 20e6;

/// Largest number of rule-weight evaluations `synth check` spends on the fidelity grid and
/// the membership checks (`fidelity_grid^3` points times the rules).
pub const MAX_FIDELITY_WORK: f64 = 2e9;
/// Largest number of point checks of the true-Jacobian grid reports of one design
/// (`certify_grid^3`, and `(3 certify_grid)^3` for the validation grid of a robust
/// design, times the model-error vertices).
pub const MAX_GRID_POINTS: f64 = 2e7;

/// Largest number of point checks of an arm's true-Jacobian grid report (`certify_grid^(3 S)`
/// times the model-error vertices, and the robust grid's): a point of two sections costs
/// 38.2 us (`specs/two_section_line.toml` solved with `certify_grid` 4 and 7: 3.48 s and
/// 12.16 s, release, for 8,192 and 235,298 point checks), so this is about 76 s here, where
/// one section's [`MAX_GRID_POINTS`] would be 13 minutes.
pub const MAX_ARM_GRID_POINTS: f64 = 2e6;

/// Largest box budget of one proof (`synth certify --prove-boxes`, `synthesis.prove_boxes`):
/// each box costs the enclosures of every condition over it, 0.3 ms for `paper_line`'s one
/// condition and 0.7 ms for `firmware_line`'s four on the reference machine (`cargo bench
/// -p synth --bench prove`), so this bounds a proof to about 5 minutes.
pub const MAX_PROOF_BOXES: usize = 400_000;
/// The box budget of a proof when none is given.
pub const DEFAULT_PROOF_BOXES: usize = 200_000;

/// The prover's box budget for an arm of two or three sections (`synth::prove::arm`), whose
/// boxes cost far more, measured on this 2-core machine (`tests/tests/arm_prover.rs`): a
/// two-section box about 2.1 ms (the shipped `two_section_line`, depth first: 100,000 boxes
/// in 212 s), a three-section one about 5.2 ms (400 boxes in 2.07 s). So 100,000 and 40,000
/// boxes, about 3.5 minutes each. A spec's default budget is lowered to it; a larger
/// `prove_boxes` is refused.
pub fn max_arm_proof_boxes(sections: usize) -> usize {
    if sections >= 3 { 40_000 } else { 100_000 }
}

/// The point checks of the grid reports for an `n^3` grid with `vertices` model-error
/// vertices (at least one), with the `(3n)^3` validation grid of a robust design.
pub fn grid_points(n: usize, vertices: usize, robust: bool) -> f64 {
    grid_points_in(3, n, vertices, robust)
}

/// [`grid_points`] for a workspace of `dims` dimensions (`3 S` for an arm of `S`
/// sections): `n^dims` points per vertex, and the `(3n)^dims` validation grid.
pub fn grid_points_in(dims: usize, n: usize, vertices: usize, robust: bool) -> f64 {
    let per_grid = vertices.max(1) as f64;
    let dims = dims.min(64) as i32;
    let grids = if robust { 1.0 + 3f64.powi(dims) } else { 1.0 };
    (n as f64).powi(dims) * per_grid * grids
}

/// What one SDP solve is estimated to cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveEstimate {
    /// Seconds, all solves of the objective included.
    pub seconds: f64,
    /// Peak bytes of one solve.
    pub bytes: f64,
}

/// The estimate for `solves` solves of an SDP of `size`.
pub fn solve_estimate(size: &SdpSize, solves: usize) -> SolveEstimate {
    let n = size.variables as f64;
    let per_iteration = n * n * n / 3.0
        + 4.5 * size.cone_work
        + 50.0 * size.nonzeros as f64
        + 200.0 * size.rows as f64;
    SolveEstimate {
        seconds: solves as f64 * ITERATIONS * per_iteration / FLOPS,
        bytes: BASE_BYTES + 8.0 * n * n + BYTES_PER_NONZERO * size.nonzeros as f64,
    }
}

/// Refuses an SDP whose estimate exceeds the limits; the message names the size, the
/// estimate and what to change.
pub fn check_solve(size: &SdpSize, solves: usize) -> Result<SolveEstimate, String> {
    check_planned(size, solves, solve_estimate(size, solves))
}

/// Refuses `solves` SDPs of at most `size`, estimated at `e` in all, when `e` exceeds the
/// limits ([`check_solve`] for one size).
pub fn check_planned(
    size: &SdpSize,
    solves: usize,
    e: SolveEstimate,
) -> Result<SolveEstimate, String> {
    if e.seconds <= MAX_SOLVE_SECONDS && e.bytes <= MAX_SOLVE_BYTES {
        return Ok(e);
    }
    Err(format!(
        "the LMI problem is too large for this machine: {} variables, {} PSD cones, {} rows, up to {} nonzeros, {solves} solve(s); estimated {} s and {} GB (limits {} s, {} GB). Use fewer rules (fuzzy.x/y/z.values), a coarser robust grid (synthesis.certify_grid) or fewer model-error vertices (synthesis.model_error_vertices)",
        size.variables,
        size.cones,
        size.rows,
        size.nonzeros,
        Num(round3(e.seconds)),
        Num(round3(e.bytes / 1e9)),
        Num(MAX_SOLVE_SECONDS),
        Num(MAX_SOLVE_BYTES / 1e9)
    ))
}

/// Solves an objective takes at most: one, or the max-decay bisection's.
pub fn solves_for(objective: crate::lmi::Objective) -> usize {
    match objective {
        crate::lmi::Objective::MaxDecay => 30,
        _ => 1,
    }
}

fn round3(v: f64) -> f64 {
    if v.is_finite() && v.abs() < 1e12 {
        (v * 1e3).round() / 1e3
    } else {
        v
    }
}
