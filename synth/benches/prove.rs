//! Prover benchmarks (a bench binary: a proof takes seconds). Run: `cargo bench -p synth
//! --bench prove`.
//!
//! - `paper_line`'s shipped design with the true `J(eta)` on its whole workspace, for a box
//!   budget of 2,000 and of 20,000 boxes (5 runs each, in process): the time per box, and
//!   the share of the volume proved;
//! - the same design on one box of 2 mm about `[0.045, 0, 0.08]`, proved in one box: the
//!   cost of one box's enclosures and decision (200 runs).
//!
//! Prints medians. The target (`firmware_line` proved on the whole box in under
//! 3 s) needs a design that can be proved; see docs/certification.md.

use std::path::Path;
use std::time::Instant;

use synth::gains::GainsFile;
use synth::prove::{ProofSettings, Target};
use synth::spec::Spec;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let spec = Spec::load(&root.join("specs/paper_line.toml")).unwrap();
    let file =
        GainsFile::load_for(&root.join("generated/gains/paper_line.gains.toml"), &spec).unwrap();
    let problem = synth::synthesis::judged_problem(&spec, None);
    let x = file.certificate.as_ref().unwrap().x;
    let (f, g) = (file.f(), file.g());
    for boxes in [2_000, 20_000] {
        let settings = ProofSettings {
            max_boxes: boxes,
            ..ProofSettings::default()
        };
        let mut times = Vec::new();
        let mut fraction = 0.0;
        for _ in 0..5 {
            let (p, t) = synth::synthesis::prove(&spec, &problem, &x, &f, &g, &settings).unwrap();
            fraction = p.proved_fraction;
            times.push(t.as_secs_f64() * 1e3);
        }
        let ms = median(times);
        println!(
            "prove/paper_line whole workspace, {boxes} boxes: median {ms:.1} ms, {:.1} us per box, {:.2} % proved",
            1e3 * ms / boxes as f64,
            100.0 * fraction
        );
    }
    let (f32g, gain_error) = synth::synthesis::module_gains(&spec, &f);
    let eta = [0.045, 0.0, 0.08];
    let target = Target {
        problem: &problem,
        manipulator: &spec.manipulator,
        rules: &spec.model.rules,
        workspace: eta.map(|v| [v - 0.001, v + 0.001]),
        vertices: &[],
        x,
        f: &f32g,
        g: &g,
        gain_error,
        precision: "f32",
    };
    let one = ProofSettings {
        max_boxes: 1,
        min_width: 1.0,
    };
    let mut times = Vec::new();
    for _ in 0..200 {
        let t = Instant::now();
        std::hint::black_box(synth::prove::prove(&target, &one).unwrap());
        times.push(t.elapsed().as_secs_f64() * 1e6);
    }
    println!(
        "prove/one 2-mm box (setup + enclosures + decision): median {:.1} us",
        median(times)
    );
}
