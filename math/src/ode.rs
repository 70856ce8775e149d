//! An adaptive Bogacki-Shampine 3(2) integrator: the method and the step-size control of
//! MATLAB's `ode23`, which the paper's simulations used (docs/conventions.md), so that its
//! tables can be reproduced with its settings (RelTol 1e-3, AbsTol 1e-6 by default).
//!
//! Differences from `ode23`, both deliberate: the integrator never steps over a
//! breakpoint (a switching time of the reference schedule, or a controller tick in
//! sampled-data mode) but lands on it and restarts there, since the right-hand side jumps;
//! and it reports a failure as an [`OdeError`] instead of a warning.

use std::fmt;

/// Integrator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step; `ode23` uses a tenth of the interval.
    pub max_step: f64,
    /// Take steps of exactly this size, without error control (for convergence tests).
    pub fixed_step: Option<f64>,
    /// Also observe this many points inside every accepted step, by the cubic Hermite
    /// interpolant through both ends and their slopes (for plots and for the maxima of a
    /// run; 0 for none).
    pub dense: usize,
    /// Largest number of steps (accepted and rejected) one call may take: past it the
    /// integration stops with [`OdeError::Budget`] instead of running without end.
    pub max_steps: usize,
}

/// Default step budget of one integration ([`Settings::max_steps`]).
pub const MAX_STEPS: usize = 10_000_000;

impl Settings {
    /// `ode23`'s control with the given tolerances, over an interval of `span` seconds.
    pub fn ode23(rtol: f64, atol: f64, span: f64) -> Self {
        Settings {
            rtol,
            atol,
            max_step: 0.1 * span.abs(),
            fixed_step: None,
            dense: 0,
            max_steps: MAX_STEPS,
        }
    }
}

/// Counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
}

/// Why an integration stopped early.
#[derive(Debug, Clone, PartialEq)]
pub enum OdeError<E> {
    /// The right-hand side (or the observer) failed at time `t`.
    Stopped {
        /// When.
        t: f64,
        /// Why.
        reason: E,
    },
    /// The step size fell below the smallest step at time `t` (a singularity, or a
    /// tolerance that cannot be met).
    StepTooSmall {
        /// When.
        t: f64,
    },
    /// A non-finite state at time `t`.
    NonFinite {
        /// When.
        t: f64,
    },
    /// The step budget ([`Settings::max_steps`]) ran out at time `t`.
    Budget {
        /// When.
        t: f64,
        /// The budget.
        steps: usize,
    },
}

impl<E: fmt::Display> fmt::Display for OdeError<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OdeError::Stopped { t, reason } => write!(f, "stopped at t = {t:.6} s: {reason}"),
            OdeError::StepTooSmall { t } => write!(
                f,
                "the step size fell below the smallest step at t = {t:.6} s (the tolerances cannot be met)"
            ),
            OdeError::NonFinite { t } => write!(f, "the state became non-finite at t = {t:.6} s"),
            OdeError::Budget { t, steps } => write!(
                f,
                "the integrator took its budget of {steps} steps by t = {t:.6} s (loosen simulation.rtol or atol, or shorten simulation.duration)"
            ),
        }
    }
}

impl<E: fmt::Display + fmt::Debug> std::error::Error for OdeError<E> {}

/// `ode23`'s Bogacki-Shampine tableau.
const A: [f64; 3] = [0.5, 0.75, 1.0];
const B: [f64; 3] = [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0];
/// Error weights: third-order minus second-order solution, per stage.
const E: [f64; 4] = [-5.0 / 72.0, 1.0 / 12.0, 1.0 / 9.0, -1.0 / 8.0];

fn axpy<const N: usize>(y: &[f64; N], h: f64, terms: &[(f64, &[f64; N])]) -> [f64; N] {
    let mut out = *y;
    for (c, k) in terms {
        for (o, v) in out.iter_mut().zip(k.iter()) {
            *o += h * c * v;
        }
    }
    out
}

/// The first step, as ode23 chooses it: at most a tenth of the interval (`max_step`),
/// and small enough that the first-order change is within the tolerance.
fn initial_step<const N: usize>(
    y: &[f64; N],
    f1: &[f64; N],
    span: f64,
    settings: &Settings,
) -> f64 {
    let threshold = settings.atol / settings.rtol;
    let absh = settings.max_step.min(span.abs());
    let rh = y
        .iter()
        .zip(f1)
        .map(|(yi, fi)| (fi / yi.abs().max(threshold)).abs())
        .fold(0.0, f64::max)
        / (0.8 * settings.rtol.powf(1.0 / 3.0));
    if absh * rh > 1.0 { 1.0 / rh } else { absh }
}

