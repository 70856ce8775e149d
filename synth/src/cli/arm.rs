//! `synth solve` of an arm given by `[[section]]`: the design solved in the law's
//! coordinates, its gains mapped to tendon space and checked there as the gains file holds
//! them and again as the module holds them (rounded to its precision); the gains file, the
//! Rust module (and `lib.rs`) and the C module are written, as one set, only when both
//! checks certify them.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use super::{CliError, Io, SolveDirs, Verdict, json};
use crate::diag::InputError;
use crate::emit;
use crate::gains::GainsFile;
use crate::gains::arm::ArmGainsFile;
use crate::lmi::SolveSettings;
use crate::spec::ArmSpec;
use crate::synthesis::arm::ArmDesign;
use crate::synthesis::{self, SynthesisError, arm};
use crate::verify::Certificate;

/// `synth solve --json` of an arm.
#[derive(Serialize)]
struct ArmSolved<'a> {
    spec: &'a str,
    status: &'static str,
    gains_file: String,
    sections: usize,
    tendons: usize,
    rules: usize,
    margin: f64,
    worst: String,
    tendon_bound: Option<&'a [f64]>,
    robust_points: Option<usize>,
    true_jacobian: Option<&'a arm::ArmGridReport>,
    proof: Option<&'a crate::prove::Proof>,
    /// The worst margin of the check of the gains as the module holds them.
    rendered_margin: f64,
    /// The module files written (Rust module, `lib.rs`, C header and source).
    modules: Vec<String>,
    solve_time_ms: f64,
}

/// `synth solve` of the arm spec at `path` (its text `source`).
pub(super) fn solve(
    path: &Path,
    source: &str,
    dirs: &SolveDirs,
    json: bool,
    io: &mut Io<'_>,
) -> Result<Verdict, CliError> {
    let spec = match ArmSpec::parse(path, source.to_string()) {
        Ok(s) => s,
        Err(e) => {
            if json {
                io.json(&e.to_json())?;
            }
            return Err(CliError::Input(e));
        }
    };
    if let Some((field, why)) = arm::unsupported(&spec) {
        let problem = (field.to_string(), why);
        return Err(InputError::at_fields(path, source, vec![problem]).into());
    }
    let c_dir = dirs.c_for(spec.output.c);
    let target = dirs.out.join(GainsFile::file_name(&spec.name));
    let targets = super::solve_targets(
        &spec.name,
        &dirs.out,
        dirs.code.as_deref(),
        c_dir.as_deref(),
    );
    crate::output::check_targets(targets.iter().map(PathBuf::as_path), &[path.to_path_buf()])?;
    let (size, solves, estimate) = synthesis::arm_solve_plan(&spec);
    crate::budget::check_planned(&size, solves, estimate)
        .map_err(|e| CliError::TooLarge(format!("{}: {e}", crate::diag::shown(path))))?;
    let started = Instant::now();
    let outcome = design_file(&spec, path);
    let elapsed_ms = started.elapsed().as_secs_f64() * 1e3;
    let (file, text) = match outcome {
        Ok(done) => done,
        Err(error) => {
            if let (true, CliError::Synthesis { error, .. }) = (json, &error) {
                io.json(&json::Unsolved {
                    status: error.status(),
                    message: error.to_string(),
                    solve_time_ms: elapsed_ms,
                })?;
            }
            return Err(error);
        }
    };
    let rendered = emit::arm::rendered_check(&spec, &file);
    if !rendered.certified {
        return Err(CliError::NotCertified(format!(
            "arm spec `{}` ({}): certified, but not for the gains as the {} module holds them (worst margin {:.3e} at {}), so nothing was written: choose larger margins or output.float = \"f64\"",
            spec.name,
            crate::diag::shown(path),
            spec.output.float.name(),
            rendered.margin,
            rendered.worst
        )));
    }
    let command = format!("synth solve {}", path.to_string_lossy());
    let names = (
        path.to_string_lossy().into_owned(),
        target.to_string_lossy().into_owned(),
    );
    let controller = emit::arm::controller(&spec, (&names.0, &names.1, &command), &file, &rendered);
    let dirs_locked = std::iter::once(crate::output::parent_dir(&target))
        .chain(dirs.code.as_deref())
        .chain(c_dir.as_deref());
    let _lock = crate::output::DirLock::acquire_all(dirs_locked)?;
    let mut set = crate::output::OutputSet::new();
    set.protect(path).add(&target, text);
    let render_failed = |e: codegen::RenderError| CliError::Failure(e.to_string());
    if let Some(dir) = dirs.code.as_deref() {
        let module = codegen::arm::render_arm_module(&controller).map_err(render_failed)?;
        let lib = emit::lib_with(dir, &spec.name).map_err(CliError::Failure)?;
        set.add(&dir.join(format!("{}.rs", spec.name)), module)
            .add(&dir.join("lib.rs"), lib);
    }
    if let Some(dir) = c_dir.as_deref() {
        let m = codegen::arm::render_arm_c(&controller).map_err(render_failed)?;
        let [h, src] = super::c_files(dir, &spec.name);
        set.add(&h, m.header).add(&src, m.source);
    }
    set.commit()?;
    let written: Vec<PathBuf> = targets.into_iter().skip(1).collect();
    report(
        &spec,
        &file,
        (&target, &written),
        (&rendered, elapsed_ms),
        json,
        io,
    )?;
    Ok(Verdict::Success)
}

