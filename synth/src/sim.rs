//! Closed-loop simulation of the nonlinear robot with model error (Section IV).
//!
//! State: tip position `eta`, tendon lengths `u`, reference `eta_r`, and the running
//! integrals of the indices. Plant `eta' = (J(u) + dJ(t)) u'` with `u' ` from the
//! controller and `u` integrated from `u(0) = g^-1(h^-1(eta(0)))`; reference
//! `eta_r' = A_r eta_r + B_r r(t)` (docs/conventions.md, "Simulation set-up"). With the
//! arm's dynamics ([`crate::dynamics`]) that `eta` is the commanded pose, and the measured
//! tip follows it through the bending mode; the tendons follow the command through the
//! actuator lag. The controller
//! runs continuously, as in the paper, or at a rate with zero-order hold between ticks, as
//! firmware would. Integration: [`crate::ode`], `ode23`'s method and control.

use std::fmt;

use crate::controller::{AntiWindup, FuzzyController, JacobianController};
use crate::diag::InputError;
use crate::dynamics::ArmDynamics;
use crate::gains::GainsFile;
use crate::kinematics::Manipulator;
use crate::mat3::{self, Mat3, Vec3};
use crate::ode::{self, Settings};
use crate::spec::{ModelError, Reference, Spec, Workspace};

pub mod arm;
mod real_loop;
pub mod thinned;

pub use real_loop::{Gaussian, History, Imperfections, Play};

/// What a controller sees at one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Time (s).
    pub t: f64,
    /// Tip position.
    pub eta: Vec3,
    /// Tendon lengths.
    pub u: Vec3,
    /// Reference.
    pub eta_r: Vec3,
    /// Reference rate `A_r eta_r + B_r r(t)`.
    pub eta_r_dot: Vec3,
}

/// A kinematic controller: tendon speeds from a measurement.
pub trait Controller {
    /// A short name for tables and plots.
    fn name(&self) -> String;
    /// Tendon speeds `u'`, or why there are none.
    fn control(&self, m: &Measurement) -> Result<Vec3, ControlFault>;
    /// Whether the controller has a state of its own (integral action): it then runs
    /// sampled only, one [`Controller::tick`] per period.
    fn stateful(&self) -> bool {
        false
    }
    /// One tick of `period` s with the controller's state `z`, which the run owns (zero at
    /// its start): the command, with `z` advanced. A stateless controller's is `control`.
    fn tick(&self, m: &Measurement, z: &mut Vec3, period: f64) -> Result<Vec3, ControlFault> {
        let _ = (z, period);
        self.control(m)
    }
}

/// Why a controller gave no command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControlFault {
    /// The model `J(u)` a Jacobian controller inverts is singular at these tendon lengths.
    SingularJacobian(Vec3),
    /// A controller from outside the library (a Python function, say) gave no command;
    /// it keeps its own account of why.
    External,
}

impl fmt::Display for ControlFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControlFault::SingularJacobian(u) => write!(f, "J(u) is singular at u = {u:?}"),
            ControlFault::External => f.write_str("the external controller gave no command"),
        }
    }
}

impl std::error::Error for ControlFault {}

/// Why a run stopped at a step.
#[derive(Debug, Clone, PartialEq)]
pub enum StepFault {
    /// A tendon length reached zero or below.
    Tendon(Vec3),
    /// The controller gave no command.
    Control(ControlFault),
    /// The sample sink failed (a CSV write, say).
    Sink(String),
}

