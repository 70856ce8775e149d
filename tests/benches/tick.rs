//! One control tick: the generated fuzzy controllers (memberships + blend + products)
//! beside the paper's closed-loop Jacobian controller (evaluate `J(u)` from the tendon
//! lengths, solve the 3 x 3 system), in the same run.
//!
//! `cargo bench -p arcsynth-tests --bench tick`. The paper's 6-rule line design is
//! `paper_line` (rendered in f32); `paper_line_sigma100` has the same six rules in f64, and
//! `paper_ellipse` six rules with feedforward `G_j` (f64); the firmware design is
//! `firmware_line` (f32) and `firmware_line_fixed` (integers only, the same gains), and
//! `firmware_line_pi` its PI counterpart (f64, with its integrator state), and
//! `prototype_realistic_pi` an f32 PI module. Two arms given by `[[section]]`:
//! `catheter4` (one section, four tendons, 6 rules, f32: the removal of the inconsistent
//! part included) and `two_section_line` (two sections, six tendons, 16 rules, f32: the
//! end frame of the first section included).

use std::hint::black_box;

use arcsynth_tests::root;
use criterion::{Criterion, criterion_group, criterion_main};
use synth::controller::JacobianController;
use synth::spec::Spec;

/// Tip positions the ticks cycle through: a walk over the paper's workspace.
fn points() -> Vec<[f64; 3]> {
    (0..64)
        .map(|k| {
            let t = f64::from(k) / 64.0;
            [
                0.02 + 0.05 * t,
                -0.07 + 0.14 * (t * 7.0).fract(),
                0.03 + 0.1 * (t * 3.0).fract(),
            ]
        })
        .collect()
}

fn ticks(c: &mut Criterion) {
    let pts = points();
    let pts32: Vec<[f32; 3]> = pts.iter().map(|p| p.map(|v| v as f32)).collect();
    let eta_r = [0.05, 0.01, 0.08];
    let eta_r32 = eta_r.map(|v| v as f32);
    let mut g = c.benchmark_group("tick");

    let mut k = 0;
    g.bench_function("fuzzy paper_line f32 (6 rules)", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            generated::paper_line::control(black_box(&pts32[k]), black_box(&eta_r32))
        });
    });
    // The firmware design in f32 and in integers (the same gains; fixed point on the host
    // runs 64-bit integer arithmetic, where an MCU without an FPU would run soft float).
    let fw32: Vec<[f32; 3]> = pts
        .iter()
        .map(|p| [p[0].clamp(0.015, 0.075) as f32, p[1] as f32, p[2] as f32])
        .collect();
    g.bench_function("fuzzy firmware_line f32 (6 rules)", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            generated::firmware_line::control(black_box(&fw32[k]), black_box(&eta_r32))
        });
    });
    // The same task with integral action: the State's tick (blended F and K, the clamp,
    // the anti-windup test and the integrator's step).
    // firmware_line_pi is an f64 module (docs/certification.md); prototype_realistic_pi the
    // f32 one.
    let mut state = generated::firmware_line_pi::State::new();
    let fw64: Vec<[f64; 3]> = fw32.iter().map(|p| p.map(f64::from)).collect();
    let eta_r64 = eta_r32.map(f64::from);
    g.bench_function("fuzzy PI firmware_line_pi f64 (6 rules)", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            state.control(black_box(&fw64[k]), black_box(&eta_r64))
        });
    });
    let mut state32 = generated::prototype_realistic_pi::State::new();
    g.bench_function("fuzzy PI prototype_realistic_pi f32 (6 rules)", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            state32.control(black_box(&fw32[k]), black_box(&eta_r32))
        });
    });
    let units = |v: f32| (f64::from(v) / generated::firmware_line_fixed::POSITION_LSB) as i32;
    let fwq: Vec<[i32; 3]> = fw32.iter().map(|p| p.map(units)).collect();
    let eta_rq = eta_r32.map(units);
    g.bench_function("fuzzy firmware_line_fixed integers (6 rules)", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            generated::firmware_line_fixed::control_fixed(black_box(&fwq[k]), black_box(&eta_rq))
        });
    });
    g.bench_function("fuzzy paper_line_sigma100 f64 (6 rules)", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            generated::paper_line_sigma100::control(black_box(&pts[k]), black_box(&eta_r))
        });
    });
    g.bench_function("fuzzy paper_ellipse f64 (6 rules, with G)", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            generated::paper_ellipse::control(black_box(&pts[k]), black_box(&eta_r))
        });
    });

    // The arms: each tick at one of the module's own operating points, a millimetre off in
    // every coordinate, against the next one as the reference.
    let near = |p: &[f32]| p.iter().map(|v| v + 0.001).collect::<Vec<f32>>();
    let cat: Vec<[f32; 3]> = generated::catheter4::OPERATING_POINTS
        .iter()
        .map(|p| near(p).try_into().unwrap())
        .collect();
    let cat_r = generated::catheter4::OPERATING_POINTS;
    g.bench_function("fuzzy arm catheter4 f32 (4 tendons, 6 rules)", |b| {
        b.iter(|| {
            k = (k + 1) % cat.len();
            generated::catheter4::control(black_box(&cat[k]), black_box(&cat_r[(k + 1) % 6]))
        });
    });
    let two: Vec<[f32; 6]> = generated::two_section_line::OPERATING_POINTS
        .iter()
        .map(|p| near(p).try_into().unwrap())
        .collect();
    let two_r = generated::two_section_line::OPERATING_POINTS;
    g.bench_function(
        "fuzzy arm two_section_line f32 (2 sections, 16 rules)",
        |b| {
            b.iter(|| {
                k = (k + 1) % two.len();
                generated::two_section_line::control(
                    black_box(&two[k]),
                    black_box(&two_r[(k + 1) % two.len()]),
                )
            });
        },
    );

    let spec = Spec::load(&root().join("specs/paper_line.toml")).unwrap();
    let jac = JacobianController {
        manipulator: spec.manipulator.clone(),
        k: [0.1; 3],
    };
    let tendons: Vec<[f64; 3]> = pts
        .iter()
        .map(|p| spec.manipulator.tendon_lengths(p).unwrap())
        .collect();
    let rate = [-0.0005, -0.002, 0.0018];
    g.bench_function("closed-loop Jacobian f64", |b| {
        b.iter(|| {
            k = (k + 1) & 63;
            jac.control(
                black_box(&tendons[k]),
                black_box(&pts[k]),
                black_box(&eta_r),
                black_box(&rate),
            )
        });
    });
    g.finish();
}

criterion_group!(benches, ticks);
criterion_main!(benches);
