//! The closed loop of any arm (several sections, any number of tendons; docs/synthesis.md, "Any arm"): the
//! arm's own kinematics `eta' = (J(eta) + D) u` (`J` of one column per tendon, `D` a model
//! error in tendon space), the controller sampled at the control rate with its command held
//! in between (zero-order hold), every command limited as the generated module limits it,
//! and the reference `eta_r' = A_r eta_r + B_r r(t)`. Three laws: the fuzzy law of a gains
//! file in tendon space, and the paper's two Jacobian baselines, each resolving its `3 S`
//! rates to tendon speeds by the consistent basis `R` (`u = R (J R)^-1 v`).
//!
//! A command outside the range of the routing matrix stretches or slackens tendons without
//! moving the arm: the plant takes `J u = J R R' u`, its consistent part (docs/kinematics.md,
//! "Commands in the range of C"); the run records the largest inconsistent part it saw.
//!
//! The real loop's imperfections act as for one section (docs/simulation.md, "The real
//! loop"): the controller sees `eta(t - L)` plus Gaussian noise, gives nothing before the
//! start-up delay, and each motor clamps its own speed; each tendon's play holds it still
//! until its motor has taken the play up. A tendon held by its play while the others move
//! makes the tendon speeds inconsistent: the arm bends at the least-squares `C^+ u`, which
//! is `J u` (`J = J_b C^+`), and the run records the largest inconsistent share it applied.
//!
//! Plain data in (no spec): the caller builds the [`Task`] from a spec and a gains file.

use super::{Gaussian, History, Play};
use crate::arm::fuzzy::ArmModel;
use crate::dense::{Dense, Matrix};
use crate::dynamics::ArmDynamics;
pub use crate::imperfections::ArmImperfections;
use crate::kinematics::Workspace;

/// Substeps of the classical Runge-Kutta scheme per control period.
pub const SUBSTEPS: usize = 8;

/// What a run simulates.
#[derive(Debug, Clone, Copy)]
pub struct Task<'a> {
    /// The arm and its fuzzy model (the weights of the fuzzy law).
    pub model: &'a ArmModel,
    /// `A_r` (`3 S x 3 S`).
    pub a_r: &'a Matrix,
    /// `B_r` (`3 S x m`).
    pub b_r: &'a Matrix,
    /// `eta_r(0)`.
    pub eta_r0: &'a [f64],
    /// Piecewise-constant `r(t)`: from each time on, the value given.
    pub schedule: &'a [(f64, Vec<f64>)],
    /// The control period (s).
    pub period: f64,
    /// How long (s).
    pub duration: f64,
    /// The tendon-speed limits (m/s), one per tendon: a command past them is scaled down as
    /// a whole, as the module does.
    pub limit: Option<&'a [f64]>,
    /// The plant's model error `D` (`3 S` x tendons), added to `J(eta)`.
    pub model_error: Option<&'a Matrix>,
    /// `eta(0) - eta_r(0)`.
    pub initial_error: &'a [f64],
    /// The real loop's imperfections (none: the plain sampled loop).
    pub imperfections: &'a ArmImperfections,
    /// Each section's box in the frame of its base: a PI law's module gives no command and
    /// holds its integrator when a measured end is outside its box.
    pub boxes: &'a [Workspace],
    /// The arm's own dynamics (docs/dynamics.md): a bending mode between the pose of the
    /// tendon lengths and the measured ends, a lag of the tendon speeds; none: kinematic.
    pub dynamics: ArmDynamics,
}

