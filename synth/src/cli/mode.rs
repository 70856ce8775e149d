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
        return Some(Ok((info, "the file's Lyapunov matrices")));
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
}

impl Judged {
    pub(super) fn of(r: &Result<(ModeCertificateInfo, &'static str), String>) -> Self {
        match r {
            Ok((info, witness)) => Judged {
                certified: true,
                witness: Some(witness),
                certificate: Some(info.clone()),
                message: None,
            },
            Err(m) => Judged {
                certified: false,
                witness: None,
                certificate: None,
                message: Some(m.clone()),
            },
        }
    }

    /// The report's line.
    pub(super) fn line(&self) -> String {
        match (&self.certificate, self.witness) {
            (Some(info), Some(w)) => text(info, Some(w)),
            _ => format!(
                "  with the arm's bending mode: NOT certified: {}\n",
                self.message.as_deref().unwrap_or("no certificate")
            ),
        }
    }
}
