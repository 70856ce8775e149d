//! Simulation benchmarks (a bench binary). Run: `cargo bench -p synth --bench sim`.
//!
//! - one 100-s simulation of the paper's line task with arcsynth's fuzzy design, at
//!   rtol 1e-6 (atol 1e-9) and at the paper's ode23 defaults, in process;
//! - `synth simulate specs/paper_line.toml` end to end, as a process (21 spawns);
//! - the real-loop scenario of docs/reproduction.md: `specs/prototype_realistic.toml`'s
//!   20 seeds for its three controllers and `prototype_realistic_pi`'s fuzzy PI design
//!   (target: under 5 s in all).
//!
//! Prints medians, with the right-hand-side evaluations of each run.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use synth::gains::GainsFile;
use synth::sim::{self, Controller, Fuzzy, Jacobian, Setup};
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
    let c = Fuzzy::new(&spec, gains.clone(), "fuzzy".into());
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
    scenario(root);
}

/// The 20-seed real-loop scenario, all four controllers (the fuzzy PI design on its own
/// spec, which simulates identically), 5 times.
fn scenario(root: &Path) {
    let spec = Spec::load(&root.join("specs/prototype_realistic.toml")).unwrap();
    let pi_spec = Spec::load(&root.join("specs/prototype_realistic_pi.toml")).unwrap();
    let path = root.join("generated/gains/prototype_realistic.gains.toml");
    let fuzzy = Fuzzy::load(&spec, &path, "fuzzy".into()).unwrap();
    let pi_path = root.join("generated/gains/prototype_realistic_pi.gains.toml");
    let pi = Fuzzy::load(&pi_spec, &pi_path, "fuzzy PI".into()).unwrap();
    let (closed, open) = (Jacobian::closed(&spec), Jacobian::open(&spec));
    let controllers: [&dyn Controller; 3] = [&fuzzy, &closed, &open];
    let mut times = Vec::new();
    for _ in 0..5 {
        let t = Instant::now();
        let rows = synth::scenario::run(&spec, &controllers, synth::scenario::SEEDS).unwrap();
        let pi_rows = synth::scenario::run(&pi_spec, &[&pi], synth::scenario::SEEDS).unwrap();
        times.push(t.elapsed().as_secs_f64() * 1e3);
        assert_eq!(rows.len() + pi_rows.len(), 4);
    }
    println!(
        "prototype_realistic scenario ({} seeds x 4 controllers, 70 s at 40 Hz each): median {:.1} ms over 5 runs (target 5 s)",
        synth::scenario::SEEDS,
        median(times)
    );
}
