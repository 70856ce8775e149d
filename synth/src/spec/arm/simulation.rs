//! `[simulation]` of an arm given by `[[section]]` (specs/README.md, "Any arm"): the run's
//! length, the arm's start, the plant's model error, the closed-loop Jacobian baseline's
//! gains and the real loop's imperfections, every vector of the arm's sizes (`3 S`
//! coordinates, one entry per tendon). The runs are sampled at the spec's control rate.

use super::super::raw::RawArmSimulation;
use super::super::validate::{Problems, imperfection_problems};
use crate::arm::Arm;
use crate::dense::Matrix;
use crate::diag::Num;
use crate::imperfections::ArmImperfections;

/// The closed-loop Jacobian baseline's gain on every coordinate when none is given (1/s),
/// the paper's (Section IV).
pub const DEFAULT_JACOBIAN_GAIN: f64 = 0.1;

/// A validated `[simulation]` of an arm (or its defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSimulation {
    /// Final time (s).
    pub duration: f64,
    /// `eta(0)`, every section's end (`3 S`; defaults to the reference's start).
    pub initial: Vec<f64>,
    /// The plant's model error `D` in the law's rates (`3 S x 3 S`, as the synthesis's
    /// vertices): the plant is `J(eta) + D R'`. `None`: the arm's own kinematics.
    pub model_error: Option<Matrix>,
    /// The closed-loop Jacobian baseline's gains, one per coordinate of `eta` (1/s).
    pub jacobian_gain: Vec<f64>,
    /// The real loop's imperfections.
    pub imperfections: ArmImperfections,
    /// The arm's own dynamics (docs/dynamics.md, "An arm of several sections"):
    /// `[simulation.dynamics]`, which the flags `--mode-frequency`, `--mode-damping` and
    /// `--actuator-lag` override.
    pub dynamics: crate::dynamics::ArmDynamics,
}

/// What a run needs of the spec besides `[simulation]`.
pub(in crate::spec) struct Context<'a> {
    pub(in crate::spec) arm: &'a Arm,
    pub(in crate::spec) boxes: &'a [super::Workspace],
    pub(in crate::spec) initial: &'a [f64],
    pub(in crate::spec) rate: Option<f64>,
}

/// The most control ticks a run may take: a two-section tick (the law, then 8 substeps of
/// four RK4 stages, each with the arm's `J`) costs about 0.17 ms (`synth compare
/// specs/two_section_line.toml`, release: 0.62 s for three laws of 1,200 ticks), so a run
/// of this many takes about 3 minutes.
pub const MAX_TICKS: f64 = 1e6;

/// `raw` checked against the arm (`None`: the defaults).
pub(in crate::spec) fn simulation(
    raw: Option<&RawArmSimulation>,
    cx: &Context,
    p: &mut Problems,
) -> ArmSimulation {
    let default = RawArmSimulation::default();
    let given = raw.is_some();
    let raw = raw.unwrap_or(&default);
    let (task, tendons) = (cx.arm.state_dim(), cx.arm.tendons());
    p.positive("simulation.duration", raw.duration);
    match cx.rate {
        None if given => p.add(
            "simulation",
            "an arm's run is sampled at the control rate: set synthesis.sample_rate_hz",
        ),
        Some(hz) if raw.duration * hz > MAX_TICKS => p.add(
            "simulation.duration",
            format!(
                "expected at most {MAX_TICKS:.0} control ticks, found {} s at {hz} Hz ({:.0} ticks)",
                Num(raw.duration),
                raw.duration * hz
            ),
        ),
        _ => {}
    }
    let initial = raw.initial.clone().unwrap_or_else(|| cx.initial.to_vec());
    if sized("simulation.initial", &initial, task, p) && raw.initial.is_some() {
        check_start(cx, &initial, p);
    }
    let model_error = raw.model_error.as_ref().and_then(|d| {
        let square = d.len() == task && d.iter().all(|r| r.len() == task);
        if !square {
            p.add(
                "simulation.model_error",
                format!("expected a {task} x {task} matrix (an error of J in the law's {task} rates, as synthesis.model_error_vertices), found {} rows", d.len()),
            );
            return None;
        }
        finite("simulation.model_error", d.iter().flatten(), p);
        Some(Matrix::from_fn(task, task, |i, k| d[i][k]))
    });
    let jacobian_gain = raw
        .jacobian_gain
        .clone()
        .unwrap_or_else(|| vec![DEFAULT_JACOBIAN_GAIN; task]);
    if sized("simulation.jacobian_gain", &jacobian_gain, task, p) {
        for (i, k) in jacobian_gain.iter().enumerate() {
            if !(*k >= 0.0 && k.is_finite()) {
                p.add(
                    format!("simulation.jacobian_gain[{i}]"),
                    format!("expected a non-negative gain, found {}", Num(*k)),
                );
            }
        }
    }
    let imperfections = imperfections(raw, (task, tendons), p);
    ArmSimulation {
        duration: raw.duration,
        initial,
        model_error,
        jacobian_gain,
        imperfections,
        dynamics: crate::spec::validate::dynamics(raw.dynamics.as_ref(), "simulation.dynamics", p),
    }
}

/// The imperfections of `raw`, sized for `task` coordinates and `tendons` tendons.
fn imperfections(
    raw: &RawArmSimulation,
    (task, tendons): (usize, usize),
    p: &mut Problems,
) -> ArmImperfections {
    let (s, a) = (&raw.sensor, &raw.actuator);
    let noise = s.noise.clone().unwrap_or_else(|| vec![0.0; task]);
    let noise_ok = sized("simulation.sensor.noise", &noise, task, p);
    let speed_ok = a.max_speed.as_ref().is_none_or(|m| {
        let ok = m.len() == tendons;
        if !ok {
            p.add(
                "simulation.actuator.max_speed",
                format!(
                    "expected {tendons} values (one per tendon, sections in order), found {}",
                    m.len()
                ),
            );
        }
        ok
    });
    let i = ArmImperfections {
        noise,
        latency: s.latency,
        backlash: a.backlash,
        max_speed: a.max_speed.clone(),
        start_delay: a.start_delay,
        seed: raw.seed,
    };
    if noise_ok && speed_ok {
        for (field, message) in imperfection_problems(&i, raw.duration) {
            p.add(format!("simulation.{field}"), message);
        }
    }
    i
}

/// Whether `v` has `n` entries; a problem at `field` if not.
fn sized(field: &str, v: &[f64], n: usize, p: &mut Problems) -> bool {
    let ok = v.len() == n;
    if !ok {
        p.add(
            field,
            format!("expected {n} values (3 per section), found {}", v.len()),
        );
    }
    ok
}

/// A problem at `field` for the first non-finite entry.
fn finite<'a>(field: &str, mut v: impl Iterator<Item = &'a f64>, p: &mut Problems) {
    if let Some(x) = v.find(|x| !x.is_finite()) {
        p.add(field, format!("expected finite numbers, found {}", Num(*x)));
    }
}

/// The start: every section's end reached by an arc and inside its box (in the frame of its
/// base).
fn check_start(cx: &Context, eta: &[f64], p: &mut Problems) {
    finite("simulation.initial", eta.iter(), p);
    let ends = cx.arm.local_ends(eta);
    let inside = ends
        .as_ref()
        .is_some_and(|ends| ends.iter().zip(cx.boxes).all(|(end, w)| w.contains(end)));
    if !inside {
        p.add(
            "simulation.initial",
            format!("expected every section's end inside its box (section[s].workspace, in the frame of its base), found {eta:?}"),
        );
    }
}
