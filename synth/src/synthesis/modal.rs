//! The certificate with the arm's mode for a spec's design: the glue from a spec and its
//! gains to [`crate::modal`]'s plain data, and the search for its Lyapunov matrix
//! (docs/dynamics.md, "A certificate with the mode").

use serde::{Deserialize, Serialize};

use crate::dense::{Dense, Square};
use crate::diag::Num;
use crate::lmi::family::{self, Family, FamilySolution};
use crate::lmi::{SolveSettings, SolverRejected};
use crate::mat3::{Mat3, Vec3};
use crate::modal::{Condition, Gain, ModalCertificate, ModalProblem, ModeRange, check};
use crate::spec::{ModeCertificate, Spec};

/// How often a cell whose Lyapunov matrix is not found is halved in both axes: at most
/// `4^MAX_DEPTH` cells, `(4^(MAX_DEPTH + 1) - 1) / 3` solves (5: the work of each is bounded
/// by `spec::validate::MAX_MODE_WORK`).
pub const MAX_DEPTH: u32 = 1;

/// Upper bound on `X` in the search (it normalises the margin).
pub const X_MAX: f64 = 1e4;

/// The certificate's data for gains `[F_j K_j]` (3 x 3 or 3 x 6 rows, rule order) on
/// `spec`'s fuzzy model, levels and sample rate, for `range`: the fuzzy model's pairs, and
/// the points of an `n^3` workspace grid with the manipulator's own `J(eta)`, the gains
/// blended there; `samples` per axis of the range
/// for the sampled condition.
pub fn problem(
    spec: &Spec,
    (fbar, l): (&[Dense], &[Dense]),
    range: ModeRange,
    n: usize,
    samples: usize,
) -> ModalProblem {
    let grid: Vec<_> = if n >= 2 {
        spec.workspace.grid(n).collect()
    } else {
        Vec::new()
    };
    let (points, point_feedforward) = points_at(spec, (fbar, l), grid);
    ModalProblem {
        rules: spec.model.local.iter().map(|m| m.b).collect(),
        points,
        gains: fbar.iter().map(gain_of).collect(),
        b_r: spec.reference.b_r.clone(),
        feedforward: l.to_vec(),
        point_feedforward,
        sigma2: spec.synthesis.sigma2,
        decay: spec.synthesis.decay_rate,
        eps1: spec.synthesis.eps1,
        eps2: spec.synthesis.eps2,
        period: spec.synthesis.sample_rate_hz.map(|r| 1.0 / r),
        range,
        samples,
    }
}

/// A gain set from a row `[F K]` (3 x 3 or 3 x 6).
fn gain_of(fb: &Dense) -> Gain {
    Gain {
        f: fb.block3(0, 0),
        k: (fb.cols() == 6).then(|| fb.block3(0, 3)),
    }
}

/// The robust points at `etas`: the manipulator's own `J(eta)`, without the model error (the
/// kinematic certificate's: with `dJ = 0.2` ones no `X` exists for the shipped designs at
/// the workspace's corners, docs/dynamics.md), the gains and the feedforward (empty for
/// none) blended there.
#[allow(clippy::type_complexity)]
fn points_at(
    spec: &Spec,
    (fbar, l): (&[Dense], &[Dense]),
    etas: impl IntoIterator<Item = Vec3>,
) -> (Vec<(String, Mat3, Gain)>, Vec<Dense>) {
    let blend = |w: &[f64], m: &[Dense], rows: (usize, usize)| {
        w.iter()
            .zip(m)
            .fold(Dense::zeros(rows.0, rows.1), |acc, (wj, mj)| {
                acc.add_scaled(*wj, mj)
            })
    };
    let (mut points, mut fed) = (Vec::new(), Vec::new());
    for e in etas {
        let Some(j) = spec.manipulator.jacobian(&e) else {
            continue;
        };
        let w = spec.model.rules.weights(&e);
        let name = format!("J at [{}, {}, {}]", Num(e[0]), Num(e[1]), Num(e[2]));
        points.push((name, j, gain_of(&blend(&w, fbar, (3, fbar[0].cols())))));
        if !l.is_empty() {
            fed.push(blend(&w, l, (3, spec.reference.inputs())));
        }
    }
    (points, fed)
}

