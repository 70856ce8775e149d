//! `synth check` on the paper's spec: load and validate (which evaluates the workspace
//! grid), then build the report (local models, lint, the 41^3 fidelity grid of eq. 27).
//! Run: `cargo bench -p synth --bench check`.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use synth::report::CheckReport;
use synth::spec::Spec;

fn bench(c: &mut Criterion) {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../specs/paper_line.toml"
    ));
    let source = std::fs::read_to_string(path).unwrap();
    c.bench_function("check/paper_line (load + validate + report)", |b| {
        b.iter(|| {
            let spec = Spec::parse(path, source.clone()).unwrap();
            std::hint::black_box(CheckReport::new(&spec))
        });
    });
    c.bench_function("check/paper_line (load + validate)", |b| {
        b.iter(|| std::hint::black_box(Spec::parse(path, source.clone()).unwrap()));
    });
    let m = synth::kinematics::Manipulator::new(0.005, [90.0, 210.0, 330.0]).unwrap();
    c.bench_function("kinematics/jacobian(eta)", |b| {
        b.iter(|| std::hint::black_box(m.jacobian(std::hint::black_box(&[0.04, 0.01, 0.08]))));
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