impl fmt::Display for StepFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepFault::Tendon(u) => write!(
                f,
                "a tendon length became non-positive: u = [{:.4e}, {:.4e}, {:.4e}] m",
                u[0], u[1], u[2]
            ),
            StepFault::Control(c) => c.fmt(f),
            StepFault::Sink(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for StepFault {}

impl From<ControlFault> for StepFault {
    fn from(c: ControlFault) -> Self {
        StepFault::Control(c)
    }
}

/// The fuzzy controller of eq. (29), from a gains file.
pub struct Fuzzy {
    /// Its name.
    pub name: String,
    /// The gains on the spec's rule base.
    pub controller: FuzzyController,
    /// The gains file they came from.
    pub gains: GainsFile,
    /// The tendon-speed limit the command is clamped to (the spec's
    /// `synthesis.max_tendon_speed`, as the generated module has it; with integral action
    /// with anti-windup).
    pub limit: Option<Vec3>,
    /// Integral designs: the anti-windup rule (conditional integration by default).
    pub anti_windup: AntiWindup,
    /// Integral designs: the workspace outside which the generated module reports a fault
    /// (zero speeds, the integrator holding), as this controller does.
    pub workspace: Workspace,
    /// The reference model, whose input `r(t)` a design with feedforward reads at each
    /// measurement's time, as firmware reads its schedule.
    pub reference: crate::spec::Reference,
}

impl Fuzzy {
    /// The fuzzy controller of the gains file at `path`, checked against `spec`
    /// ([`GainsFile::load_for`]: name, hash, rules, operating points).
    pub fn load(spec: &Spec, path: &std::path::Path, name: String) -> Result<Self, InputError> {
        Ok(Fuzzy::new(spec, GainsFile::load_for(path, spec)?, name))
    }

    /// The fuzzy controller of `gains` (already checked against `spec`) on the spec's rule
    /// base, clamped to the spec's tendon-speed limit (with integral action, with
    /// conditional integration).
    pub fn new(spec: &Spec, gains: GainsFile, name: String) -> Self {
        Fuzzy {
            name,
            controller: FuzzyController::new(spec.model.rules.clone(), &gains),
            gains,
            limit: spec.synthesis.max_tendon_speed,
            anti_windup: AntiWindup::Conditional,
            workspace: spec.workspace,
            reference: spec.reference.clone(),
        }
    }
}

impl Controller for Fuzzy {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn control(&self, m: &Measurement) -> Result<Vec3, ControlFault> {
        // The clamp the generated module applies.
        let u = self
            .controller
            .control(&m.eta, &m.eta_r, self.reference.r_at(m.t));
        Ok(crate::controller::clamp(u, self.limit.as_ref()))
    }
    fn stateful(&self) -> bool {
        self.controller.integral()
    }
    fn tick(&self, m: &Measurement, z: &mut Vec3, period: f64) -> Result<Vec3, ControlFault> {
        if !self.controller.integral() {
            return self.control(m);
        }
        if !self.workspace.contains(&m.eta) {
            // The module's fault outside its workspace: zero speeds, z unchanged.
            return Ok([0.0; 3]);
        }
        Ok(self.controller.tick(
            (&m.eta, &m.eta_r, self.reference.r_at(m.t)),
            z,
            period,
            self.limit.as_ref(),
            self.anti_windup,
        ))
    }
}

/// The Jacobian controllers: closed loop `u' = J(u)^-1 (eta_r' + K (eta_r - eta))`, open
/// loop with `K = 0`. They use the model `J(u)`, without `dJ`.
pub struct Jacobian {
    /// Its name.
    pub name: String,
    /// The controller.
    pub controller: JacobianController,
}

impl Jacobian {
    /// The closed-loop controller with the spec's `K`.
    pub fn closed(spec: &Spec) -> Self {
        Jacobian {
            name: "Jacobian closed loop".into(),
            controller: JacobianController {
                manipulator: spec.manipulator.clone(),
                k: spec.simulation.jacobian_gain,
            },
        }
    }

    /// The open-loop controller.
    pub fn open(spec: &Spec) -> Self {
        Jacobian {
            name: "Jacobian open loop".into(),
            controller: JacobianController {
                manipulator: spec.manipulator.clone(),
                k: [0.0; 3],
            },
        }
    }
}

impl Controller for Jacobian {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn control(&self, m: &Measurement) -> Result<Vec3, ControlFault> {
        self.controller
            .control(&m.u, &m.eta, &m.eta_r, &m.eta_r_dot)
            .ok_or(ControlFault::SingularJacobian(m.u))
    }
}

/// How the controller runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Timing {
    /// Evaluated at every right-hand-side evaluation, as in the paper's simulations.
    Continuous,
    /// At `rate` Hz, held between ticks (zero-order hold), as firmware runs it.
    Sampled {
        /// Ticks per second (> 0).
        rate: f64,
    },
}