/// The cubic Hermite interpolant at the fraction `s` of a step of length `h` from
/// `y[0]` to `y[1]` with slopes `f[0]`, `f[1]`.
fn hermite<const N: usize>(s: f64, h: f64, y: [&[f64; N]; 2], f: [&[f64; N]; 2]) -> [f64; N] {
    let (s2, s3) = (s * s, s * s * s);
    let (h00, h10, h01, h11) = (
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    );
    std::array::from_fn(|i| h00 * y[0][i] + h10 * h * f[0][i] + h01 * y[1][i] + h11 * h * f[1][i])
}

/// Integrates `y' = f(t, y)` from `(t0, y0)` to `tf`, landing on every breakpoint in
/// `breaks` (sorted; those outside `(t0, tf)` are ignored) and restarting there. Calls
/// `observe(t, y)` at `t0` and after every accepted step; either closure may stop the run
/// with an error. A failure of `f` at a trial stage of a step (a state the step only
/// probes) rejects the step and retries it shorter; only at the smallest step, or at an
/// accepted state, does it stop the run. Returns the final state, the counters added into
/// `stats` whatever the outcome.
pub fn integrate<const N: usize, Er>(
    f: impl FnMut(f64, &[f64; N]) -> Result<[f64; N], Er>,
    t0: f64,
    y0: [f64; N],
    tf: f64,
    breaks: &[f64],
    settings: &Settings,
    observe: impl FnMut(f64, &[f64; N]) -> Result<(), Er>,
) -> Result<([f64; N], Stats), OdeError<Er>> {
    let mut stats = Stats::default();
    integrate_counted(f, t0, y0, tf, breaks, settings, observe, &mut stats).map(|y| (y, stats))
}