/// The SDP of `problem`'s conditions.
pub fn family_of(problem: &ModalProblem, settings: &SolveSettings) -> Family {
    let (mut continuous, mut discrete, mut input) = (Vec::new(), Vec::new(), Vec::new());
    for (cond, a) in problem.loops() {
        match cond {
            Condition::Continuous { at, .. } => {
                continuous.push(a);
                input.push(problem.input_at(at));
            }
            Condition::Sampled { .. } => discrete.push(a),
        }
    }
    Family {
        n: problem.order(),
        continuous,
        discrete,
        input,
        inputs: problem.b_r[0].len(),
        sigma2: problem.sigma2,
        decay: problem.decay,
        floor: problem.eps1 * settings.margin_factor,
        x_max: X_MAX,
    }
}

/// Searches a Lyapunov matrix for `problem` and checks the solver's answer independently:
/// the check decides, the margin `t` is the solver's (`X` comes back symmetric, built from
/// its upper triangle).
pub fn certify(
    problem: &ModalProblem,
    settings: &SolveSettings,
) -> Result<(ModalCertificate, FamilySolution), SolverRejected> {
    let sol = family::solve(&family_of(problem, settings), settings)?;
    Ok((check(problem, &sol.x), sol))
}

/// One cell of the range and its certificate.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The cell.
    pub range: ModeRange,
    /// The independent check of its Lyapunov matrix.
    pub check: ModalCertificate,
    /// The Lyapunov matrix.
    pub x: Square,
}

/// The outcome of [`search`].
#[derive(Debug, Clone)]
pub struct Search {
    /// The certified cells, covering the range when [`Search::failed`] is `None`.
    pub cells: Vec<Cell>,
    /// The first cell not certified at the deepest level, with its check.
    pub failed: Option<Cell>,
    /// SDP solves.
    pub solves: usize,
}

/// Certifies the range cell by cell: a cell's Lyapunov matrix is searched (`make` gives the
/// cell's conditions); a cell not certified is halved in both axes, down to [`MAX_DEPTH`]
/// halvings. A constant mode lies in some cell, and that cell's `X` proves its loop: one
/// Lyapunov matrix per cell, each checked independently of the solver.
pub fn search(
    make: impl Fn(ModeRange) -> ModalProblem,
    range: ModeRange,
    settings: &SolveSettings,
) -> Result<Search, SolverRejected> {
    let mut queue = std::collections::VecDeque::from([(range, 0u32)]);
    let mut out = Search {
        cells: Vec::new(),
        failed: None,
        solves: 0,
    };
    while let Some((cell, depth)) = queue.pop_front() {
        let (check, sol) = certify(&make(cell), settings)?;
        out.solves += 1;
        let done = Cell {
            range: cell,
            check,
            x: sol.x,
        };
        if done.check.certified {
            out.cells.push(done);
        } else if depth < MAX_DEPTH {
            queue.extend(cell.split().into_iter().map(|c| (c, depth + 1)));
        } else {
            out.failed = Some(done);
            break;
        }
    }
    // Cells in the order of their low corners: frequency, then damping ratio.
    out.cells.sort_by(|a, b| {
        let (fa, fb) = (a.range.frequency_hz[0], b.range.frequency_hz[0]);
        let (za, zb) = (a.range.damping_ratio[0], b.range.damping_ratio[0]);
        fa.total_cmp(&fb).then(za.total_cmp(&zb))
    });
    Ok(out)
}