/// A simulation set-up.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    /// The manipulator.
    pub manipulator: Manipulator,
    /// The workspace (leaving it is flagged).
    pub workspace: Workspace,
    /// The reference model.
    pub reference: Reference,
    /// Model error of the plant.
    pub model_error: ModelError,
    /// Plant start `eta(0)`.
    pub initial: Vec3,
    /// Final time `t_f`.
    pub duration: f64,
    /// Integrator settings.
    pub ode: Settings,
    /// Controller timing.
    pub timing: Timing,
    /// Record the trajectory (every accepted step) for plots and CSV.
    pub record: bool,
    /// The real loop's imperfections (sampled runs only; none by default).
    pub imperfections: Imperfections,
    /// The arm's own dynamics: a bending mode between the commanded pose and the measured
    /// tip, an actuator lag (none: the paper's kinematic plant).
    pub dynamics: ArmDynamics,
}

impl Setup {
    /// The spec's `[simulation]` set-up, continuous, with the trajectory not recorded.
    pub fn from_spec(spec: &Spec) -> Self {
        let s = &spec.simulation;
        Setup {
            manipulator: spec.manipulator.clone(),
            workspace: spec.workspace,
            reference: spec.reference.clone(),
            model_error: s.model_error,
            initial: s.initial,
            duration: s.duration,
            ode: Settings {
                dense: DENSE,
                ..Settings::ode23(s.rtol, s.atol, s.duration)
            },
            timing: Timing::Continuous,
            record: false,
            imperfections: s.imperfections,
            dynamics: spec.dynamics,
        }
    }
}

/// One recorded point of the trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time.
    pub t: f64,
    /// Tip.
    pub eta: Vec3,
    /// Reference.
    pub eta_r: Vec3,
    /// Tendon lengths.
    pub u: Vec3,
    /// Tendon speeds in force.
    pub u_dot: Vec3,
}

/// The indices of Section IV and the checks around them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Indices {
    /// `int_0^tf |e|_1 dt`.
    pub iae: f64,
    /// `int_0^tf t |e|_1 dt`.
    pub itae: f64,
    /// `int_0^tf |u'|_1 dt`.
    pub iav: f64,
    /// `|e(t_f)|_2`: for a reference that comes to rest, the targeting precision of
    /// Table III.
    pub final_error: f64,
    /// Largest `|e|_2` at the accepted steps.
    pub max_error: f64,
    /// Largest `|u'_k|` at the accepted steps (m/s).
    pub max_tendon_speed: f64,
    /// Shortest tendon length seen (m).
    pub min_tendon_length: f64,
}

/// A flagged event of a run that went on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flags {
    /// First time the tip left the workspace box, if it did.
    pub left_workspace_at: Option<f64>,
}

/// What one run gave.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The controller's name.
    pub controller: String,
    /// Indices over `[0, t_f]` (over `[0, t_stop]` if the run stopped).
    pub indices: Indices,
    /// Flags.
    pub flags: Flags,
    /// Why the run stopped before `t_f`, if it did.
    pub stopped: Option<String>,
    /// The time reached.
    pub t_end: f64,
    /// Integrator counters.
    pub stats: ode::Stats,
    /// The trajectory, when recorded.
    pub trajectory: Vec<Sample>,
}

