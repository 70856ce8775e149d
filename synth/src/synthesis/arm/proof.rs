//! The whole-workspace proof of an arm of one section and any number of tendons, by the
//! prover of the paper's section (`synth::prove`) in the law's coordinates
//! (docs/certification.md, "An arm's proof").
//!
//! The law decides `v` (three rates) and the tendons move at `u = R v`; the module commands
//! `u = M e + ...` with `M` its effective tendon gains ([`effective_gains`]). The arm responds
//! with the bending rates `m' = C^+ u`, so its tip moves at `J_b(eta) C^+ M e`, `J_b = d eta
//! / d (l, a, b)`. With `T = R' C` (square: `R' C = L'` where `L L' = C' C`), `T^-1 = C^+ R`
//! and `C^+ R R' = C^+`, so that `J_b C^+ M = (J_b T^-1)(R' M)`: the paper's section with
//! the map `T` ([`crate::kinematics::CommandMap`]) and the gains `R' M`, whose plant is
//! perturbed by the spec's `D_k` (given in the law's rates) exactly as the arm's `J R + D_k`.
//! With three tendons `R = I`, `T = C` and the gains are the module's own.

use crate::dense::Dense;
use crate::kinematics::CommandMap;
use crate::kinematics::Workspace;
use crate::lmi::{Problem, RobustPoint};
use crate::mat3::{Mat3, Vec3};
use crate::membership::RuleBase;
use crate::prove::{GAIN_ERROR_F32, GAIN_ERROR_F64, Proof, ProofError, ProofSettings, Target};
use crate::spec::{ArmSpec, FloatType};

/// The gains the prover takes: the law's `R' M` per rule (`[F, K, G]`), and the module's
/// blended-gain error as the prover covers it, relative and absolute (`[F, G]`).
pub struct LawGains {
    /// `[F_j]`, `[K_j]`, `[G_j]` in the law's rates.
    pub gains: [Vec<Mat3>; 3],
    /// Relative blended-gain error ([`Target::gain_error`]).
    pub relative: f64,
    /// Absolute blended-gain error, entry by entry, for `F` and `G`.
    pub absolute: [Mat3; 2],
}

/// Why the prover does not take `spec`'s arm (yet), or `None`: for two or three sections
/// ([`crate::prove::arm`]) integral action and a norm-bound model error are not built.
pub fn unsupported(spec: &ArmSpec) -> Option<String> {
    let (s, syn) = (spec.sections(), &spec.synthesis);
    let what = if syn.integral {
        "integral action"
    } else if syn.model_error_bound.is_some_and(|d| d > 0.0) {
        "a norm-bound model error"
    } else {
        return None;
    };
    (s != 1).then(|| format!("{what} on an arm of {s} sections yet"))
}

/// Why the counterexample-guided synthesis does not take `spec`'s arm (yet), or `None`: it
/// takes one section (of any number of tendons).
pub fn refine_unsupported(spec: &ArmSpec) -> Option<String> {
    let s = spec.sections();
    (s != 1).then(|| {
        format!("an arm of {s} sections yet: it takes one section (of any number of tendons)")
    })
}

/// The map `T` from the section's bending coordinates to the law's rates: `R' C`, or the
/// routing matrix `C` itself with three tendons.
pub fn command_map(spec: &ArmSpec) -> Result<CommandMap, ProofError> {
    if let Some(why) = refine_unsupported(spec) {
        return Err(ProofError::Unsupported(why));
    }
    let arm = &spec.model.arm;
    let c = arm.routing();
    let c = Dense::from_fn(c.rows(), c.cols(), |r, k| c.at(r, k));
    let t = match super::tendon_map(arm) {
        Some(r) => r.transpose().mul(&c),
        None => c,
    };
    CommandMap::new(t.to_mat3())
        .ok_or_else(|| ProofError::Invalid("the map R' C is singular".into()))
}

/// `R' M` for each of `ms`, or `M` with as many tendons as task coordinates.
fn in_law(r: Option<&Dense>, ms: &[Dense]) -> Vec<Dense> {
    ms.iter()
        .map(|m| r.map_or_else(|| m.clone(), |r| r.transpose().mul(m)))
        .collect()
}

/// Entrywise `|R'| |M_j|` summed over the rules, or their largest where the weights sum
/// to 1 (then `sum_j w_j |R'| |M_j|` is at most the largest).
fn scale(r: &Dense, ms: &[Dense], unity: bool) -> Dense {
    let abs = |d: &Dense| Dense::from_fn(d.rows(), d.cols(), |i, k| d.at(i, k).abs());
    let rt = abs(&r.transpose());
    let (rows, cols) = (r.cols(), ms.first().map_or(0, Dense::cols));
    let mut out = Dense::zeros(rows, cols);
    for m in ms {
        let e = rt.mul(&abs(m));
        out = Dense::from_fn(rows, cols, |i, k| {
            let (o, v) = (out.at(i, k), e.at(i, k));
            if unity { o.max(v) } else { o + v }
        });
    }
    out
}