/// What a mode certificate states, in words, for `spec`'s `[synthesis.mode]`.
pub fn conditions(spec: &Spec, mc: &ModeCertificate) -> Vec<String> {
    let mut out = vec![format!(
        "Theorem 1 (eq. D7) with decay rate {} 1/s for the loop with the mode under continuous control, at the four corners of each cell (eq. D7 is affine in omega and 2 zeta omega: the whole cell)",
        Num(spec.synthesis.decay_rate)
    )];
    if let Some(rate) = spec.synthesis.sample_rate_hz {
        out.push(format!(
            "the sampled loop at {} Hz with the exact hold of the mode (eq. D8) at {}^2 samples of each cell (samples: not affine in the mode)",
            Num(rate),
            mc.samples
        ));
    }
    out.push(
        "on the fuzzy model's rules and ordered rule pairs (Tuan's relaxation), the plant's premises taken at the tip"
            .into(),
    );
    if mc.prove {
        out.push(
            "each cell's conditions proved on the whole workspace box with the manipulator's own J(eta), the model error not included, the plant's premises at the tip (the share of the volume per cell is recorded; synth certify --prove proves it again)"
                .into(),
        );
    }
    if mc.grid >= 2 {
        out.push(format!(
            "and with the manipulator's own J(eta) at the points of a {}^3 grid (samples of the workspace; the model error not included)",
            mc.grid
        ));
    }
    out
}

/// Why a design has no mode certificate.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// The gains as the module holds them could not be formed.
    Gains(String),
    /// The solver rejected a problem.
    Solver(SolverRejected),
    /// A cell at the deepest level is not certified: its range and where it fails.
    NotCertified(ModeRange, ModalCertificate),
    /// The proof on the whole workspace could not be run.
    Prover(String),
}

impl Failure {
    /// What went wrong when no cell failed: the gains could not be formed or the solver
    /// rejected a problem (`None` for [`Failure::NotCertified`]).
    pub fn trouble(&self) -> Option<String> {
        match self {
            Failure::Gains(e) | Failure::Prover(e) => Some(e.clone()),
            Failure::Solver(e) => Some(e.to_string()),
            Failure::NotCertified(..) => None,
        }
    }
}

/// `[certificate.mode]` for gains `F_j`, `K_j` (empty for P), as `spec`'s module holds them:
/// searched cell by cell ([`search`]), each cell's `X` checked independently.
pub fn certificate(
    spec: &Spec,
    (f, k, g, l): (&[Mat3], &[Mat3], &[Mat3], &[Dense]),
    settings: &SolveSettings,
) -> Option<Result<ModeCertificateInfo, Failure>> {
    let mc = spec.synthesis.mode?;
    let (fbar, l, relative) = match held_rows(spec, (f, k, g, l)) {
        Ok(h) => h,
        Err(e) => return Some(Err(Failure::Gains(e))),
    };
    let make = |cell| problem(spec, (&fbar, &l), cell, mc.grid, mc.samples);
    let mut found = match search(make, mc.range, settings) {
        Ok(s) => s,
        Err(e) => return Some(Err(Failure::Solver(e))),
    };
    if let Some(c) = found.failed {
        return Some(Err(Failure::NotCertified(c.range, c.check)));
    }
    let mut proofs = Vec::new();
    if mc.prove {
        for cell in &mut found.cells {
            match proved_cell(spec, (&fbar, &l, relative), cell, settings) {
                Ok(p) => proofs.push(p),
                Err(e) => return Some(Err(e)),
            }
        }
    }
    let worst = found
        .cells
        .iter()
        .min_by(|a, b| a.check.margin.total_cmp(&b.check.margin))?;
    Some(Ok(ModeCertificateInfo {
        frequency_hz: mc.range.frequency_hz,
        damping_ratio: mc.range.damping_ratio,
        conditions: conditions(spec, &mc),
        precision: spec.output.float.name().into(),
        margin: worst.check.margin,
        worst: worst.check.worst.clone(),
        cell: found
            .cells
            .iter()
            .enumerate()
            .map(|(i, c)| ModeCellInfo {
                frequency_hz: c.range.frequency_hz,
                damping_ratio: c.range.damping_ratio,
                margin: c.check.margin,
                x: (0..c.x.n)
                    .map(|r| (0..c.x.n).map(|col| c.x.at(r, col)).collect())
                    .collect(),
                proof: proofs.get(i).cloned(),
            })
            .collect(),
    }))
}

/// `[F_j K_j]` rows.
fn feedback_rows(f: &[Mat3], k: &[Mat3]) -> Vec<Dense> {
    f.iter()
        .enumerate()
        .map(|(j, fj)| Dense::feedback(fj, k.get(j)))
        .collect()
}