/// Why a run is refused before it starts.
#[derive(Debug, Clone, PartialEq)]
pub enum RunRefused {
    /// The controller rate is not a positive finite number (Hz).
    Rate(f64),
    /// The run would take more than [`MAX_TICKS`] controller ticks.
    TooManyTicks {
        /// Seconds.
        duration: f64,
        /// Hz.
        rate: f64,
        /// `ceil(duration * rate)`.
        ticks: f64,
    },
    /// Imperfections asked for a continuous run (they need a controller rate).
    ContinuousImperfections,
    /// A controller with integral action asked for a continuous run (its integrator
    /// ticks at a rate).
    ContinuousIntegral,
    /// The rate is so low that the controller never ticks after its start.
    NoTick {
        /// Seconds.
        duration: f64,
        /// Hz.
        rate: f64,
    },
    /// The duration is not a positive finite number (s).
    Duration(f64),
    /// No constant-curvature arc reaches the plant's initial tip position.
    Unreachable(Vec3),
}

impl fmt::Display for RunRefused {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use crate::diag::Num;
        match *self {
            RunRefused::Rate(r) => write!(f, "expected a controller rate > 0 Hz, found {}", Num(r)),
            RunRefused::TooManyTicks {
                duration,
                rate,
                ticks,
            } => write!(
                f,
                "a run of {} s at {} Hz takes {} controller ticks, more than the limit of {} (lower the rate or shorten simulation.duration)",
                Num(duration),
                Num(rate),
                Num(ticks),
                Num(MAX_TICKS)
            ),
            RunRefused::NoTick { duration, rate } => write!(
                f,
                "a run of {} s at {} Hz never ticks after its start: expected a rate of at least 1 / duration = {} Hz",
                Num(duration),
                Num(rate),
                Num(1.0 / duration)
            ),
            RunRefused::Duration(d) => write!(f, "expected a duration > 0 s, found {}", Num(d)),
            RunRefused::ContinuousImperfections => f.write_str(
                "sensor and actuator imperfections need a sampled-data run: give a controller rate (--rate, or synthesis.sample_rate_hz)",
            ),
            RunRefused::ContinuousIntegral => f.write_str(
                "a controller with integral action runs sampled, as firmware runs it: give a controller rate (--rate, or synthesis.sample_rate_hz)",
            ),
            RunRefused::Unreachable(eta) => {
                write!(f, "no arc reaches the initial tip position {eta:?}")
            }
        }
    }
}

impl std::error::Error for RunRefused {}

/// The integrated state: named slices of one array. Without dynamics the tip is the
/// commanded pose and the last three parts stay at their initial values (zero rates, which
/// leave the integrator's max-norm error control, and so the run, unchanged).
mod state {
    /// The pose `eta_c` of the tendon lengths (3): the tip itself on the kinematic plant.
    pub const ETA: usize = 0;
    /// Tendon lengths `u` (3).
    pub const U: usize = 3;
    /// Reference `eta_r` (3).
    pub const ETA_R: usize = 6;
    /// The running integral of `|e|_1` (IAE).
    pub const IAE: usize = 9;
    /// The running integral of `t |e|_1` (ITAE).
    pub const ITAE: usize = 10;
    /// The running integral of `|u'|_1` (IAV).
    pub const IAV: usize = 11;
    /// With a bending mode: the measured tip `eta` (3), eq. (D1).
    pub const TIP: usize = 12;
    /// With a bending mode: its rate `eta'` (3).
    pub const TIP_RATE: usize = 15;
    /// With an actuator lag: the tendon speeds `v` (3), eq. (D2).
    pub const SPEED: usize = 18;
    /// Its length.
    pub const LEN: usize = 21;
}
/// The integrated state.
type State = [f64; state::LEN];

/// Writes `v` into the 3-slice of `y` at `k`.
fn set_part(y: &mut State, k: usize, v: &Vec3) {
    y[k..k + 3].copy_from_slice(v);
}

/// Points observed inside every accepted step (cubic Hermite): the maxima of a run and the
/// recorded trajectory see the path between the integrator's steps too.
pub const DENSE: usize = 4;

