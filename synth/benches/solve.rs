//! Synthesis benchmarks (a bench binary: the large problems take seconds, too long for
//! criterion's sampling). Run: `cargo bench -p synth --bench solve`.
//!
//! - `synth solve specs/paper_line.toml` end to end, as a process (spawned 21 times), and
//!   `synth solve specs/firmware_line.toml` (3 times: its counterexample-guided rounds of
//!   solve and prove; target under 10 s);
//! - the LMIs of Theorem 1 for x-by-y-by-z grids of 6, 12, 24, 48, 96 and 256 rules over the
//!   paper's workspace (build + Clarabel + independent check, in process).
//!
//! Prints the median of each, and the ratio of each size to the 6-rule problem.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use synth::lmi::SolveSettings;
use synth::spec::Spec;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        vec![0.075]
    } else {
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    }
}

fn list(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// The paper's line spec with an `nx x ny x nz` grid of operating values (default
/// midpoint breaks and widths).
fn grid_spec(root: &Path, nx: usize, ny: usize, nz: usize) -> Spec {
    let base = std::fs::read_to_string(root.join("specs/paper_line.toml")).unwrap();
    let start = base.find("[fuzzy]").unwrap();
    let end = base.find("[reference]").unwrap();
    let fuzzy = format!(
        "[fuzzy]\nfidelity_grid = 11\n\n[fuzzy.x]\nvalues = {}\n\n[fuzzy.y]\nvalues = {}\n\n[fuzzy.z]\nvalues = {}\n\n",
        list(&linspace(0.015, 0.075, nx)),
        list(&linspace(-0.075, 0.075, ny)),
        list(&linspace(0.04, 0.14, nz)),
    );
    let text = format!("{}{fuzzy}{}", &base[..start], &base[end..]);
    Spec::parse(Path::new("grid.toml"), text).unwrap_or_else(|e| panic!("{e}"))
}

/// Median wall time (ms) of `synth solve <spec>` as a process, gains and code written.
fn process(root: &Path, spec: &str, runs: usize) -> f64 {
    let exe = env!("CARGO_BIN_EXE_synth");
    let out = std::env::temp_dir().join(format!("arcsynth-bench-{}", std::process::id()));
    let mut times = Vec::new();
    for _ in 0..runs {
        let t = Instant::now();
        let status = Command::new(exe)
            .current_dir(root)
            .args([
                "solve",
                spec,
                "--out",
                out.to_str().unwrap(),
                "--code",
                out.join("src").to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(status.status.success());
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let _ = std::fs::remove_dir_all(&out);
    median(times)
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    println!(
        "synth solve specs/paper_line.toml (process, 21 runs): median {:.2} ms",
        process(&root, "specs/paper_line.toml", 21)
    );
    // 40 Hz, robust = "proved" from a 5^3 grid at 2 model-error vertices, tendon limit,
    // min-gain, and the 15^3 validation: target under 10 s.
    println!(
        "synth solve specs/firmware_line.toml (process, 3 runs): median {:.1} ms (target 10 s)",
        process(&root, "specs/firmware_line.toml", 3)
    );

    let grids = [
        (2, 3, 1),
        (2, 3, 2),
        (2, 4, 3),
        (4, 4, 3),
        (4, 6, 4),
        (4, 8, 8),
    ];
    let mut base = None;
    for (nx, ny, nz) in grids {
        let spec = grid_spec(&root, nx, ny, nz);
        let problem = synth::synthesis::problem_of(&spec);
        let points: Vec<_> = spec.model.local.iter().map(|m| m.point).collect();
        let runs = match points.len() {
            0..48 => 11,
            48..256 => 3,
            _ => 1,
        };
        let mut times = Vec::new();
        let mut iters = 0;
        for _ in 0..runs {
            let t = Instant::now();
            let d = synth::synthesis::synthesize(&problem, &points, &SolveSettings::default())
                .unwrap_or_else(|e| panic!("{} rules: {e}", points.len()));
            times.push(t.elapsed().as_secs_f64() * 1e3);
            iters = d.solver.iterations;
        }
        let m = median(times);
        let b = *base.get_or_insert(m);
        println!(
            "{:>3} rules ({nx} x {ny} x {nz}), {:>5} PSD cones: median {:>9.2} ms over {runs} runs ({iters} iterations), {:>7.1} x the 6-rule time",
            points.len(),
            1 + points.len() * (points.len() + 1) / 2,
            m,
            m / b
        );
    }
}