/// The controller of a run.
#[derive(Debug, Clone, Copy)]
pub enum Law<'a> {
    /// `u = sum_j w_j(eta) (F_j e + G_j eta_r (+ K_j z))`, gains in tendon space (tendons x
    /// `3 S`); with `K_j` the integrator `z += T e` steps once a tick as the module's does
    /// (held while a limited tendon's command would be pushed further past its limit, and
    /// before the start-up delay).
    Fuzzy {
        /// `F_j`.
        f: &'a [Dense],
        /// `G_j`.
        g: &'a [Dense],
        /// `K_j` (empty: a P law).
        k: &'a [Dense],
    },
    /// The paper's closed-loop Jacobian controller: `u = R (J R)^-1 (eta_r' - K e)`, `K`
    /// diagonal.
    ClosedLoopJacobian {
        /// The gains `K` (1/s), one per coordinate of `eta`.
        gain: &'a [f64],
    },
    /// The open-loop Jacobian controller: `u = R (J R)^-1 eta_r'`.
    OpenLoopJacobian,
}

/// What a run measured.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ArmRun {
    /// Control ticks run.
    pub ticks: usize,
    /// `|eta - eta_r|` at the end (m).
    pub final_error: f64,
    /// The largest `|eta - eta_r|` (m).
    pub max_error: f64,
    /// `integral |eta - eta_r| dt` at the ticks (m s).
    pub iae: f64,
    /// The largest tendon speed commanded (m/s).
    pub max_speed: f64,
    /// The largest `|u - R R' u| / max |u|` of the tendon speeds applied (their share the arm
    /// cannot follow; 0 when every applied command is consistent to rounding).
    pub max_inconsistent: f64,
    /// Why the run stopped early: an end where no arc reaches, a singular `J R`.
    pub stopped: Option<String>,
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `r(t)` of the schedule (zero before its first step).
fn input_at(schedule: &[(f64, Vec<f64>)], m: usize, t: f64) -> Vec<f64> {
    schedule
        .iter()
        .rev()
        .find(|(from, _)| *from <= t)
        .map_or_else(|| vec![0.0; m], |(_, r)| r.clone())
}

/// `A_r eta_r + B_r r`.
fn reference_rate(task: &Task, eta_r: &[f64], r: &[f64]) -> Vec<f64> {
    let (a, b) = (task.a_r.apply(eta_r), task.b_r.apply(r));
    a.iter().zip(&b).map(|(x, y)| x + y).collect()
}

