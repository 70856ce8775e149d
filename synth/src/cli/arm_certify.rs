//! `synth certify` of an arm's gains file (`[[section]]` spec): the independent check of the
//! gains as written, in tendon space, with the file's `X` (an arm's gains file always holds
//! its witness) against the spec's levels, never levels read from the file; the same again
//! for the law the spec's module computes from them; optionally the conditions on a grid
//! with the arm's own `J(eta)` (a sampled report) and, for one section, the proof on the
//! whole workspace box with the same `X`.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use super::{CertifyArgs, CliError, Io, Verdict};
use crate::gains::arm::ArmGainsFile;
use crate::prove::{Proof, ProofSettings};
use crate::spec::ArmSpec;
use crate::synthesis::arm::{self, ArmGridReport};
use crate::verify::Certificate;

/// `synth certify --json` of an arm.
#[derive(Serialize)]
struct Certified<'a> {
    spec: &'a str,
    gains_file: String,
    status: &'static str,
    /// The gains as written, in tendon space.
    certificate: &'a Certificate,
    /// The law the spec's module computes from them.
    rendered: &'a Certificate,
    #[serde(skip_serializing_if = "Option::is_none")]
    true_jacobian: Option<&'a ArmGridReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    proof: Option<&'a Proof>,
}

/// `--grid N` (or the spec's `certify_grid`) within an arm's grid budget.
fn grid_of(spec: &ArmSpec, grid: Option<usize>) -> Result<Option<usize>, CliError> {
    let Some(n) = grid.or(spec.synthesis.certify_grid) else {
        return Ok(None);
    };
    let vertices = spec.synthesis.model_error_vertices.len();
    let points = crate::budget::grid_points_in(spec.task(), n, vertices, false);
    if (2..=crate::spec::MAX_FIDELITY_GRID).contains(&n)
        && points <= crate::budget::MAX_ARM_GRID_POINTS
    {
        return Ok(Some(n));
    }
    Err(CliError::Usage(format!(
        "--grid: expected 2 to {} points per axis of each section's box and at most {} point checks, found {n} ({n}^{} points, {} checks)",
        crate::spec::MAX_FIDELITY_GRID,
        crate::diag::Num(crate::budget::MAX_ARM_GRID_POINTS),
        spec.task(),
        crate::diag::Num(points)
    )))
}

/// The proof of the law the module computes, with the file's `X`, for `--prove`.
fn proof(
    spec: &ArmSpec,
    file: &ArmGainsFile,
    boxes: usize,
) -> Result<(Proof, std::time::Duration), CliError> {
    if let Some(why) = arm::proof::unsupported(spec) {
        return Err(CliError::Usage(format!("--prove: not built for {why}")));
    }
    let most = crate::budget::max_arm_proof_boxes(spec.sections());
    if spec.sections() > 1 && boxes > most {
        return Err(CliError::Usage(format!(
            "--prove-boxes: expected at most {most} boxes for an arm of {} sections (about 3.5 minutes), found {boxes}",
            spec.sections()
        )));
    }
    let effective = crate::emit::arm::effective_gains(spec, file);
    let settings = ProofSettings {
        max_boxes: boxes,
        ..ProofSettings::default()
    };
    let claimed = arm::problem_of(spec);
    arm::proof::prove(spec, &claimed, &file.certificate.x, &effective, &settings)
        .map_err(|e| CliError::NotCertified(format!("{}: {e}", spec.name)))
}

/// `synth certify` of the arm spec `(path, source)` with the gains file `gains_path`.
pub(super) fn certify(
    (path, source): (&Path, String),
    gains_path: &Path,
    args: CertifyArgs,
    json: bool,
    io: &mut Io<'_>,
) -> Result<Verdict, CliError> {
    if args.x_max.is_some() {
        return Err(CliError::Usage(
            "--x-max: an arm's gains file holds its X, which certify checks (it searches for none)"
                .into(),
        ));
    }
    let spec = ArmSpec::parse(path, source)?;
    let file = ArmGainsFile::load_for(gains_path, &spec)?;
    let grid = grid_of(&spec, args.grid)?;
    let checked = arm::check_in_tendons(&spec, &file.certificate.x, &file.gains());
    let rendered = crate::emit::arm::rendered_check(&spec, &file);
    let report = grid.map(|n| arm::grid_report(&spec, &file.certificate.x, &file.gains(), n));
    // Without --prove-boxes, the spec's own budget (what its gains file was proved with).
    let budget = |b: usize| match (args.boxes_given, spec.synthesis.prove) {
        (false, Some(own)) => own,
        (false, None) if spec.sections() > 1 => crate::budget::max_arm_proof_boxes(spec.sections()),
        _ => b,
    };
    let proved = args
        .proof
        .map(|b| proof(&spec, &file, budget(b)))
        .transpose()?;
    let holds = checked.certified
        && rendered.certified
        && proved
            .as_ref()
            .is_none_or(|(p, _)| p.proved_fraction >= spec.synthesis.prove_at_least);
    let verdict = if holds {
        Verdict::Success
    } else {
        Verdict::NotCertified
    };
    if json {
        io.json(&Certified {
            spec: &spec.name,
            gains_file: gains_path.to_string_lossy().into_owned(),
            status: if holds { "certified" } else { "not certified" },
            certificate: &checked,
            rendered: &rendered,
            true_jacobian: report.as_ref(),
            proof: proved.as_ref().map(|(p, _)| p),
        })?;
        return Ok(verdict);
    }
    let mut text = format!(
        "gains {} for arm spec `{}`: {}\n",
        crate::diag::shown(gains_path),
        spec.name,
        if holds { "certified" } else { "NOT certified" }
    );
    let _ = writeln!(
        text,
        "  as written, in tendon space, with the file's X and the spec's levels: {}, margin {:.4e} at {}",
        if checked.certified {
            "certified"
        } else {
            "not certified"
        },
        checked.margin,
        checked.worst
    );
    let _ = writeln!(
        text,
        "  the law the {} module computes from them: {}, margin {:.4e} at {}",
        spec.output.float.name(),
        if rendered.certified {
            "certified"
        } else {
            "not certified"
        },
        rendered.margin,
        rendered.worst
    );
    if let Some(r) = &report {
        let _ = writeln!(
            text,
            "  true J(eta): the conditions hold at {} of {} sampled points ({}^{} grid, {} model-error vertices); worst margin {:.4e}",
            r.holds,
            r.points,
            r.n,
            spec.task(),
            r.model_error_vertices,
            r.worst_margin
        );
    }
    if let Some((p, time)) = &proved {
        text.push_str(&super::proof_text(p, *time));
    }
    io.print(&text)?;
    Ok(verdict)
}