/// Whether `cells` tile `range`: each inside it, no two overlapping, and their areas (in
/// frequency and damping ratio) adding up to its area (within round-off).
pub fn tiles(range: &ModeRange, cells: &[ModeRange]) -> bool {
    let area = |r: &ModeRange| {
        (r.frequency_hz[1] - r.frequency_hz[0]) * (r.damping_ratio[1] - r.damping_ratio[0])
    };
    let inside = |c: &ModeRange| {
        let within = |[a, b]: [f64; 2], [lo, hi]: [f64; 2]| lo <= a && a <= b && b <= hi;
        within(c.frequency_hz, range.frequency_hz) && within(c.damping_ratio, range.damping_ratio)
    };
    let overlap = |a: &ModeRange, b: &ModeRange| {
        let o = |[a0, a1]: [f64; 2], [b0, b1]: [f64; 2]| a0.max(b0) < a1.min(b1);
        o(a.frequency_hz, b.frequency_hz) && o(a.damping_ratio, b.damping_ratio)
    };
    let total: f64 = cells.iter().map(area).sum();
    let whole = area(range);
    !cells.is_empty()
        && cells.iter().all(inside)
        && cells
            .iter()
            .enumerate()
            .all(|(i, a)| cells[i + 1..].iter().all(|b| !overlap(a, b)))
        && (total - whole).abs() <= 1e-12 * whole.abs().max(1.0)
}

/// Checks a recorded `[certificate.mode]` against `spec` (its range, levels, grid and
/// samples; never the file's) for gains `F_j`, `K_j` as the module holds them, with the
/// file's Lyapunov matrices: the cells must tile the spec's range and every cell's `X` must
/// pass. Returns each cell's check; `Err` when the record cannot be judged.
pub fn recheck(
    spec: &Spec,
    info: &ModeCertificateInfo,
    (f, k, g, l): (&[Mat3], &[Mat3], &[Mat3], &[Dense]),
) -> Result<Vec<ModalCertificate>, String> {
    let mc = spec
        .synthesis
        .mode
        .ok_or("the spec has no [synthesis.mode]")?;
    let cells: Vec<ModeRange> = info.cell.iter().map(ModeCellInfo::range).collect();
    if !tiles(&mc.range, &cells) {
        return Err(format!(
            "the file's cells do not tile the spec's range ({})",
            mc.range.describe()
        ));
    }
    let held = super::module_gains(spec, f, k, g)?;
    let fbar = feedback_rows(&held.f, &held.k);
    let l = super::held_feedforward(spec, l);
    let order = crate::modal::order(!held.k.is_empty());
    let mut out = Vec::new();
    for (cell, rec) in cells.iter().zip(&info.cell) {
        let rows_ok = rec.x.len() == order && rec.x.iter().all(|r| r.len() == order);
        if !rows_ok {
            return Err(format!("a cell's X is not {order} x {order}"));
        }
        let mut x = Square::zeros(order);
        for (r, row) in rec.x.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                x.set(r, c, *v);
            }
        }
        let p = problem(spec, (&fbar, &l), *cell, mc.grid, mc.samples);
        out.push(check(&p, &x));
    }
    Ok(out)
}

/// `[certificate.mode]`: eqs. (D7) and (D8) of docs/dynamics.md hold for every mode in the
/// range, cell by cell, each cell with its own Lyapunov matrix, checked independently of
/// the solver for the gains as the module holds them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeCertificateInfo {
    /// The range's frequencies (Hz).
    pub frequency_hz: [f64; 2],
    /// The range's damping ratios.
    pub damping_ratio: [f64; 2],
    /// What was checked, in words.
    pub conditions: Vec<String>,
    /// `"f32"`, `"f64"` or `"fixed"`: the precision of the gains checked.
    pub precision: String,
    /// The smallest slack over every cell and condition.
    pub margin: f64,
    /// Where it is.
    pub worst: String,
    /// The cells, in the order of their low corners.
    pub cell: Vec<ModeCellInfo>,
}