fn l1(v: &Vec3) -> f64 {
    v.iter().map(|x| x.abs()).sum()
}

fn norm2(v: &Vec3) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn part(y: &State, k: usize) -> Vec3 {
    [y[k], y[k + 1], y[k + 2]]
}

fn reference_rate(r: &Reference, t: f64, eta_r: &Vec3) -> Vec3 {
    let a = mat3::mul_vec(&r.a_r, eta_r);
    let input = r.r_at(t);
    [0, 1, 2].map(|i| a[i] + r.b_r[i].iter().zip(input).map(|(b, v)| b * v).sum::<f64>())
}

/// Largest number of controller ticks a sampled-data run may take (`duration * rate`);
/// a run that needs more is refused before it starts.
pub const MAX_TICKS: f64 = 1e7;

/// Most trajectory samples a run keeps for plots and `tick_ns` (the CSV stream gets every
/// sample): past it every other sample is dropped and the stride doubles, so memory stays
/// bounded however long the run.
pub const MAX_RECORDED: usize = 1 << 16;

/// A consumer of a run's samples; an error stops the run.
pub type SampleSink<'a> = dyn FnMut(&Sample) -> Result<(), String> + 'a;

/// Where the observed samples of a run go besides the indices.
pub struct Observers<'a> {
    /// Called after every accepted step with the time reached (for a progress line).
    pub progress: &'a mut dyn FnMut(f64),
    /// Called with every observed sample, in time order (for a streamed CSV); an error stops
    /// the run.
    pub sink: Option<&'a mut SampleSink<'a>>,
}

/// Runs `controller` on the plant of `setup`.
pub fn simulate(setup: &Setup, controller: &dyn Controller) -> Result<Outcome, RunRefused> {
    simulate_with(
        setup,
        controller,
        Observers {
            progress: &mut |_| {},
            sink: None,
        },
    )
}

/// The number of controller ticks of a sampled-data run, refused when it exceeds
/// [`MAX_TICKS`] or is below one.
pub fn ticks(duration: f64, rate: f64) -> Result<usize, RunRefused> {
    if !(rate.is_finite() && rate > 0.0) {
        return Err(RunRefused::Rate(rate));
    }
    let n = (duration * rate).ceil();
    if n.is_nan() || n > MAX_TICKS {
        return Err(RunRefused::TooManyTicks {
            duration,
            rate,
            ticks: n,
        });
    }
    if duration * rate < 1.0 {
        return Err(RunRefused::NoTick { duration, rate });
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    Ok(n as usize)
}

/// [`simulate`], with observers of the run's progress and samples.
pub fn simulate_with(
    setup: &Setup,
    controller: &dyn Controller,
    observers: Observers<'_>,
) -> Result<Outcome, RunRefused> {
    if !(setup.duration.is_finite() && setup.duration > 0.0) {
        return Err(RunRefused::Duration(setup.duration));
    }
    let tick_count = match setup.timing {
        Timing::Sampled { rate } => Some((ticks(setup.duration, rate)?, rate)),
        Timing::Continuous if !setup.imperfections.is_none() => {
            return Err(RunRefused::ContinuousImperfections);
        }
        Timing::Continuous if controller.stateful() => {
            return Err(RunRefused::ContinuousIntegral);
        }
        Timing::Continuous => None,
    };
    let plant = Plant { setup, controller };
    let y0 = plant.initial_state()?;
    let mut rec = Recorder::new(setup, observers, y0);
    // Segment k is [t_k, t_k+1]: the whole run, or one controller tick (the command held).
    let segments = tick_count.map_or(1, |(n, _)| n);
    let segment = |k: usize| match tick_count {
        Some((_, rate)) => (
            (k as f64 / rate).min(setup.duration),
            ((k + 1) as f64 / rate).min(setup.duration),
        ),
        None => (0.0, setup.duration),
    };
    let breaks = setup.reference.switching_times();
    let mut stats = ode::Stats::default();
    let mut stopped = None;
    let mut y = y0;
    let period = tick_count.map_or(0.0, |(_, rate)| 1.0 / rate);
    let mut real = RealLoop::new(&setup.imperfections, period);
    'ticks: for k in 0..segments {
        let (t0, t1) = segment(k);
        if t1 <= t0 {
            continue;
        }
        // The pieces of the segment with the tendon speeds and the motor command in force.
        let pieces = match setup.timing {
            Timing::Continuous => vec![(t0, t1, None)],
            Timing::Sampled { .. } => match real.command(controller, &plant.measure(t0, &y)) {
                Ok(c) => real.pieces(t0, t1, &c),
                Err(reason) => {
                    stopped = Some(format!("stopped at t = {t0:.6} s: {reason}"));
                    break;
                }
            },
        };
        for (a, b, held) in pieces {
            // `stats` counts the whole run, and the integrator compares that count with
            // the budget: the budget is the run's, not lowered by what earlier ticks spent.
            let settings = Settings {
                max_step: setup.ode.max_step.min(b - a),
                ..setup.ode
            };
            let result = ode::integrate_counted(
                |t, y| plant.rhs(t, y, held),
                a,
                y,
                b,
                &breaks,
                &settings,
                |t, y| {
                    let ud = plant.command(t, y, held)?;
                    rec.observe(&plant.measure(t, y), y, ud.motor)
                },
                &mut stats,
            );
            match result {
                Ok(yn) => y = yn,
                Err(e) => {
                    stopped = Some(e.to_string());
                    break 'ticks;
                }
            }
        }
        real.finish_tick(t1 - t0);
    }
    Ok(rec.outcome(controller.name(), stopped, stats))
}