/// [`integrate`], adding the counters into `stats` (also when it fails).
#[allow(clippy::too_many_arguments)]
pub fn integrate_counted<const N: usize, Er>(
    mut f: impl FnMut(f64, &[f64; N]) -> Result<[f64; N], Er>,
    t0: f64,
    y0: [f64; N],
    tf: f64,
    breaks: &[f64],
    settings: &Settings,
    mut observe: impl FnMut(f64, &[f64; N]) -> Result<(), Er>,
    stats: &mut Stats,
) -> Result<[f64; N], OdeError<Er>> {
    let mut eval = |t: f64, y: &[f64; N], stats: &mut Stats| {
        stats.evaluations += 1;
        f(t, y).map_err(|reason| OdeError::Stopped { t, reason })
    };
    let pow = 1.0 / 3.0;
    let threshold = settings.atol / settings.rtol;
    let mut t = t0;
    let mut y = y0;
    observe(t, &y).map_err(|reason| OdeError::Stopped { t, reason })?;
    let mut breaks = breaks
        .iter()
        .copied()
        .filter(|b| *b > t0 && *b < tf)
        .peekable();
    let mut f1 = eval(t, &y, stats)?;
    let mut absh = initial_step(&y, &f1, tf - t0, settings);
    while t < tf {
        let hmin = 16.0 * f64::EPSILON * t.abs().max(1.0);
        let stop = breaks.peek().copied().unwrap_or(tf);
        absh = match settings.fixed_step {
            Some(h) => h,
            None => absh.max(hmin).min(settings.max_step),
        };
        let mut landing = false;
        if 1.1 * absh >= stop - t {
            absh = stop - t;
            landing = true;
        }
        let mut nofailed = true;
        let (ynew, f4, err) = loop {
            if stats.steps + stats.rejected >= settings.max_steps {
                return Err(OdeError::Budget {
                    t,
                    steps: settings.max_steps,
                });
            }
            let h = absh;
            let tnew = if landing { stop } else { t + h };
            let trial = (|| {
                let f2 = eval(t + A[0] * h, &axpy(&y, h, &[(0.5, &f1)]), stats)?;
                let f3 = eval(t + A[1] * h, &axpy(&y, h, &[(0.75, &f2)]), stats)?;
                let ynew = axpy(&y, h, &[(B[0], &f1), (B[1], &f2), (B[2], &f3)]);
                if ynew.iter().any(|v| !v.is_finite()) {
                    return Err(OdeError::NonFinite { t: tnew });
                }
                let f4 = eval(tnew, &ynew, stats)?;
                Ok((f2, f3, ynew, f4))
            })();
            let (f2, f3, ynew, f4) = match trial {
                Ok(v) => v,
                // A stage failed: shorten the step, unless it is as short as it gets.
                Err(_) if absh > hmin && settings.fixed_step.is_none() => {
                    stats.rejected += 1;
                    absh = hmin.max(0.5 * absh);
                    nofailed = false;
                    landing = false;
                    continue;
                }
                Err(e) => return Err(e),
            };
            let err = (0..N)
                .map(|i| {
                    let e = E[0] * f1[i] + E[1] * f2[i] + E[2] * f3[i] + E[3] * f4[i];
                    (e / y[i].abs().max(ynew[i].abs()).max(threshold)).abs()
                })
                .fold(0.0, f64::max)
                * h;
            if settings.fixed_step.is_some() || err <= settings.rtol {
                break (ynew, f4, err);
            }
            stats.rejected += 1;
            if absh <= hmin {
                return Err(OdeError::StepTooSmall { t });
            }
            absh = if nofailed {
                nofailed = false;
                hmin.max(absh * 0.5f64.max(0.8 * (settings.rtol / err).powf(pow)))
            } else {
                hmin.max(0.5 * absh)
            };
            landing = false;
        };
        stats.steps += 1;
        let tnew = if landing { stop } else { t + absh };
        let h = tnew - t;
        for k in 1..=settings.dense {
            let s = k as f64 / (settings.dense + 1) as f64;
            let ym = hermite(s, h, [&y, &ynew], [&f1, &f4]);
            let tm = t + s * h;
            observe(tm, &ym).map_err(|reason| OdeError::Stopped { t: tm, reason })?;
        }
        t = tnew;
        y = ynew;
        observe(t, &y).map_err(|reason| OdeError::Stopped { t, reason })?;
        if nofailed {
            let temp = 1.25 * (err / settings.rtol).powf(pow);
            absh = if temp > 0.2 { absh / temp } else { 5.0 * absh };
        }
        if landing && t < tf {
            // A breakpoint: the right-hand side may jump here, so evaluate it afresh.
            breaks.next();
            f1 = eval(t, &y, stats)?;
        } else {
            f1 = f4;
        }
    }
    Ok(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    type R<T> = Result<T, String>;

    fn decay(_: f64, y: &[f64; 1]) -> R<[f64; 1]> {
        Ok([-y[0]])
    }

    #[test]
    fn exponential_decay_within_tolerance() {
        for rtol in [1e-3, 1e-6, 1e-9] {
            let s = Settings::ode23(rtol, rtol * 1e-3, 5.0);
            let (y, stats) = integrate(decay, 0.0, [1.0], 5.0, &[], &s, |_, _| Ok(())).unwrap();
            let err = (y[0] - (-5.0f64).exp()).abs() / (-5.0f64).exp();
            assert!(err < 50.0 * rtol, "rtol {rtol}: error {err:e} ({stats:?})");
        }
    }

    /// `y' = A y` with `A = [[-0.1, 1], [-1, -0.1]]`, whose matrix exponential is
    /// `e^(-0.1 t) [[cos t, sin t], [-sin t, cos t]]`.
    #[test]
    fn linear_system_matches_its_matrix_exponential() {
        let f =
            |_: f64, y: &[f64; 2]| -> R<[f64; 2]> { Ok([-0.1 * y[0] + y[1], -y[0] - 0.1 * y[1]]) };
        let tf = 20.0;
        let s = Settings::ode23(1e-8, 1e-10, tf);
        let (y, _) = integrate(f, 0.0, [1.0, 0.5], tf, &[], &s, |_, _| Ok(())).unwrap();
        let d = (-0.1 * tf).exp();
        let (c, sn) = (tf.cos(), tf.sin());
        let want = [d * (c + 0.5 * sn), d * (-sn + 0.5 * c)];
        for i in 0..2 {
            assert!((y[i] - want[i]).abs() < 1e-6, "{y:?} vs {want:?}");
        }
    }

    #[test]
    fn third_order_convergence() {
        let f = |t: f64, y: &[f64; 1]| -> R<[f64; 1]> { Ok([y[0] * t.cos()]) };
        let exact = 2f64.sin().exp();
        let err = |h: f64| {
            let s = Settings {
                fixed_step: Some(h),
                ..Settings::ode23(1e-3, 1e-6, 2.0)
            };
            let (y, _) = integrate(f, 0.0, [1.0], 2.0, &[], &s, |_, _| Ok(())).unwrap();
            (y[0] - exact).abs()
        };
        let (e1, e2, e3) = (err(0.1), err(0.05), err(0.025));
        let (r1, r2) = (e1 / e2, e2 / e3);
        assert!(
            (6.5..9.5).contains(&r1) && (6.5..9.5).contains(&r2),
            "ratios {r1}, {r2}"
        );
    }

    #[test]
    fn dense_output_is_third_order_accurate() {
        let s = Settings {
            dense: 3,
            ..Settings::ode23(1e-6, 1e-9, 5.0)
        };
        let mut worst = 0.0f64;
        let mut count = 0;
        integrate(decay, 0.0, [1.0], 5.0, &[], &s, |t, y| {
            worst = worst.max((y[0] - (-t).exp()).abs());
            count += 1;
            Ok(())
        })
        .unwrap();
        assert!(worst < 1e-5, "{worst:e}");
        assert!(count > 40, "{count}");
    }

    #[test]
    fn lands_on_breakpoints_and_restarts() {
        // y' = 1 before t = 1, 0 after: exact with a breakpoint, y(3) = 1.
        let f = |t: f64, _: &[f64; 1]| -> R<[f64; 1]> { Ok([if t < 1.0 { 1.0 } else { 0.0 }]) };
        let mut seen = Vec::new();
        let s = Settings::ode23(1e-3, 1e-6, 3.0);
        let (y, _) = integrate(f, 0.0, [0.0], 3.0, &[1.0], &s, |t, _| {
            seen.push(t);
            Ok(())
        })
        .unwrap();
        assert!(seen.contains(&1.0), "{seen:?}");
        assert!((y[0] - 1.0).abs() < 1e-12, "{y:?}");
        assert_eq!(*seen.last().unwrap(), 3.0);
    }

    #[test]
    fn failures_are_reported_not_panicked() {
        let s = Settings::ode23(1e-3, 1e-6, 2.0);
        // Blows up at t = 1: y' = y^2, y(0) = 1.
        let f = |_: f64, y: &[f64; 1]| -> R<[f64; 1]> { Ok([y[0] * y[0]]) };
        let r = integrate(f, 0.0, [1.0], 2.0, &[], &s, |_, _| Ok(()));
        assert!(
            matches!(
                r,
                Err(OdeError::StepTooSmall { .. } | OdeError::NonFinite { .. })
            ),
            "{r:?}"
        );
        let g = |t: f64, _: &[f64; 1]| -> R<[f64; 1]> {
            if t > 0.5 {
                Err("singular".into())
            } else {
                Ok([1.0])
            }
        };
        let r = integrate(g, 0.0, [0.0], 2.0, &[], &s, |_, _| Ok(()));
        assert!(matches!(r, Err(OdeError::Stopped { .. })), "{r:?}");
    }

    /// A failure at a trial stage (a state only probed by a too-long step) shortens the
    /// step instead of stopping the run: `y' = -y` with `f` failing for `y < 0`, which the
    /// true solution never reaches but a long first step's stages do.
    #[test]
    fn a_failing_trial_stage_shortens_the_step() {
        let failures = std::cell::Cell::new(0);
        let f = |_: f64, y: &[f64; 1]| -> R<[f64; 1]> {
            if y[0] < 0.0 {
                failures.set(failures.get() + 1);
                Err("negative".into())
            } else {
                Ok([-y[0]])
            }
        };
        let s = Settings::ode23(0.5, 1e-3, 30.0);
        let mut stats = Stats::default();
        let y = integrate_counted(f, 0.0, [1.0], 30.0, &[], &s, |_, _| Ok(()), &mut stats)
            .unwrap_or_else(|e| panic!("{e} after {stats:?}"));
        assert!(y[0] >= 0.0 && y[0] < 1e-2, "{y:?}");
        assert!(
            failures.get() > 0,
            "no stage failed: the test tests nothing"
        );
        assert!(stats.rejected >= failures.get(), "{stats:?}");
    }

    /// The step budget stops a run that would not end, and the counters survive the stop.
    #[test]
    fn the_step_budget_stops_the_run() {
        let s = Settings {
            max_steps: 50,
            ..Settings::ode23(1e-10, 1e-12, 1e6)
        };
        let f = |t: f64, _: &[f64; 1]| -> R<[f64; 1]> { Ok([(50.0 * t).sin()]) };
        let mut stats = Stats::default();
        let r = integrate_counted(f, 0.0, [0.0], 1e6, &[], &s, |_, _| Ok(()), &mut stats);
        assert!(
            matches!(r, Err(OdeError::Budget { steps: 50, .. })),
            "{r:?}"
        );
        assert_eq!(stats.steps + stats.rejected, 50);
        assert!(stats.evaluations > 50);
    }
}