/// `x` solving `a x = b` (Gaussian elimination with partial pivoting); `None` where `a` is
/// singular.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &k| a[i][c].abs().total_cmp(&a[k][c].abs()))?;
        if a[p][c] == 0.0 || a[p][c].is_nan() {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        let pivot = a[c].clone();
        for r in c + 1..n {
            let f = a[r][c] / pivot[c];
            for (x, y) in a[r].iter_mut().zip(&pivot).skip(c) {
                *x -= f * y;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The tendon speeds `R (J R)^-1 v` at `eta` (the model's `J`, no model error).
fn jacobian_speeds(model: &ArmModel, eta: &[f64], v: &[f64]) -> Option<Vec<f64>> {
    let r = model.arm.consistent_basis();
    let jr = model.arm.jacobian(eta)?.mul(r);
    let rows: Vec<Vec<f64>> = (0..jr.rows())
        .map(|i| (0..jr.cols()).map(|k| jr.at(i, k)).collect())
        .collect();
    Some(r.apply(&solve(rows, v.to_vec())?))
}

/// `sum_j w_j M_j v` (tendon speeds).
fn blend(w: &[f64], m: &[Dense], v: &[f64]) -> Vec<f64> {
    let tendons = m.first().map_or(0, Dense::rows);
    let mut u = vec![0.0; tendons];
    for (wj, mj) in w.iter().zip(m) {
        for (k, uk) in u.iter_mut().enumerate() {
            let row: f64 = (0..v.len()).map(|c| mj.at(k, c) * v[c]).sum();
            *uk += wj * row;
        }
    }
    u
}

/// `a + b`, entry by entry.
fn plus(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + y).collect()
}

/// One tick's command of `law` with the integrator at `z`.
fn command(
    task: &Task,
    law: &Law,
    (eta, eta_r, rate): (&[f64], &[f64], &[f64]),
    z: &[f64],
) -> Option<Vec<f64>> {
    let e: Vec<f64> = eta.iter().zip(eta_r).map(|(a, b)| a - b).collect();
    match law {
        Law::Fuzzy { f, g, k } => {
            let w = task.model.weights(eta)?;
            let u = plus(&blend(&w, f, &e), &blend(&w, g, eta_r));
            Some(if k.is_empty() {
                u
            } else {
                plus(&u, &blend(&w, k, z))
            })
        }
        Law::ClosedLoopJacobian { gain } => {
            let v: Vec<f64> = (rate.iter().zip(&e).zip(*gain))
                .map(|((d, x), k)| d - k * x)
                .collect();
            jacobian_speeds(task.model, eta, &v)
        }
        Law::OpenLoopJacobian => jacobian_speeds(task.model, eta, rate),
    }
}

/// `u` scaled as a whole so that every tendon is within its limit (the module's rule).
fn limited(u: &mut [f64], limit: Option<&[f64]>) {
    let Some(mu) = limit else { return };
    let scale = u
        .iter()
        .zip(mu)
        .filter(|(v, m)| v.abs() > **m)
        .map(|(v, m)| m / v.abs())
        .fold(1.0f64, f64::min);
    u.iter_mut().for_each(|v| *v *= scale);
}

/// Most integration substeps a run may take: [`SUBSTEPS`] for each of the spec's most
/// control ticks (`spec::arm::simulation::MAX_TICKS`), about 3 minutes of a two-section run.
pub const MAX_SUBSTEPS: f64 = 8e6;

/// The plant's state, flat (docs/dynamics.md): the pose `eta_c` of the tendon lengths
/// (`3 S`); with a bending mode, the ends `eta` a tracker measures and their rates (`3 S`
/// each); with an actuator lag, the tendon speeds `v`. Without dynamics the state is the
/// pose alone, which is the ends.
#[derive(Debug, Clone, Copy)]
struct Layout {
    task: usize,
    tendons: usize,
    dynamics: ArmDynamics,
}

impl Layout {
    fn of(task: &Task) -> Self {
        Layout {
            task: task.eta_r0.len(),
            tendons: task.model.arm.tendons(),
            dynamics: task.dynamics,
        }
    }

    /// The state at rest at the pose `eta`: the ends on it, still, the speeds zero.
    fn at_rest(&self, eta: &[f64]) -> Vec<f64> {
        let mut x = eta.to_vec();
        if self.dynamics.mode.is_some() {
            x.extend_from_slice(eta);
            x.extend(std::iter::repeat_n(0.0, self.task));
        }
        if self.dynamics.actuator_lag > 0.0 {
            x.extend(std::iter::repeat_n(0.0, self.tendons));
        }
        x
    }

    /// The pose of the tendon lengths.
    fn pose<'x>(&self, x: &'x [f64]) -> &'x [f64] {
        &x[..self.task]
    }

    /// The ends a tracker measures: behind the pose with a mode, the pose without.
    fn ends<'x>(&self, x: &'x [f64]) -> &'x [f64] {
        if self.dynamics.mode.is_some() {
            &x[self.task..2 * self.task]
        } else {
            self.pose(x)
        }
    }

    /// Substeps of `dt`: [`SUBSTEPS`], or more so that every step is under half the fastest
    /// time constant of the mode (`2 zeta omega` for a heavily damped one) and the lag.
    fn substeps(&self, dt: f64) -> usize {
        let mode = self
            .dynamics
            .mode
            .map_or(0.0, |m| m.omega() * (2.0 * m.damping_ratio).max(1.0));
        let lag = self.dynamics.actuator_lag;
        let fastest = mode.max(if lag > 0.0 { 1.0 / lag } else { 0.0 });
        let needed = (dt * fastest / 0.5).ceil();
        if needed > SUBSTEPS as f64 {
            needed.min(MAX_SUBSTEPS) as usize
        } else {
            SUBSTEPS
        }
    }

    /// `x'` with the motors' speeds `c` held: `eta_c' = (J(eta_c) + D) v` (`v = c` without
    /// a lag), then eq. D1 for the ends and eq. D2 for the speeds.
    fn rate(&self, task: &Task, x: &[f64], c: &[f64]) -> Option<Vec<f64>> {
        let (n, lag) = (self.task, self.dynamics.actuator_lag);
        let speeds = if lag > 0.0 {
            &x[x.len() - self.tendons..]
        } else {
            c
        };
        let pose = self.pose(x);
        let mut d = task.model.arm.jacobian(pose)?.apply(speeds);
        if let Some(e) = task.model_error {
            d.iter_mut().zip(e.apply(speeds)).for_each(|(a, b)| *a += b);
        }
        if let Some(m) = self.dynamics.mode {
            let (ends, rates) = (&x[n..2 * n], &x[2 * n..3 * n]);
            d.extend_from_slice(rates);
            d.extend((0..n).map(|i| m.acceleration_of(pose[i], ends[i], rates[i])));
        }
        if lag > 0.0 {
            d.extend(c.iter().zip(speeds).map(|(c, v)| (c - v) / lag));
        }
        Some(d)
    }
}