impl ModeCertificateInfo {
    /// One sentence for a module's header.
    pub fn sentence(&self) -> String {
        let range = crate::modal::ModeRange {
            frequency_hz: self.frequency_hz,
            damping_ratio: self.damping_ratio,
        };
        let proofs: Vec<String> = self
            .cell
            .iter()
            .filter_map(|c| {
                let p = c.proof.as_ref()?;
                Some(format!(
                    "{}: {:.2} %",
                    c.range().describe(),
                    100.0 * p.proved_fraction
                ))
            })
            .collect();
        let proved = if proofs.is_empty() {
            String::new()
        } else {
            format!(
                " Proved on the whole workspace with the manipulator's own J(eta) (no model error) on this share of its volume: {}.",
                proofs.join("; ")
            )
        };
        format!(
            "With the arm's first bending mode anywhere in {} between the commanded pose and the tip, the loop is certified too, for the gains as held in {} ({}; {} cell(s) of the range, one Lyapunov matrix each; docs/dynamics.md), worst margin {:.3e}.{proved}",
            range.describe(),
            self.precision,
            self.conditions.join("; "),
            self.cell.len(),
            self.margin
        )
    }
}

/// `[[certificate.mode.cell]]`: one cell of the range and its Lyapunov matrix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeCellInfo {
    /// Frequencies (Hz).
    pub frequency_hz: [f64; 2],
    /// Damping ratios.
    pub damping_ratio: [f64; 2],
    /// Smallest slack in the cell.
    pub margin: f64,
    /// `X` (`V = x' X^-1 x` on `x = [p; q; w; z]`, 9 x 9 or 12 x 12), by rows.
    #[serde(rename = "X")]
    pub x: Vec<Vec<f64>>,
    /// With `[synthesis.mode] prove`: the proof on the whole workspace.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub proof: Option<ModeProofInfo>,
}

impl ModeCellInfo {
    /// The cell.
    pub fn range(&self) -> ModeRange {
        ModeRange {
            frequency_hz: self.frequency_hz,
            damping_ratio: self.damping_ratio,
        }
    }

    /// Its `X` as a square matrix; `None` when the rows are not square.
    pub fn x_square(&self) -> Option<Square> {
        square_of(&self.x)
    }
}

/// Rounds of the counterexample-guided search of a cell's `X` with `[synthesis.mode] prove`.
pub const MAX_PROOF_ROUNDS: usize = ModeCertificate::PROOF_ROUNDS;

/// The mode proof's box budget: the spec's `prove_boxes`, or the default.
pub fn proof_settings(spec: &Spec) -> crate::prove::ProofSettings {
    crate::prove::ProofSettings {
        max_boxes: spec
            .synthesis
            .mode
            .map_or(crate::budget::DEFAULT_PROOF_BOXES, |m| m.boxes),
        ..crate::prove::ProofSettings::default()
    }
}

/// The gains as the module holds them, as `[F K]` rows and the feedforward, with the
/// module's relative blended-gain error.
fn held_rows(
    spec: &Spec,
    (f, k, g, l): (&[Mat3], &[Mat3], &[Mat3], &[Dense]),
) -> Result<(Vec<Dense>, Vec<Dense>, f64), String> {
    let held = super::module_gains(spec, f, k, g)?;
    Ok((
        feedback_rows(&held.f, &held.k),
        super::held_feedforward(spec, l),
        held.relative,
    ))
}

/// Proves one cell's conditions with its `x` on the spec's whole workspace with the
/// manipulator's own `J(eta)` (no model error), the plant's premises at the tip
/// ([`crate::prove::mode`]).
fn prove_x(
    spec: &Spec,
    (fbar, l, relative): (&[Dense], &[Dense], f64),
    range: ModeRange,
    x: &Square,
    settings: &crate::prove::ProofSettings,
) -> Result<crate::prove::Proof, crate::prove::ProofError> {
    let samples = spec.synthesis.mode.map_or(1, |m| m.samples);
    let p = problem(spec, (fbar, l), range, 0, samples);
    let target = crate::prove::mode::ModeTarget {
        problem: &p,
        plant: spec.manipulator.command_map(),
        rules: &spec.model.rules,
        workspace: spec.workspace.axes(),
        vertices: &[],
        x,
        gain_error: relative,
        precision: spec.output.float.name(),
    };
    crate::prove::mode::prove(&target, settings)
}