/// The design of `spec`, its gains in tendon space checked as written, and the file's text;
/// nothing written.
pub(super) fn design_file(spec: &ArmSpec, path: &Path) -> Result<(ArmGainsFile, String), CliError> {
    let context = format!("spec `{}` ({})", spec.name, crate::diag::shown(path));
    let failed = |error| CliError::Synthesis {
        context: context.clone(),
        error,
    };
    let (design, proof) = designed(spec, path)?;
    let gains = arm::tendon_gains(spec, &design);
    let certificate = arm::check_in_tendons(spec, &design.x, &gains);
    if !certificate.certified {
        return Err(failed(SynthesisError::NotCertified {
            solver: design.solver.clone(),
            certificate: Box::new(certificate),
        }));
    }
    let robust = arm::robust_points(spec, arm::Coordinates::Tendons).len();
    let mut file = ArmGainsFile::new(
        spec,
        &path.to_string_lossy(),
        &design,
        &gains,
        (&certificate, robust),
    );
    file.certificate.proof = proof.map(|(p, _)| p);
    file.certificate.true_jacobian = spec
        .synthesis
        .certify_grid
        .map(|n| arm::grid_report(spec, &design.x, &gains, n));
    let command = format!("synth solve {}", path.to_string_lossy());
    // to_toml parses the text back and compares: the file holds the numbers checked above.
    let text = file.to_toml(&command).map_err(CliError::Failure)?;
    Ok((file, text))
}

/// The design of `spec` and, with `robust = "proved"` or `prove = true`, its proof on the
/// whole workspace (for the law the module computes): the counterexample-guided rounds,
/// or one solve proved after it. A proof that leaves part of the box is an error (exit 6).
fn designed(
    spec: &ArmSpec,
    path: &Path,
) -> Result<(ArmDesign, Option<super::TimedProof>), CliError> {
    let s = &spec.synthesis;
    let settings = SolveSettings::default();
    if s.refine {
        let named = (spec, spec.name.as_str(), s.prove);
        return super::refine_design(named, path, &settings, &mut |_| {});
    }
    let context = format!("spec `{}` ({})", spec.name, crate::diag::shown(path));
    let design = arm::solve(spec, &settings).map_err(|error| CliError::Synthesis {
        context: context.clone(),
        error,
    })?;
    let Some(max_boxes) = s.prove else {
        return Ok((design, None));
    };
    let proof_settings = crate::prove::ProofSettings {
        max_boxes,
        ..crate::prove::ProofSettings::default()
    };
    let effective = arm::effective_gains(spec, &arm::tendon_gains(spec, &design));
    let claimed = arm::problem_of(spec);
    let (p, time) = arm::proof::prove(spec, &claimed, &design.x, &effective, &proof_settings)
        .map_err(|e| CliError::NotCertified(format!("{context}: {e}")))?;
    if let Some(why) = super::short_of(&p, s.prove_at_least) {
        return Err(CliError::NotCertified(format!(
            "{context}: certified, but {why}, so nothing was written:\n{}",
            super::proof_text(&p, time).trim_end()
        )));
    }
    Ok((design, Some((p, time))))
}