/// The state after `dt` with the motors' speeds `c` held (classical Runge-Kutta,
/// [`Layout::substeps`]); `None` where the pose leaves the model.
fn step(task: &Task, layout: &Layout, x: &[f64], c: &[f64], dt: f64) -> Option<Vec<f64>> {
    let rate = |y: &[f64]| layout.rate(task, y, c);
    let steps = layout.substeps(dt);
    let h = dt / steps as f64;
    let along = |a: &[f64], k: &[f64], s: f64| -> Vec<f64> {
        a.iter().zip(k).map(|(x, d)| x + s * d).collect()
    };
    let mut x = x.to_vec();
    for _ in 0..steps {
        let k1 = rate(&x)?;
        let k2 = rate(&along(&x, &k1, h / 2.0))?;
        let k3 = rate(&along(&x, &k2, h / 2.0))?;
        let k4 = rate(&along(&x, &k3, h))?;
        for i in 0..x.len() {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The substeps a run of `task` takes at least (a tick's pieces aside): the work it costs
/// before it starts.
pub fn substeps(task: &Task) -> f64 {
    let ticks = (task.duration / task.period).round();
    ticks * Layout::of(task).substeps(task.period) as f64
}

/// Why a run of `task` would take more than [`MAX_SUBSTEPS`] substeps (a fast mode or a
/// short lag over a long run), if it would.
pub fn too_long(task: &Task) -> Option<String> {
    let work = substeps(task);
    (work > MAX_SUBSTEPS).then(|| {
        format!(
            "expected at most {MAX_SUBSTEPS:.0} integration substeps, found {work:.0} (the mode's and the lag's time constants need steps under half of them): shorten simulation.duration or give a slower mode or a longer lag"
        )
    })
}

/// The real loop's state between ticks: the noise generator, the plays and the measured
/// history.
struct RealLoop<'a> {
    imp: &'a ArmImperfections,
    noise: Gaussian,
    play: Play,
    history: History,
}

impl<'a> RealLoop<'a> {
    fn new(imp: &'a ArmImperfections, tendons: usize) -> Self {
        RealLoop {
            imp,
            noise: Gaussian::new(imp.seed),
            play: Play::new(imp.backlash, tendons),
            history: History::default(),
        }
    }

    /// What the controller sees at tick time `t` of the true `eta`: delayed, then noisy.
    fn measured(&mut self, t: f64, eta: &[f64]) -> Vec<f64> {
        let imp = self.imp;
        let mut seen = eta.to_vec();
        if imp.latency != 0.0 {
            self.history.push(t, eta);
            seen = self.history.at(t - imp.latency);
            self.history.forget_before(t - imp.latency);
        }
        for (v, sigma) in seen.iter_mut().zip(&imp.noise) {
            if *sigma != 0.0 {
                *v += sigma * self.noise.sample();
            }
        }
        seen
    }

    /// The motors' speeds for the controller's command `u` at `t`: zero before the start-up
    /// delay, each clamped to its motor's limit.
    fn motors(&self, t: f64, mut u: Vec<f64>) -> Vec<f64> {
        if t < self.imp.start_delay {
            u.iter_mut().for_each(|v| *v = 0.0);
        }
        if let Some(limit) = &self.imp.max_speed {
            u.iter_mut()
                .zip(limit)
                .for_each(|(v, m)| *v = v.clamp(-m, *m));
        }
        u
    }

    /// The tick's pieces `(length, tendon speeds)` for the motor speeds `c` held over
    /// `period`, cut where a tendon takes up its play; the plays then advance.
    fn pieces(&mut self, c: &[f64], period: f64) -> Vec<(f64, Vec<f64>)> {
        if self.imp.backlash == 0.0 {
            return vec![(period, c.to_vec())];
        }
        let pieces = self.play.pieces(c, period);
        self.play.advance(c, period);
        pieces.into_iter().map(|(a, b, v)| (b - a, v)).collect()
    }
}

/// A PI law's integrator, as the module runs it (`State::try_control`).
struct Integrator<'a> {
    /// `K_j` (empty: a P law, nothing to do).
    k: &'a [Dense],
    z: Vec<f64>,
}

impl<'a> Integrator<'a> {
    fn of(law: &Law<'a>, task: usize) -> Self {
        let k = match law {
            Law::Fuzzy { k, .. } => *k,
            _ => &[],
        };
        Integrator {
            k,
            z: vec![0.0; task],
        }
    }

    /// After the command `u` of the measured `eta`: where a measured end is outside its box
    /// the module gives no command (zero speeds) and the integrator holds; otherwise `z +=
    /// T e` unless the step would push a tendon already past its limit further past
    /// (anti-windup), or the start-up delay is running.
    fn tick(&mut self, task: &Task, (eta, eta_r): (&[f64], &[f64]), u: &mut [f64], t: f64) {
        if self.k.is_empty() {
            return;
        }
        let inside = task
            .model
            .arm
            .local_ends(eta)
            .is_some_and(|ends| ends.iter().zip(task.boxes).all(|(end, b)| b.contains(end)));
        if !inside {
            u.iter_mut().for_each(|v| *v = 0.0);
            return;
        }
        let dz: Vec<f64> = eta
            .iter()
            .zip(eta_r)
            .map(|(a, b)| task.period * (a - b))
            .collect();
        let winds = task.limit.is_some_and(|mu| {
            let w = task.model.weights(eta).unwrap_or_default();
            let du = blend(&w, self.k, &dz);
            (u.iter().zip(mu).zip(du))
                .any(|((o, m), d)| (*o > *m && d > 0.0) || (*o < -*m && d < 0.0))
        });
        if !winds && t >= task.imperfections.start_delay {
            self.z.iter_mut().zip(dz).for_each(|(z, d)| *z += d);
        }
    }
}

/// `|u - R R' u| / max |u|` (0 for `u = 0`).
fn inconsistent_share(model: &ArmModel, u: &[f64]) -> f64 {
    let largest = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if largest == 0.0 {
        return 0.0;
    }
    let r = model.arm.consistent_basis();
    let along = r.apply(&r.transpose().apply(u));
    let gap: Vec<f64> = u.iter().zip(&along).map(|(a, b)| a - b).collect();
    norm(&gap) / largest
}

/// `|eta - eta_r|`.
fn distance(eta: &[f64], eta_r: &[f64]) -> f64 {
    norm(
        &eta.iter()
            .zip(eta_r)
            .map(|(a, b)| a - b)
            .collect::<Vec<_>>(),
    )
}

/// One control tick of a run, as `--csv` and `--plot` read it.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSample {
    /// The tick's time (s).
    pub t: f64,
    /// Every section's end (m, base frame; `3 S`), true, not measured (behind the pose of
    /// the tendon lengths with a bending mode).
    pub eta: Vec<f64>,
    /// The reference (`3 S`).
    pub eta_r: Vec<f64>,
    /// The tendon lengths (m; NaN where no arc reaches): those of `eta`, or with a bending
    /// mode of the pose they command.
    pub lengths: Vec<f64>,
    /// The speeds the motors hold over the tick (m/s; limited, clamped, zero before the
    /// start-up delay; a tendon's play may hold it still for part of the tick).
    pub speeds: Vec<f64>,
}

impl ArmSample {
    /// The tick as one row of numbers, in the order of [`columns`].
    pub fn row(&self) -> Vec<f64> {
        std::iter::once(self.t)
            .chain(self.eta.iter().copied())
            .chain(self.eta_r.iter().copied())
            .chain(self.lengths.iter().copied())
            .chain(self.speeds.iter().copied())
            .collect()
    }
}

/// The names of a tick's numbers for an arm of `task` coordinates and `tendons` tendons:
/// `t`, every section's end `x1, y1, z1, ..., zS`, the reference `x1_r, ..., zS_r`, the
/// tendon lengths `u1..un` and the motors' speeds `du1..dun` (`synth simulate --csv`).
pub fn columns(task: usize, tendons: usize) -> Vec<String> {
    let axes = |suffix: &'static str| {
        (0..task).map(move |i| format!("{}{}{suffix}", ["x", "y", "z"][i % 3], i / 3 + 1))
    };
    let tendon = |prefix: &'static str| (1..=tendons).map(move |k| format!("{prefix}{k}"));
    std::iter::once("t".to_string())
        .chain(axes(""))
        .chain(axes("_r"))
        .chain(tendon("u"))
        .chain(tendon("du"))
        .collect()
}