/// The speeds in force over a piece of a tick: the tendons' (after the play) and the
/// motors' (the command).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Held {
    tendon: Vec3,
    motor: Vec3,
}

/// The state of the real loop between ticks: the noise generator, the plays, the
/// measured history and the command in force.
struct RealLoop<'a> {
    imp: &'a Imperfections,
    noise: Gaussian,
    play: Play,
    history: History,
    command: Vec3,
    /// The controller's own state (the integrator of a PI law), and its tick period.
    z: Vec3,
    period: f64,
}

impl<'a> RealLoop<'a> {
    fn new(imp: &'a Imperfections, period: f64) -> Self {
        RealLoop {
            imp,
            noise: Gaussian::new(imp.seed),
            play: Play::new(imp.backlash, 3),
            history: History::default(),
            command: [0.0; 3],
            z: [0.0; 3],
            period,
        }
    }

    /// The tick's command for the true state `m`: what the controller sees (the motor
    /// positions `u + gap`, `eta` delayed and noisy), zero before the start-up delay,
    /// clamped to the motors' speed.
    fn command(
        &mut self,
        controller: &dyn Controller,
        m: &Measurement,
    ) -> Result<Vec3, ControlFault> {
        let imp = self.imp;
        let mut seen = *m;
        if imp.backlash != 0.0 {
            seen.u = [0, 1, 2].map(|i| m.u[i] + self.play.gap[i]);
        }
        if imp.latency != 0.0 {
            self.history.push(m.t, &m.eta);
            let past = self.history.at(m.t - imp.latency);
            seen.eta = [past[0], past[1], past[2]];
            self.history.forget_before(m.t - imp.latency);
        }
        for (v, sigma) in seen.eta.iter_mut().zip(imp.noise) {
            if sigma != 0.0 {
                *v += sigma * self.noise.sample();
            }
        }
        // Before the start-up delay the controller does not run (nor does its integrator).
        let mut c = if m.t < imp.start_delay {
            [0.0; 3]
        } else {
            controller.tick(&seen, &mut self.z, self.period)?
        };
        if let Some(limit) = imp.max_speed {
            c = [0, 1, 2].map(|i| c[i].clamp(-limit[i], limit[i]));
        }
        self.command = c;
        Ok(c)
    }

