//! Simulation benchmarks (a bench binary). Run: `cargo bench -p synth --bench sim`.
//!
//! - one 100-s simulation of the paper's line task with arcsynth's fuzzy design, at
//!   rtol 1e-6 (atol 1e-9) and at the paper's ode23 defaults, in process;
//! - `synth simulate specs/paper_line.toml` end to end, as a process (21 spawns).
//!
//! Prints medians, with the right-hand-side evaluations of each run.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use synth::controller::FuzzyController;
use synth::gains::GainsFile;
use synth::sim::{self, Fuzzy, Setup};
use synth::spec::Spec;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let spec = Spec::load(&root.join("specs/paper_line.toml")).unwrap();
    let gains =
        GainsFile::load_for(&root.join("generated/gains/paper_line.gains.toml"), &spec).unwrap();
    let c = Fuzzy {
        name: "fuzzy".into(),
        controller: FuzzyController::new(spec.model.rules.clone(), &gains),
        gains: gains.clone(),
    };
    for (label, rtol, atol) in [("rtol 1e-6", 1e-6, 1e-9), ("ode23 defaults", 1e-3, 1e-6)] {
        let mut setup = Setup::from_spec(&spec);
        setup.ode.rtol = rtol;
        setup.ode.atol = atol;
        let mut times = Vec::new();
        let mut evals = 0;
        for _ in 0..101 {
            let t = Instant::now();
            let o = sim::simulate(&setup, &c).unwrap();
            times.push(t.elapsed().as_secs_f64() * 1e3);
            evals = o.stats.evaluations;
            assert!(o.stopped.is_none());
        }
        println!(
            "100-s line task, fuzzy, {label}: median {:.3} ms over 101 runs ({evals} right-hand-side evaluations)",
            median(times)
        );
    }
    let exe = env!("CARGO_BIN_EXE_synth");
    let mut times = Vec::new();
    for _ in 0..21 {
        let t = Instant::now();
        let out = Command::new(exe)
            .current_dir(root)
            .args(["simulate", "specs/paper_line.toml"])
            .output()
            .unwrap();
        assert!(out.status.success());
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    println!(
        "synth simulate specs/paper_line.toml (process, 21 runs): median {:.2} ms",
        median(times)
    );
}
