//! Prover benchmarks (a bench binary: a proof takes seconds). Run: `cargo bench -p synth
//! --bench prove`.
//!
//! - `firmware_line`'s and `paper_line`'s shipped designs with the true `J(eta)` on their
//!   whole workspaces (5 runs each, in process): time, boxes, time per box, and the share of
//!   the volume proved. The target: `firmware_line` proved on the whole box in
//!   under 3 s;
//! - `paper_line`'s design on one box of 2 mm about `[0.045, 0, 0.08]`, proved in one box:
//!   the cost of one call with one box's enclosures and decision, the threads included
//!   (200 runs).
//!
//! Prints medians.

use std::path::Path;
use std::time::Instant;

use synth::gains::GainsFile;
use synth::prove::{ProofSettings, Target};
use synth::spec::Spec;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn load(root: &Path, name: &str) -> (Spec, GainsFile) {
    let spec = Spec::load(&root.join(format!("specs/{name}.toml"))).unwrap();
    let gains = root.join(format!("generated/gains/{name}.gains.toml"));
    let file = GainsFile::load_for(&gains, &spec).unwrap();
    (spec, file)
}

/// The whole-workspace proof of a shipped design, as `synth certify --prove` runs it.
fn whole(root: &Path, name: &str) {
    let (spec, file) = load(root, name);
    let claimed = file.certificate.as_ref().and_then(|c| c.decay_rate);
    let problem = synth::synthesis::judged_problem(&spec, claimed);
    let x = file.certificate.as_ref().unwrap().x.clone();
    let (f, g) = (file.f(), file.g());
    let settings = ProofSettings::default();
    let (mut times, mut last) = (Vec::new(), None);
    for _ in 0..5 {
        let (p, t) =
            synth::synthesis::prove(&spec, &problem, &x, (&f, &[], &g), &settings).unwrap();
        times.push(t.as_secs_f64() * 1e3);
        last = Some(p);
    }
    let p = last.unwrap();
    let ms = median(times);
    println!(
        "prove/{name} whole workspace: median {ms:.1} ms, {} boxes, {:.1} us per box, {:.2} % proved",
        p.boxes,
        1e3 * ms / p.boxes as f64,
        100.0 * p.proved_fraction
    );
}

fn main() {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    whole(root, "firmware_line");
    whole(root, "paper_line");
    let (spec, file) = load(root, "paper_line");
    let problem = synth::synthesis::judged_problem(&spec, None);
    let x = &file.certificate.as_ref().unwrap().x;
    let (f, g) = (file.f(), file.g());
    let held = synth::synthesis::module_gains(&spec, &f, &[], &g).unwrap();
    let eta = [0.045, 0.0, 0.08];
    let target = Target {
        problem: &problem,
        plant: spec.manipulator.command_map(),
        rules: &spec.model.rules,
        workspace: eta.map(|v| [v - 0.001, v + 0.001]),
        vertices: &[],
        x,
        f: &held.f,
        k: &held.k,
        g: &held.g,
        gain_error: held.relative,
        gain_error_abs: held.absolute,
        precision: "f32",
    };
    let one = ProofSettings {
        max_boxes: 1,
        min_width: 1.0,
        ..ProofSettings::default()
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