    /// The tick `[t0, t1]` cut where a tendon takes up its play.
    fn pieces(&self, t0: f64, t1: f64, c: &Vec3) -> Vec<(f64, f64, Option<Held>)> {
        let held = |tendon| Some(Held { tendon, motor: *c });
        if self.imp.backlash == 0.0 {
            return vec![(t0, t1, held(*c))];
        }
        self.play
            .pieces(c, t1 - t0)
            .into_iter()
            .map(|(a, b, v)| {
                let tendon = [v[0], v[1], v[2]];
                (t0 + a, if b == t1 - t0 { t1 } else { t0 + b }, held(tendon))
            })
            .collect()
    }

    fn finish_tick(&mut self, dt: f64) {
        if self.imp.backlash != 0.0 {
            self.play.advance(&self.command, dt);
        }
    }
}

/// The closed loop's right-hand side: the plant `eta' = (J(u) + dJ(t)) u'`, the tendon
/// lengths, the reference, and the integrands of the indices.
struct Plant<'a> {
    setup: &'a Setup,
    controller: &'a dyn Controller,
}

impl Plant<'_> {
    /// The state at `t = 0`: `u(0) = g^-1(h^-1(eta(0)))`, integrals 0.
    fn initial_state(&self) -> Result<State, RunRefused> {
        let s = self.setup;
        let u0 = s
            .manipulator
            .tendon_lengths(&s.initial)
            .ok_or(RunRefused::Unreachable(s.initial))?;
        let mut y0 = [0.0; state::LEN];
        set_part(&mut y0, state::ETA, &s.initial);
        // The arm at rest at t = 0: the tip at the pose, nothing moving.
        set_part(&mut y0, state::TIP, &s.initial);
        set_part(&mut y0, state::U, &u0);
        set_part(&mut y0, state::ETA_R, &s.reference.initial);
        Ok(y0)
    }

    /// What the controller sees in state `y` at `t`.
    fn measure(&self, t: f64, y: &State) -> Measurement {
        let eta_r = part(y, state::ETA_R);
        Measurement {
            t,
            eta: tip(&self.setup.dynamics, y),
            u: part(y, state::U),
            eta_r,
            eta_r_dot: reference_rate(&self.setup.reference, t, &eta_r),
        }
    }

    /// The speeds in force: the held ones of a tick, or the controller's now.
    fn command(&self, t: f64, y: &State, held: Option<Held>) -> Result<Held, StepFault> {
        match held {
            Some(h) => Ok(h),
            None => {
                let u = self.controller.control(&self.measure(t, y))?;
                Ok(Held {
                    tendon: u,
                    motor: u,
                })
            }
        }
    }

    /// `y'`; an error where a tendon length is not positive or the controller fails.
    fn rhs(&self, t: f64, y: &State, held: Option<Held>) -> Result<State, StepFault> {
        let m = self.measure(t, y);
        if m.u.iter().any(|l| *l <= 0.0) {
            return Err(StepFault::Tendon(m.u));
        }
        let Held { tendon, motor } = self.command(t, y, held)?;
        let s = self.setup;
        let dynamics = &s.dynamics;
        let j: Mat3 = mat3::add_scaled(&s.manipulator.jacobian_u(&m.u), 1.0, &s.model_error.at(t));
        let e = error(&m);
        let mut d = [0.0; state::LEN];
        // The tendons move at the command, or at the lagging speed v of eq. (D2).
        let v = if dynamics.actuator_lag > 0.0 {
            part(y, state::SPEED)
        } else {
            tendon
        };
        set_part(&mut d, state::SPEED, &dynamics.speed_rate(&tendon, &v));
        set_part(&mut d, state::ETA, &mat3::mul_vec(&j, &v));
        set_part(&mut d, state::U, &v);
        if let Some(mode) = &dynamics.mode {
            let rate = part(y, state::TIP_RATE);
            set_part(&mut d, state::TIP, &rate);
            let accel = mode.acceleration(&part(y, state::ETA), &m.eta, &rate);
            set_part(&mut d, state::TIP_RATE, &accel);
        }
        set_part(&mut d, state::ETA_R, &m.eta_r_dot);
        d[state::IAE] = l1(&e);
        d[state::ITAE] = t * l1(&e);
        // The control effort is the command's, what the motors are asked for.
        d[state::IAV] = l1(&motor);
        Ok(d)
    }
}