/// A consumer of a run's ticks; its error stops the run.
pub type ArmSink<'a, E> = dyn FnMut(&ArmSample) -> Result<(), E> + 'a;

/// A run and its ticks, evenly thinned.
pub type Recorded = (ArmRun, Vec<ArmSample>);

/// Runs `law` on `task`.
pub fn run(task: &Task, law: &Law) -> ArmRun {
    match run_observed::<std::convert::Infallible>(task, law, None) {
        Ok(run) => run,
        Err(never) => match never {},
    }
}

/// Runs `law` on `task` and keeps its ticks, evenly thinned to at most
/// [`super::MAX_RECORDED`] (for a plot).
pub fn run_recorded(task: &Task, law: &Law) -> Recorded {
    let mut kept = super::thinned::Thinned::new(super::MAX_RECORDED);
    let mut keep = |s: &ArmSample| -> Result<(), std::convert::Infallible> {
        kept.offer(s.clone());
        Ok(())
    };
    match run_observed(task, law, Some(&mut keep)) {
        Ok(run) => (run, kept.into_vec()),
        Err(never) => match never {},
    }
}

/// Runs `law` on `task`, giving `sink` every tick; the sink's error stops the run and is
/// returned.
pub fn run_observed<E>(
    task: &Task,
    law: &Law,
    mut sink: Option<&mut ArmSink<'_, E>>,
) -> Result<ArmRun, E> {
    let m = task.b_r.cols();
    let mut eta_r = task.eta_r0.to_vec();
    let start: Vec<f64> = eta_r
        .iter()
        .zip(task.initial_error)
        .map(|(a, b)| a + b)
        .collect();
    let layout = Layout::of(task);
    let mut x = layout.at_rest(&start);
    let ticks = (task.duration / task.period).round() as usize;
    let mut real = RealLoop::new(task.imperfections, task.model.arm.tendons());
    let mut pi = Integrator::of(law, start.len());
    let mut out = ArmRun {
        ticks: 0,
        final_error: 0.0,
        max_error: 0.0,
        iae: 0.0,
        max_speed: 0.0,
        max_inconsistent: 0.0,
        stopped: None,
    };
    for k in 0..ticks {
        let t = k as f64 * task.period;
        let eta = layout.ends(&x);
        let error = distance(eta, &eta_r);
        out.max_error = out.max_error.max(error);
        out.iae += error * task.period;
        out.final_error = error;
        let r = input_at(task.schedule, m, t);
        let rate = reference_rate(task, &eta_r, &r);
        let seen = real.measured(t, eta);
        let Some(mut u) = command(task, law, (&seen, &eta_r, &rate), &pi.z) else {
            out.stopped = Some(format!(
                "at t = {t} s no command: a measured end no arc reaches, or J R singular"
            ));
            break;
        };
        pi.tick(task, (&seen, &eta_r), &mut u, t);
        limited(&mut u, task.limit);
        let c = real.motors(t, u);
        if let Some(sink) = sink.as_mut() {
            sink(&sample(task, t, (eta, layout.pose(&x), &eta_r), &c))?;
        }
        out.max_speed = c.iter().fold(out.max_speed, |a, v| a.max(v.abs()));
        for (dt, speeds) in real.pieces(&c, task.period) {
            out.max_inconsistent = out
                .max_inconsistent
                .max(inconsistent_share(task.model, &speeds));
            let Some(next) = step(task, &layout, &x, &speeds, dt) else {
                out.stopped = Some(format!("at t = {t} s the arm left the model"));
                break;
            };
            x = next;
        }
        if out.stopped.is_some() {
            break;
        }
        // The reference in the same substeps (forward Euler, exact for A_r = 0; r held).
        let h = task.period / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let d = reference_rate(task, &eta_r, &r);
            eta_r.iter_mut().zip(d).for_each(|(x, v)| *x += h * v);
        }
        out.ticks = k + 1;
    }
    if out.stopped.is_none() {
        out.final_error = distance(layout.ends(&x), &eta_r);
    }
    Ok(out)
}