/// [`law_gains`] of any arm, in [`Dense`] matrices (`t x t` each).
pub struct LawGainsN {
    /// `[F_j]`, `[K_j]`, `[G_j]` in the law's rates.
    pub gains: [Vec<Dense>; 3],
    /// Relative blended-gain error.
    pub relative: f64,
    /// Absolute blended-gain error, entry by entry, for `F` and `G`.
    pub absolute: [Dense; 2],
}

/// The module's effective tendon gains (`[F, K, G]`, [`super::effective_gains`]) in the
/// law's rates, with the error the prover covers. With as many tendons as task coordinates
/// the gains are the module's own and the error relative, as for the paper's section.
/// Otherwise the module's error, `gain_error sum_j w_j |M_j|` on each tendon, reaches the
/// law's rates as at most `gain_error sum_j w_j |R'| |M_j|`, which the absolute error
/// bounds; the products `R' M` in f64 add at most `1e-14` of the same (`4` terms of at most
/// `8` tendons a sum).
pub fn law_gains_n(spec: &ArmSpec, [f, k, g]: &[Vec<Dense>; 3]) -> LawGainsN {
    let relative = match spec.output.float {
        FloatType::F32 => GAIN_ERROR_F32,
        _ => GAIN_ERROR_F64,
    };
    let r = super::tendon_map(&spec.model.arm);
    let gains = [
        in_law(r.as_ref(), f),
        in_law(r.as_ref(), k),
        in_law(r.as_ref(), g),
    ];
    let t = spec.task();
    match r {
        None => LawGainsN {
            gains,
            relative,
            absolute: [Dense::zeros(t, t), Dense::zeros(t, t)],
        },
        Some(r) => {
            let unity = spec.model.rules.iter().all(RuleBase::is_partition_of_unity);
            let covered = |ms: &[Dense]| {
                let s = scale(&r, ms, unity);
                Dense::from_fn(t, t, |i, k| s.at(i, k) * (relative + 1e-14))
            };
            LawGainsN {
                gains,
                relative: 0.0,
                absolute: [covered(f), covered(g)],
            }
        }
    }
}

/// [`law_gains_n`] of a one-section arm, in 3 x 3 matrices.
pub fn law_gains(spec: &ArmSpec, effective: &[Vec<Dense>; 3]) -> LawGains {
    let n = law_gains_n(spec, effective);
    let three = |ms: &[Dense]| ms.iter().map(Dense::to_mat3).collect();
    LawGains {
        gains: [three(&n.gains[0]), three(&n.gains[1]), three(&n.gains[2])],
        relative: n.relative,
        absolute: n.absolute.map(|d| d.to_mat3()),
    }
}

/// The problem the prover reads: `claimed` (the law's rates) without its tendon map, which
/// only the constant tendon-speed conditions read (checked by `synth::verify`, not proved
/// here).
fn prover_problem(claimed: &Problem) -> Problem {
    Problem {
        tendon_map: None,
        ..claimed.clone()
    }
}

/// Proves the design `x` with the module's effective tendon gains `effective`
/// ([`super::effective_gains`]) on the section's whole workspace box with the arm's own
/// `J(eta)` and every model-error vertex; `claimed` carries the levels (the law's
/// problem, [`super::problem_of`]). Returns the report and the time it took.
pub fn prove(
    spec: &ArmSpec,
    claimed: &Problem,
    x: &Dense,
    effective: &[Vec<Dense>; 3],
    settings: &ProofSettings,
) -> Result<(Proof, std::time::Duration), ProofError> {
    let started = std::time::Instant::now();
    if spec.sections() > 1 {
        let proof = prove_sections(spec, claimed, x, effective, settings)?;
        return Ok((proof, started.elapsed()));
    }
    let plant = command_map(spec)?;
    let rules = &spec.model.rules[0];
    if spec
        .model
        .local
        .iter()
        .enumerate()
        .any(|(j, l)| l.terms != [j])
    {
        return Err(ProofError::Invalid(
            "the rules are not in the section's own order".into(),
        ));
    }
    let law = law_gains(spec, effective);
    let vertices: Vec<Mat3> = spec
        .synthesis
        .model_error_vertices
        .iter()
        .map(|d| Dense::from_fn(3, 3, |r, c| d.at(r, c)).to_mat3())
        .collect();
    let problem = prover_problem(claimed);
    let [f, k, g] = &law.gains;
    let target = Target {
        problem: &problem,
        plant,
        rules,
        workspace: spec.workspaces[0].axes(),
        vertices: &vertices,
        x,
        f,
        k,
        g,
        gain_error: law.relative,
        gain_error_abs: law.absolute,
        precision: spec.output.float.name(),
    };
    let proof = crate::prove::prove(&target, settings)?;
    Ok((proof, started.elapsed()))
}