/// `"s"` unless `n` is 1.
fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// What `synth solve` prints for an arm's design.
fn report(
    spec: &ArmSpec,
    file: &ArmGainsFile,
    (target, written): (&Path, &[PathBuf]),
    (rendered, elapsed_ms): (&Certificate, f64),
    json: bool,
    io: &mut Io<'_>,
) -> Result<(), CliError> {
    let c = &file.certificate;
    let shown = crate::diag::shown(target);
    if json {
        return io.json(&ArmSolved {
            spec: &spec.name,
            status: "certified",
            gains_file: target.to_string_lossy().into_owned(),
            sections: file.arm.sections,
            tendons: file.arm.tendons,
            rules: file.rule.len(),
            margin: c.margin,
            worst: c.worst.clone(),
            tendon_bound: c.tendon_bound.as_deref(),
            robust_points: c.robust_points,
            true_jacobian: c.true_jacobian.as_ref(),
            proof: c.proof.as_ref(),
            rendered_margin: rendered.margin,
            modules: written
                .iter()
                .map(|p| p.to_string_lossy().into_owned())
                .collect(),
            solve_time_ms: elapsed_ms,
        });
    }
    let mut text = format!(
        "arm spec `{}`: certified ({} section{}, {} task variables, {} tendons, {} rule{})\n  margin {:.4e} at {}; lambda_min(X) = {:.4e}\n  checked: {}\n",
        spec.name,
        file.arm.sections,
        plural(file.arm.sections),
        file.arm.task_variables,
        file.arm.tendons,
        file.rule.len(),
        plural(file.rule.len()),
        c.margin,
        c.worst,
        c.lambda_min_x,
        c.checked,
    );
    if let Some(r) = &c.true_jacobian {
        text += &format!(
            "  true J(eta): the conditions hold at {} of {} sampled points ({}^{} grid, {} model-error vertices); worst margin {:.4e}\n",
            r.holds, r.points, r.n, file.arm.task_variables, r.model_error_vertices, r.worst_margin
        );
    }
    if let Some(n) = c.robust_points {
        text += &format!(
            "  robust grid: imposed and checked with the arm's own J(eta) at {n} sampled point-vertex pairs; not proved between them\n"
        );
    }
    if let Some(p) = &c.proof {
        text += &format!(
            "  {}\n",
            emit::arm::proof_sentence(
                p,
                spec.synthesis.model_error_vertices.len(),
                spec.sections(),
            )
        );
    }
    if let (Some(b), Some(r0)) = (&c.tendon_bound, c.max_initial_error) {
        text += &format!("  tendon speeds at most {b:.4?} m/s for initial errors up to {r0} m\n");
    }
    text += &format!(
        "  the gains as the {} module holds them: certified, margin {:.4e}\n  Clarabel {}: {} iterations, {:.1} ms in all\n  wrote {shown}\n",
        spec.output.float.name(),
        rendered.margin,
        file.solver.status,
        file.solver.iterations,
        elapsed_ms
    );
    for p in written {
        text += &format!("  wrote {}\n", crate::diag::shown(p));
    }
    io.print(&text)
}
