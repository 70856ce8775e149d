//! The real-loop scenario: controllers run under a spec's sensor and actuator imperfections
//! (docs/simulation.md, "The real loop") for many noise seeds, summarised by the paper's
//! indices, the final targeting error (Table III's targeting precision) and the largest
//! tendon speed, each as mean and spread over the seeds (docs/reproduction.md).

pub mod arm;

use crate::sim::{self, Controller, Outcome, RunRefused, Setup, Timing};
use crate::spec::Spec;

/// Seeds a scenario runs: 1 to `SEEDS`.
pub const SEEDS: u64 = 20;

/// Mean and sample standard deviation of one quantity over the seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for one seed).
    pub std: f64,
}

impl Spread {
    /// Of `values` (at least one).
    pub fn of(values: &[f64]) -> Spread {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = if values.len() > 1 {
            values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        Spread {
            mean,
            std: var.sqrt(),
        }
    }
}

/// One controller's runs over the seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The controller's name.
    pub controller: String,
    /// IAE, ITAE, IAV.
    pub indices: [Spread; 3],
    /// `|e(t_f)|_2` (m).
    pub final_error: Spread,
    /// The largest commanded tendon speed (m/s).
    pub max_tendon_speed: Spread,
    /// Runs that stopped early, with the first reason.
    pub stopped: Option<(usize, String)>,
}

/// The spec's scenario set-up for `seed`: its imperfections, sampled at its
/// `synthesis.sample_rate_hz`.
pub fn setup(spec: &Spec, seed: u64) -> Result<Setup, String> {
    let rate = spec.synthesis.sample_rate_hz.ok_or_else(|| {
        format!(
            "spec `{}` sets no synthesis.sample_rate_hz: a scenario runs sampled",
            spec.name
        )
    })?;
    let mut s = Setup::from_spec(spec);
    s.timing = Timing::Sampled { rate };
    s.imperfections.seed = seed;
    Ok(s)
}

/// Runs every controller for seeds 1 to `seeds`.
pub fn run(spec: &Spec, controllers: &[&dyn Controller], seeds: u64) -> Result<Vec<Row>, String> {
    let setups: Vec<Setup> = (1..=seeds)
        .map(|k| setup(spec, k))
        .collect::<Result<_, _>>()?;
    controllers
        .iter()
        .map(|c| {
            let runs: Vec<Outcome> = setups
                .iter()
                .map(|s| sim::simulate(s, *c))
                .collect::<Result<_, RunRefused>>()
                .map_err(|e| e.to_string())?;
            Ok(summarise(c.name(), &runs))
        })
        .collect()
}

fn summarise(controller: String, runs: &[Outcome]) -> Row {
    let of = |f: &dyn Fn(&Outcome) -> f64| Spread::of(&runs.iter().map(f).collect::<Vec<_>>());
    let stopped: Vec<&String> = runs.iter().filter_map(|o| o.stopped.as_ref()).collect();
    Row {
        controller,
        indices: [
            of(&|o| o.indices.iae),
            of(&|o| o.indices.itae),
            of(&|o| o.indices.iav),
        ],
        final_error: of(&|o| o.indices.final_error),
        max_tendon_speed: of(&|o| o.indices.max_tendon_speed),
        stopped: stopped.first().map(|why| (stopped.len(), (*why).clone())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spreads() {
        let s = Spread::of(&[1.0, 2.0, 3.0]);
        assert_eq!(s.mean, 2.0);
        assert!((s.std - 1.0).abs() < 1e-15);
        assert_eq!(Spread::of(&[4.0]).std, 0.0);
    }
}
