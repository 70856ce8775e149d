//! The module's contract (docs/controller.md, "The contract"): what a loader or a firmware
//! checks before it trusts a generated module, the same in every flavour (Rust, C, float,
//! integer). Its numbers use fixed types (`u32`, `u64`, `f64`/`double`, a string) that do
//! not depend on the module's number type, so a loader can read them before it knows that
//! type; they are data only, never computed with.

use minijinja::{Value, context};
use serde::Serialize;

use crate::Controller;

/// The version of the contract and of the control functions' signatures. Bumped whenever
/// an exported item or a signature changes meaning.
pub const ABI_VERSION: u32 = 1;

/// The version of a module whose control function also takes the reference input `r` (a
/// design with feedforward, `control(eta, eta_r, r)`): a loader built for
/// [`ABI_VERSION`] refuses it rather than call it with the wrong arguments.
pub const ABI_VERSION_FEEDFORWARD: u32 = 2;

/// The ABI version of `c`'s module.
pub fn abi_version(c: &Controller) -> u32 {
    if c.l.is_empty() {
        ABI_VERSION
    } else {
        ABI_VERSION_FEEDFORWARD
    }
}

/// What a module states about itself beyond its gains.
#[derive(Debug, Clone, PartialEq)]
pub struct Contract {
    /// The control period `T` (s) the certificate assumes (`synthesis.sample_rate_hz`);
    /// `None` for a certificate in continuous time.
    pub period: Option<f64>,
    /// The clamp the module applies to each tendon's command (m/s, the spec's
    /// `synthesis.max_tendon_speed`); `None` for no clamp.
    pub limit: Option<[f64; 3]>,
    /// The certified bound on the command and the ellipsoid it holds on; `None` where the
    /// design claims none.
    pub bound: Option<CommandBound>,
    /// Tendon angles `psi_k` (degrees) about the backbone, from the base's x axis towards
    /// y: `u[k]` is the tendon at `psi_k`.
    pub tendon_angles_deg: [f64; 3],
    /// The tendons' distance `d` from the backbone (m).
    pub tendon_radius: f64,
    /// The reference's initial point `eta_r(0)` (m).
    pub reference_initial: [f64; 3],
    /// The reference input's schedule: from each time (s) on, `r` holds the value given.
    pub schedule: Vec<(f64, Vec<f64>)>,
}

/// The certified command bound: `|u'_k| <= speed_k` for every state `x` with
/// `x' X^-1 x <= level` (checked for the gains as the module holds them).
#[derive(Debug, Clone, PartialEq)]
pub struct CommandBound {
    /// The bound per tendon (m/s).
    pub speed: [f64; 3],
    /// `X`, states x states, by rows.
    pub x: Vec<Vec<f64>>,
    /// The level `s`.
    pub level: f64,
    /// The largest initial error `r0` (m) the ellipsoid holds.
    pub initial_error: f64,
    /// How the ellipsoid's invariance under the reference stands: `"proved"` (`A_r = 0`, by
    /// the decay rate), `"checked"` (with feedforward, eq. FF4 where the certificate checks
    /// the loop) or `"assumed"`.
    pub invariance: String,
}

/// The states of the loop: `e`, or `[e; z]` with integral action.
pub(crate) fn states(c: &Controller) -> usize {
    if c.integral.is_some() { 6 } else { 3 }
}

/// Every number of the contract finite, the period positive, the limits positive, `X` of
/// the loop's size.
pub(crate) fn check(c: &Controller) -> Result<(), String> {
    let k = &c.contract;
    if k.period.is_some_and(|t| !(t > 0.0 && t.is_finite())) {
        return Err("the control period must be finite and > 0".into());
    }
    if c.integral.is_some() && k.period.is_none() {
        return Err("integral action needs the control period its integrator steps by".into());
    }
    if k.limit
        .is_some_and(|l| l.iter().any(|v| !(*v > 0.0 && v.is_finite())))
    {
        return Err("every tendon-speed limit must be finite and > 0".into());
    }
    if let Some(b) = &k.bound {
        let n = states(c);
        if b.x.len() != n || b.x.iter().any(|r| r.len() != n) {
            return Err(format!("the ellipsoid's X must be {n} x {n}"));
        }
        let numbers = b.speed.iter().chain(b.x.iter().flatten());
        if numbers
            .chain([&b.level, &b.initial_error])
            .any(|v| !v.is_finite())
        {
            return Err("the command bound and its ellipsoid must be finite".into());
        }
    }
    let m = c.b_r[0].len();
    if k.schedule.iter().any(|(_, r)| r.len() != m) {
        return Err(format!("every schedule step needs {m} reference inputs"));
    }
    let numbers = k
        .tendon_angles_deg
        .iter()
        .chain([&k.tendon_radius])
        .chain(&k.reference_initial)
        .chain(
            k.schedule
                .iter()
                .flat_map(|(t, r)| std::iter::once(t).chain(r)),
        );
    if numbers.clone().any(|v| !v.is_finite()) {
        return Err("the tendon layout and the reference task must be finite".into());
    }
    Ok(())
}

