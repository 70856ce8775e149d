//! From an arm's gains file to code: fills [`codegen::arm::ArmController`] from the spec and
//! the file, with the independent check of the gains as the module holds them (rounded to
//! its precision) in tendon space, against the spec's levels and the file's `X`.

use codegen::arm::{ArmBound, ArmController, ArmSection};

use crate::blueprint::{float_of, variables};
use crate::dense::Dense;
use crate::gains::arm::ArmGainsFile;
use crate::spec::{ArmSpec, FloatType};
use crate::synthesis::arm;
use crate::verify::Certificate;

/// The law the module computes from `file`'s gains ([`arm::effective_gains`]).
pub fn effective_gains(spec: &ArmSpec, file: &ArmGainsFile) -> [Vec<Dense>; 3] {
    arm::effective_gains(spec, &file.gains())
}

/// The independent check of the law the spec's module computes ([`effective_gains`]), in
/// tendon space, with the file's `X` and the spec's levels.
pub fn rendered_check(spec: &ArmSpec, file: &ArmGainsFile) -> Certificate {
    arm::check_in_tendons(spec, &file.certificate.x, &effective_gains(spec, file))
}

/// The header's sentence on `check`, the check of the gains as rendered, against the spec's
/// levels: with `bandwidth` (the spec's `max_bandwidth`) the poles' bound it checked too.
fn sentence(
    float: FloatType,
    projects: bool,
    check: &Certificate,
    bandwidth: Option<f64>,
) -> String {
    let held = match float {
        FloatType::F32 => "rounded to f32",
        _ => "as computed, in f64",
    };
    let projected = if projects {
        ", with every command's inconsistent part removed as the module does"
    } else {
        ""
    };
    let verdict = if check.certified {
        let poles = bandwidth.map_or_else(String::new, |b| {
            format!(
                "; every pole of the loop on the fuzzy model (its rule pairs) at a real part of at least -{} 1/s",
                crate::diag::Num(b)
            )
        });
        format!("certified, worst margin {:.3e}{poles}", check.margin)
    } else {
        format!(
            "NOT certified, worst margin {:.3e} at {}",
            check.margin, check.worst
        )
    };
    format!(
        "The gains as the generated module holds them ({held}{projected}) were checked again in tendon space, independently of the solver: {verdict}."
    )
}

/// What a proof covered, in one sentence: the conditions, proved on the workspace box (the
/// product of the `sections`' boxes) with the arm's own `J(eta) + D_k` at each of the spec's
/// `vertices` model-error vertices, for the law the module computes, on the whole box or the
/// share of its volume proved.
pub fn proof_sentence(p: &crate::prove::Proof, vertices: usize, sections: usize) -> String {
    let share = match (p.proved_fraction >= 1.0, sections > 1) {
        (true, false) => "on the whole workspace box".to_string(),
        (false, false) => format!(
            "on {} % of the workspace box's volume only (the rest unproved)",
            p.percent()
        ),
        (true, true) => {
            "on the whole product of the sections' boxes (each end in the frame of its base)"
                .to_string()
        }
        (false, true) => format!(
            "on {} % of the volume of the product of the sections' boxes (each end in the frame of its base) only (the rest unproved)",
            p.percent()
        ),
    };
    let plant = match vertices {
        0 => "the arm's own J(eta)".to_string(),
        n => format!(
            "J(eta) + D_k, the arm's own J(eta) at each of the spec's {n} model-error vertices D_k"
        ),
    };
    let error = if p.gain_error_abs > 0.0 {
        format!("up to {:.2e} per entry", p.gain_error_abs)
    } else {
        format!("{:e} relative", p.gain_error)
    };
    format!(
        "Proved {share}, not sampled, with {plant} (synth::prove in the law's rates, {} boxes): {}; for the law this module computes from its {} gains, with a blended-gain error of {error}.",
        p.boxes,
        p.conditions.join("; "),
        p.precision
    )
}

/// The renderer's input for `spec` with the gains of `file`; `check` is
/// [`rendered_check`]'s verdict. `spec_file`, `gains_file` and `command` go into the header
/// as given.
pub fn controller(
    spec: &ArmSpec,
    (spec_file, gains_file, command): (&str, &str, &str),
    file: &ArmGainsFile,
    check: &Certificate,
) -> ArmController {
    let s = &spec.synthesis;
    let sections = spec
        .model
        .arm
        .sections()
        .iter()
        .zip(&spec.workspaces)
        .zip(&spec.model.rules)
        .map(|((section, w), r)| ArmSection {
            d: section.d,
            tendon_angles_deg: section.tendon_angles_deg.clone(),
            workspace: w.axes(),
            variables: variables(r),
        })
        .collect();
    let [f, k, g] = file.gains();
    let all = |ms: &[Dense]| ms.iter().map(Dense::to_rows).collect::<Vec<_>>();
    let bound = match (&check.tendon_bound, s.max_initial_error) {
        (Some(speed), Some(r0)) if check.certified => Some(ArmBound {
            speed: speed.clone(),
            initial_error: r0,
            invariance: file
                .certificate
                .envelope_invariance
                .clone()
                .unwrap_or_default(),
        }),
        _ => None,
    };
    ArmController {
        name: spec.name.clone(),
        description: spec.description.clone(),
        spec_file: spec_file.to_string(),
        spec_sha256: spec.design_sha256.clone(),
        gains_file: gains_file.to_string(),
        command: command.to_string(),
        arcsynth_version: crate::ARCSYNTH_VERSION.to_string(),
        float: float_of(spec.output.float),
        sections,
        points: file.rule.iter().map(|r| r.point.clone()).collect(),
        f: all(&f),
        g: all(&g),
        k: s.integral.then(|| all(&k)),
        inconsistent: arm::held_inconsistent(spec),
        period: s.sample_rate_hz.map(|hz| 1.0 / hz),
        limit: s.max_tendon_speed.clone(),
        bound,
        sigma: [s.sigma1, s.sigma2],
        eps: [s.eps1, s.eps2],
        margin: file.certificate.margin,
        proof: (file.certificate.proof.as_ref())
            .map(|p| proof_sentence(p, s.model_error_vertices.len(), spec.sections())),
        rendered_check: sentence(
            spec.output.float,
            spec.model.arm.tendons() > spec.task(),
            check,
            s.max_bandwidth,
        ),
    }
}