/// A cell's `X` searched again with the proof's counterexamples added, up to
/// [`MAX_PROOF_ROUNDS`] times, keeping the `X` proved on the most volume (each checked on
/// the spec's own conditions); returns its proof's record.
fn proved_cell(
    spec: &Spec,
    held: (&[Dense], &[Dense], f64),
    cell: &mut Cell,
    settings: &SolveSettings,
) -> Result<ModeProofInfo, Failure> {
    let mc = spec
        .synthesis
        .mode
        .ok_or_else(|| Failure::Prover("no [synthesis.mode]".into()))?;
    let ps = proof_settings(spec);
    let range = cell.range;
    let prover =
        |x: &Square| prove_x(spec, held, range, x, &ps).map_err(|e| Failure::Prover(e.to_string()));
    let mut proof = prover(&cell.x)?;
    let mut added: Vec<Vec3> = Vec::new();
    for _ in 0..MAX_PROOF_ROUNDS {
        if proof.proved_fraction == 1.0 || proof.counterexamples.is_empty() {
            break;
        }
        for c in &proof.counterexamples {
            if !added.contains(&c.point) {
                added.push(c.point);
            }
        }
        let own = problem(spec, (held.0, held.1), range, mc.grid, mc.samples);
        let mut more = own.clone();
        let (pts, fed) = points_at(spec, (held.0, held.1), added.iter().copied());
        more.points.extend(pts);
        more.point_feedforward.extend(fed);
        let (_, sol) = certify(&more, settings).map_err(Failure::Solver)?;
        let checked = check(&own, &sol.x);
        if !checked.certified {
            break;
        }
        let next = prover(&sol.x)?;
        if next.proved_fraction < proof.proved_fraction {
            break;
        }
        *cell = Cell {
            range,
            check: checked,
            x: sol.x,
        };
        proof = next;
    }
    Ok(ModeProofInfo::of(&proof, added.len()))
}

/// Proves each cell of `info` (the verdict's Lyapunov matrices) as [`proved_cell`] does, for
/// `synth certify --prove`: one report per cell, in the file's order.
pub fn prove_cells(
    spec: &Spec,
    info: &ModeCertificateInfo,
    gains: (&[Mat3], &[Mat3], &[Mat3], &[Dense]),
    settings: &crate::prove::ProofSettings,
) -> Result<Vec<(ModeRange, crate::prove::Proof)>, crate::prove::ProofError> {
    let (fbar, l, relative) = held_rows(spec, gains).map_err(crate::prove::ProofError::Module)?;
    let mut out = Vec::new();
    for rec in &info.cell {
        let cell = rec.range();
        let x = rec
            .x_square()
            .ok_or_else(|| crate::prove::ProofError::Invalid("a cell's X is not square".into()))?;
        out.push((
            cell,
            prove_x(spec, (&fbar, &l, relative), cell, &x, settings)?,
        ));
    }
    Ok(out)
}

/// A square matrix from rows; `None` when they are not square.
fn square_of(rows: &[Vec<f64>]) -> Option<Square> {
    let n = rows.len();
    if rows.iter().any(|r| r.len() != n) {
        return None;
    }
    let mut x = Square::zeros(n);
    for (r, row) in rows.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            x.set(r, c, *v);
        }
    }
    Some(x)
}

/// `[certificate.mode.cell.proof]`: the cell's conditions proved on the whole workspace box
/// with the manipulator's own `J(eta)` (no model error), with the cell's `X`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeProofInfo {
    /// Share of the workspace's volume proved (1.0 exactly when all of it).
    pub proved_fraction: f64,
    /// Boxes examined.
    pub boxes: usize,
    /// Boxes whose centre fails a condition.
    pub counterexample_boxes: usize,
    /// Boxes neither proved nor failing (smallest width or budget).
    pub unproved_boxes: usize,
    /// Counterexample points added to the cell's search of `X`.
    pub points_added: usize,
}

impl ModeProofInfo {
    fn of(p: &crate::prove::Proof, points_added: usize) -> Self {
        ModeProofInfo {
            proved_fraction: p.proved_fraction,
            boxes: p.boxes,
            counterexample_boxes: p.counterexample_boxes,
            unproved_boxes: p.unproved_boxes,
            points_added,
        }
    }
}
