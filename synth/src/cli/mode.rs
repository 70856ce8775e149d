//! The certificate with the arm's bending mode in `synth solve` and `synth certify`
//! (`[synthesis.mode]`, docs/dynamics.md): finding it, re-checking a recorded one, and the
//! report's line.

use std::path::Path;

use super::outcome::CliError;
use crate::gains::{GainsFile, ModeCertificateInfo};
use crate::lmi::SolveSettings;
use crate::modal::ModeRange;
use crate::spec::Spec;
use crate::synthesis::modal::{self, Failure};

/// With `[synthesis.mode]`, searches the certificate with the mode for the gains as the
/// module holds them and records it in `file`; a design without one is not written (exit
/// 6), as a design whose rendered gains fail.
pub(super) fn certified(spec: &Spec, path: &Path, file: &mut GainsFile) -> Result<(), CliError> {
    let found = file.attach_mode(spec, &SolveSettings::default());
    let shown = crate::diag::shown(path);
    match found {
        Ok(()) => Ok(()),
        Err(Failure::NotCertified(cell, c)) => Err(CliError::NotCertified(format!(
            "spec `{}` ({shown}): certified for the kinematic plant, but not with the arm's mode in {} ({}; the whole range and its quarters tried), so nothing was written: bound the loop's speed below the mode's damping rate (synthesis.max_bandwidth; docs/dynamics.md, eq. D3), or narrow synthesis.mode",
            spec.name,
            cell.describe(),
            failing(&c.worst, c.margin)
        ))),
        Err(other) => Err(CliError::Failure(format!(
            "spec `{}` ({shown}): the certificate with the mode: {}",
            spec.name,
            other.trouble().unwrap_or_default()
        ))),
    }
}

fn failing(worst: &str, margin: f64) -> String {
    format!("fails at {worst}, margin {margin:.3e}")
}

/// The report's line for a certificate, naming whose Lyapunov matrices it rests on when
/// `witness` says (`synth certify`).
pub(super) fn text(info: &ModeCertificateInfo, witness: Option<&str>) -> String {
    let range = ModeRange {
        frequency_hz: info.frequency_hz,
        damping_ratio: info.damping_ratio,
    };
    format!(
        "  with the arm's bending mode anywhere in {} ({}; {} cell{}, each with its own Lyapunov matrix, {}checked independently of the solver for the {} module's gains): certified, worst margin {:.3e} at {}\n",
        range.describe(),
        info.conditions.join("; "),
        info.cell.len(),
        if info.cell.len() == 1 { "" } else { "s" },
        witness.map(|w| format!("{w}, ")).unwrap_or_default(),
        info.precision,
        info.margin,
        info.worst
    )
}

/// The witness of a verdict on the file's own Lyapunov matrices.
const FILES: &str = "the file's Lyapunov matrices";

/// `synth certify`'s judgement of the mode: the file's Lyapunov matrices first (the
/// spec's range and levels, the gains as the module holds them); when the file has none or
/// they fail, a new search. `None` without `[synthesis.mode]`.
pub(super) fn judged(
    spec: &Spec,
    file: &GainsFile,
) -> Option<Result<(ModeCertificateInfo, &'static str), String>> {
    spec.synthesis.mode?;
    let (f, k, g, l) = (file.f(), file.k(), file.g(), file.l());
    let recorded = file.certificate.as_ref().and_then(|c| c.mode.as_ref());
    if let Some(info) = recorded
        && let Ok(checks) = modal::recheck(spec, info, (&f, &k, &g, &l))
        && checks.iter().all(|c| c.certified)
    {
        let worst = checks.iter().min_by(|a, b| a.margin.total_cmp(&b.margin))?;
        let mut info = info.clone();
        info.margin = worst.margin;
        info.worst.clone_from(&worst.worst);
        info.conditions = modal::conditions(spec, &spec.synthesis.mode?);
        return Some(Ok((info, FILES)));
    }
    Some(
        match modal::certificate(spec, (&f, &k, &g, &l), &SolveSettings::default())? {
            Ok(info) => Ok((info, "Lyapunov matrices found by a new search")),
            Err(Failure::NotCertified(cell, c)) => Err(format!(
                "no Lyapunov matrix for the cell {} ({}; the whole range and its quarters tried)",
                cell.describe(),
                failing(&c.worst, c.margin)
            )),
            Err(other) => Err(other.trouble().unwrap_or_default()),
        },
    )
}

/// `synth certify`'s verdict on the mode, for the report and `--json`.
#[derive(Debug, Clone, serde::Serialize)]
pub(super) struct Judged {
    certified: bool,
    /// Whose Lyapunov matrices: the file's or a new search's.
    #[serde(skip_serializing_if = "Option::is_none")]
    witness: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    certificate: Option<ModeCertificateInfo>,
    #[serde(skip_serializing_if = "Option::is_none")]
    message: Option<String>,
    /// With `--prove`: each cell proved on the whole workspace.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) proofs: Option<Vec<CellProof>>,
}