#[derive(Serialize)]
struct Step {
    from: String,
    r: Vec<String>,
}

/// A double literal (Rust's `f64` and C's `double` read the same text): the shortest
/// round-trip form.
fn double(v: f64) -> String {
    crate::Float::F64.literal(v)
}

/// The period in nanoseconds, rounded to the nearest (0 for none).
fn period_ns(t: Option<f64>) -> u64 {
    t.map_or(0, |t| (t * 1e9).round() as u64)
}

/// The sentences every header says about the rate, the clamp and the bound.
fn sentences(c: &Controller) -> (String, String, String) {
    let k = &c.contract;
    let period = match k.period {
        Some(t) => format!(
            "The certificate assumes a control period of {} s ({} Hz, the spec's synthesis.sample_rate_hz): call the control function at that rate.",
            double(t),
            double(1.0 / t)
        ),
        None => "The certificate assumes no sampling (continuous time): PERIOD_NS is 0, and a sampled loop must be fast against the loop's poles, which is not proved.".into(),
    };
    let clamp = match k.limit {
        Some(l) => format!(
            "The module clamps each tendon's command to `[-mu_k, mu_k]`, `mu = [{}]` m/s (the spec's synthesis.max_tendon_speed).",
            l.map(double).join(", ")
        ),
        None => {
            "The module applies no clamp (the spec states no synthesis.max_tendon_speed).".into()
        }
    };
    let bound = match &k.bound {
        Some(b) => format!(
            "Certified bound: `|u'_k| <= [{}]` m/s for every state `x` with `x' X^-1 x <= {}` (ENVELOPE_X, ENVELOPE_LEVEL), an ellipsoid that holds every initial error up to {} m and is {} under the reference input; checked for the gains as the module holds them{}.",
            b.speed.map(|v| format!("{v:.4e}")).join(", "),
            double(b.level),
            double(b.initial_error),
            match b.invariance.as_str() {
                "proved" => "proved invariant",
                "checked" =>
                    "invariant where the certificate checks the loop (the fuzzy model, the grid)",
                _ => "assumed invariant",
            },
            if k.limit.is_some() {
                ", and it lies below the spec's tendon-speed limit"
            } else {
                ""
            }
        ),
        None => "The design claims no bound on the command.".into(),
    };
    (period, clamp, bound)
}

/// The contract's template context (keys shared by the four templates); `units` are the
/// metres of a position unit and the m/s of a speed unit of the control function's numbers
/// (1 for a float module).
pub(crate) fn context(c: &Controller, units: (f64, f64)) -> Value {
    let k = &c.contract;
    let (period_note, clamp_note, bound_note) = sentences(c);
    let list = |v: &[f64]| v.iter().map(|x| double(*x)).collect::<Vec<_>>();
    let schedule: Vec<Step> = k
        .schedule
        .iter()
        .map(|(t, r)| Step {
            from: double(*t),
            r: list(r),
        })
        .collect();
    let bound = k.bound.as_ref();
    let (contract_real, contract_c_type, real_size) = match c.float {
        crate::Float::F32 => ("Real".to_string(), format!("{}_real", c.name), 4),
        crate::Float::F64 => ("Real".to_string(), format!("{}_real", c.name), 8),
        crate::Float::Fixed => ("i32".to_string(), "int32_t".to_string(), 4),
    };
    context! {
        contract_real => contract_real,
        contract_c_type => contract_c_type,
        real_size => real_size,
        integral => c.integral.is_some(),
        fixed => c.float == crate::Float::Fixed,
        reference_a_r => c.a_r.iter().map(|r| list(r)).collect::<Vec<_>>(),
        reference_b_r => c.b_r.iter().map(|r| list(r)).collect::<Vec<_>>(),
        abi_version => abi_version(c),
        position_unit => double(units.0),
        speed_unit => double(units.1),
        states => states(c),
        period_ns => period_ns(k.period),
        has_period => k.period.is_some(),
        period_note => period_note,
        clamp_note => clamp_note,
        bound_note => bound_note,
        has_limit => k.limit.is_some(),
        tendon_angles => list(&k.tendon_angles_deg),
        tendon_radius => double(k.tendon_radius),
        reference_initial => list(&k.reference_initial),
        schedule => crate::layout::ser(schedule),
        schedule_steps => k.schedule.len(),
        has_bound => bound.is_some(),
        bound_speed => bound.map(|b| list(&b.speed)),
        envelope_x => bound.map(|b| b.x.iter().map(|r| list(r)).collect::<Vec<_>>()),
        envelope_level => bound.map(|b| double(b.level)),
    }
}