/// The tick at `t` of the true ends `eta`, the pose of the tendon lengths, the reference
/// and the motors' speeds `c`.
fn sample(
    task: &Task,
    t: f64,
    (eta, pose, eta_r): (&[f64], &[f64], &[f64]),
    c: &[f64],
) -> ArmSample {
    let tendons = task.model.arm.tendons();
    ArmSample {
        t,
        eta: eta.to_vec(),
        eta_r: eta_r.to_vec(),
        lengths: (task.model.arm.tendon_lengths(pose)).unwrap_or_else(|| vec![f64::NAN; tendons]),
        speeds: c.to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_solve_inverts_and_refuses_a_singular_system() {
        let a: Vec<Vec<f64>> = (0..6)
            .map(|i: u8| {
                (0..6)
                    .map(|k: u8| {
                        if i == k {
                            3.0
                        } else {
                            f64::from((i * 7 + k * 3) % 5) * 0.3 - 0.6
                        }
                    })
                    .collect()
            })
            .collect();
        let x = [0.1, -0.2, 0.3, 0.05, -1.0, 2.0];
        let b: Vec<f64> = a
            .iter()
            .map(|row| row.iter().zip(&x).map(|(p, q)| p * q).sum())
            .collect();
        let got = solve(a.clone(), b).unwrap();
        for (g, w) in got.iter().zip(&x) {
            assert!((g - w).abs() <= 1e-12, "{got:?}");
        }
        let mut singular = a;
        singular[5] = singular[4].clone();
        assert!(solve(singular, vec![1.0; 6]).is_none());
    }

    #[test]
    fn the_limit_keeps_the_direction() {
        let mut u = vec![0.6, -0.15, 0.3];
        limited(&mut u, Some(&[0.3, 0.3, 0.3]));
        assert_eq!(u, vec![0.3, -0.075, 0.15]);
        let mut small = vec![0.1, -0.1];
        limited(&mut small, Some(&[0.3, 0.3]));
        assert_eq!(small, vec![0.1, -0.1]);
    }
}