/// [`prove`] for two or three sections ([`crate::prove::arm`]): on the product of the
/// sections' boxes, each end in the frame of its base.
fn prove_sections(
    spec: &ArmSpec,
    claimed: &Problem,
    x: &Dense,
    effective: &[Vec<Dense>; 3],
    settings: &ProofSettings,
) -> Result<Proof, ProofError> {
    let boxes: Vec<[[f64; 2]; 3]> = spec.workspaces.iter().map(Workspace::axes).collect();
    prove_on(spec, (claimed, x, effective), &boxes, settings)
}

/// [`prove_sections`] on the product of `boxes` (one per section, its end in the frame of
/// its base) in place of the spec's: a part of the workspace, say.
pub fn prove_on(
    spec: &ArmSpec,
    design: (&Problem, &Dense, &[Vec<Dense>; 3]),
    boxes: &[[[f64; 2]; 3]],
    settings: &ProofSettings,
) -> Result<Proof, ProofError> {
    with_target(spec, design, boxes, |t| {
        crate::prove::arm::prove(t, settings)
    })?
}

/// Per condition, vertex by vertex, whether the prover's own reduced matrices are positive
/// definite at the sections' ends `q` (each in the frame of its base), with the module's
/// nominal gains ([`crate::prove::arm::decided_at`]): for comparing them with the full ones.
pub fn decided_at(
    spec: &ArmSpec,
    design: (&Problem, &Dense, &[Vec<Dense>; 3]),
    q: &[f64],
) -> Result<Vec<bool>, ProofError> {
    let boxes: Vec<[[f64; 2]; 3]> = spec.workspaces.iter().map(Workspace::axes).collect();
    with_target(spec, design, &boxes, |t| {
        crate::prove::arm::decided_at(t, q)
    })?
}

/// `f` of the prover's target for the design `(claimed, x, effective)` of a spec of two or
/// three sections on the product of `boxes`: the law's gains and error ([`law_gains_n`]),
/// the spec's vertices, the levels of `claimed`.
fn with_target<R>(
    spec: &ArmSpec,
    (claimed, x, effective): (&Problem, &Dense, &[Vec<Dense>; 3]),
    boxes: &[[[f64; 2]; 3]],
    f: impl FnOnce(&crate::prove::arm::ArmTarget<'_>) -> R,
) -> Result<R, ProofError> {
    if let Some(why) = unsupported(spec) {
        return Err(ProofError::Unsupported(why));
    }
    let law = law_gains_n(spec, effective);
    let t = spec.task();
    let vertices: Vec<Dense> = spec
        .synthesis
        .model_error_vertices
        .iter()
        .map(|d| Dense::from_fn(t, t, |r, c| d.at(r, c)))
        .collect();
    let problem = prover_problem(claimed);
    let r = super::tendon_map(&spec.model.arm);
    let [f_law, _, g_law] = &law.gains;
    Ok(f(&crate::prove::arm::ArmTarget {
        problem: &problem,
        model: &spec.model,
        tendon_map: r.as_ref(),
        boxes,
        vertices: &vertices,
        x,
        f: f_law,
        g: g_law,
        gain_error: law.relative,
        gain_error_abs: [&law.absolute[0], &law.absolute[1]],
        precision: spec.output.float.name(),
    }))
}

/// The robust points (the law's rates) at the tip positions `points` of a one-section arm,
/// once per model-error vertex: `J(eta) R + D_k` with the weights there. Points no arc
/// reaches are skipped.
pub fn robust_points_at(spec: &ArmSpec, points: Vec<Vec3>) -> Vec<RobustPoint> {
    let arm = &spec.model.arm;
    let r = super::tendon_map(arm);
    let vertices = super::vertices_in(spec, super::Coordinates::Law);
    let mut out = Vec::new();
    for eta in points {
        let Some(j) = arm.jacobian(&eta) else {
            continue;
        };
        let b = super::plant(&j, r.as_ref());
        let w = spec.model.weights_at_local(&[eta]);
        for d in &vertices {
            out.push(RobustPoint {
                eta,
                w: w.clone(),
                b: b.add_scaled(1.0, d),
            });
        }
    }
    out
}