impl Judged {
    pub(super) fn of(r: &Result<(ModeCertificateInfo, &'static str), String>) -> Self {
        match r {
            Ok((info, witness)) => Judged {
                certified: true,
                witness: Some(witness),
                certificate: Some(info.clone()),
                message: None,
                proofs: None,
            },
            Err(m) => Judged {
                certified: false,
                witness: None,
                certificate: None,
                message: Some(m.clone()),
                proofs: None,
            },
        }
    }

    /// Whether every claim holds: the certificate, and each cell's proof against the file's
    /// record.
    pub(super) fn holds(&self) -> bool {
        self.certified
            && self
                .proofs
                .as_ref()
                .is_none_or(|cells| cells.iter().all(|c| c.holds))
    }

    /// The report's lines.
    pub(super) fn line(&self) -> String {
        let mut out = match (&self.certificate, self.witness) {
            (Some(info), Some(w)) => text(info, Some(w)),
            _ => format!(
                "  with the arm's bending mode: NOT certified: {}\n",
                self.message.as_deref().unwrap_or("no certificate")
            ),
        };
        if let Some(cells) = &self.proofs {
            out += &proofs_text(cells);
        }
        out
    }
}

/// `synth certify`'s verdict on the mode ([`judged`]), and with `--prove` (`boxes`) each
/// cell proved on the whole workspace ([`proved`]); `None` without `[synthesis.mode]`.
pub(super) fn verdict(
    spec: &Spec,
    file: &GainsFile,
    boxes: Option<usize>,
) -> Result<Option<Judged>, CliError> {
    let Some(judged) = judged(spec, file) else {
        return Ok(None);
    };
    let mut out = Judged::of(&judged);
    if let (Some(boxes), Ok((info, witness))) = (boxes, &judged) {
        out.proofs = Some(proved(spec, file, (info, witness), boxes)?);
    }
    Ok(Some(out))
}

/// One cell's proof on the whole workspace in `synth certify --prove`, against its record.
#[derive(Debug, Clone, serde::Serialize)]
pub(super) struct CellProof {
    /// The cell, in words.
    cell: String,
    proof: crate::prove::Proof,
    /// The fraction the gains file records for the cell, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    recorded_fraction: Option<f64>,
    /// Whether the proof covers at least what the file records (always, without a record).
    pub(super) holds: bool,
    seconds: f64,
}

/// Proves every cell of the verdict's certificate with the mode on the whole workspace
/// (`crate::prove::mode`, the manipulator's own `J(eta)`), each against the fraction the file
/// records for it when the verdict's witnesses are the file's (`witness`, from [`judged`]): a
/// proof that covers less than the record is a failed claim.
pub(super) fn proved(
    spec: &Spec,
    file: &GainsFile,
    (info, witness): (&ModeCertificateInfo, &str),
    boxes: usize,
) -> Result<Vec<CellProof>, CliError> {
    let the_files = witness == FILES;
    let settings = crate::prove::ProofSettings {
        max_boxes: boxes,
        ..crate::prove::ProofSettings::default()
    };
    let (f, k, g, l) = (file.f(), file.k(), file.g(), file.l());
    let mut out = Vec::new();
    for rec in &info.cell {
        let one = ModeCertificateInfo {
            cell: vec![rec.clone()],
            ..info.clone()
        };
        let started = std::time::Instant::now();
        let cells = modal::prove_cells(spec, &one, (&f, &k, &g, &l), &settings)
            .map_err(|e| CliError::NotCertified(format!("the proof of the mode: {e}")))?;
        let Some((range, proof)) = cells.into_iter().next() else {
            continue;
        };
        let recorded_fraction = rec
            .proof
            .as_ref()
            .filter(|_| the_files)
            .map(|p| p.proved_fraction);
        out.push(CellProof {
            cell: range.describe(),
            holds: recorded_fraction.is_none_or(|r| proof.proved_fraction >= r),
            recorded_fraction,
            proof,
            seconds: started.elapsed().as_secs_f64(),
        });
    }
    Ok(out)
}

/// The report's lines for the cells' proofs.
pub(super) fn proofs_text(cells: &[CellProof]) -> String {
    let mut out = String::from(
        "  the certificate with the mode on the whole workspace box, with the manipulator's own J(eta) (the model error not included), each cell's X:\n",
    );
    for c in cells {
        let p = &c.proof;
        let record = match c.recorded_fraction {
            Some(r) if c.holds => format!(" (the file records {:.2} %)", 100.0 * r),
            Some(r) => format!(" (NOT what the file records: {:.2} %)", 100.0 * r),
            None => String::new(),
        };
        out += &format!(
            "    {}: {:.2} % of the volume proved{record}, {} boxes, {} failing at their centre, {} unproved{}, {:.1} s\n",
            c.cell,
            100.0 * p.proved_fraction,
            p.boxes,
            p.counterexample_boxes,
            p.unproved_boxes,
            if p.budget_exhausted {
                " (box budget reached)"
            } else {
                ""
            },
            c.seconds
        );
        for e in p.counterexamples.iter().take(3) {
            out += &format!(
                "      counterexample: {} fails at [{:.5}, {:.5}, {:.5}], margin {:.4e}\n",
                e.condition, e.point[0], e.point[1], e.point[2], e.margin
            );
        }
    }
    out
}