/// The measured tip: the mode's `eta` (eq. D1), or the pose itself without a mode.
fn tip(dynamics: &ArmDynamics, y: &State) -> Vec3 {
    if dynamics.mode.is_some() {
        part(y, state::TIP)
    } else {
        part(y, state::ETA)
    }
}

/// The tracking error `e = eta - eta_r`.
fn error(m: &Measurement) -> Vec3 {
    [0, 1, 2].map(|i| m.eta[i] - m.eta_r[i])
}

/// Watches the accepted steps (and the dense points inside them): the maxima, the flags,
/// the bounded trajectory, the sample sink and the progress line.
struct Recorder<'a, 'o> {
    setup: &'a Setup,
    observers: Observers<'o>,
    indices: Indices,
    flags: Flags,
    trajectory: thinned::Thinned<Sample>,
    /// The last observed time and state.
    last: (f64, State),
}

impl<'a, 'o> Recorder<'a, 'o> {
    fn new(setup: &'a Setup, observers: Observers<'o>, y0: State) -> Self {
        Recorder {
            setup,
            observers,
            indices: Indices {
                iae: 0.0,
                itae: 0.0,
                iav: 0.0,
                final_error: f64::NAN,
                max_error: 0.0,
                max_tendon_speed: 0.0,
                min_tendon_length: f64::INFINITY,
            },
            flags: Flags {
                left_workspace_at: None,
            },
            trajectory: thinned::Thinned::new(MAX_RECORDED),
            last: (0.0, y0),
        }
    }

    fn observe(&mut self, m: &Measurement, y: &State, ud: Vec3) -> Result<(), StepFault> {
        let i = &mut self.indices;
        i.max_error = i.max_error.max(norm2(&error(m)));
        i.max_tendon_speed = i
            .max_tendon_speed
            .max(ud.iter().fold(0.0, |a, v| a.max(v.abs())));
        i.min_tendon_length = i
            .min_tendon_length
            .min(m.u.iter().copied().fold(f64::INFINITY, f64::min));
        if self.flags.left_workspace_at.is_none() && !self.setup.workspace.contains(&m.eta) {
            self.flags.left_workspace_at = Some(m.t);
        }
        let sample = Sample {
            t: m.t,
            eta: m.eta,
            eta_r: m.eta_r,
            u: m.u,
            u_dot: ud,
        };
        if let Some(sink) = self.observers.sink.as_mut() {
            sink(&sample).map_err(StepFault::Sink)?;
        }
        if self.setup.record {
            self.trajectory.offer(sample);
        }
        self.last = (m.t, *y);
        (self.observers.progress)(m.t);
        Ok(())
    }

    /// The indices from the integrals of the last state, and the run's outcome.
    fn outcome(self, controller: String, stopped: Option<String>, stats: ode::Stats) -> Outcome {
        let (t_end, y) = self.last;
        let mut indices = self.indices;
        let (eta, eta_r) = (tip(&self.setup.dynamics, &y), part(&y, state::ETA_R));
        let e = [eta[0] - eta_r[0], eta[1] - eta_r[1], eta[2] - eta_r[2]];
        indices.iae = y[state::IAE];
        indices.itae = y[state::ITAE];
        indices.iav = y[state::IAV];
        indices.final_error = norm2(&e);
        Outcome {
            controller,
            indices,
            flags: self.flags,
            stopped,
            t_end,
            stats,
            trajectory: self.trajectory.into_vec(),
        }
    }
}
