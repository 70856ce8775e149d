//! Regression tests of the hardening issue: one test per defect, each failing on the code
//! before the fix. Forged certificates, overwritten inputs, injected code, unbounded work,
//! silently dropped array entries, partial output sets and replaced special files.

use std::path::Path;

use arcsynth_tests::{paper_line_with, root, spec, synth, temp_spec};
use synth::exit;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn printed_gains() -> String {
    std::fs::read_to_string(root().join("specs/gains/paper_printed_line.gains.toml")).unwrap()
}

/// `synth simulate specs/paper_line.toml --gains GAINS EXTRA...`.
fn simulate_line(gains: &Path, extra: &[&str]) -> arcsynth_tests::Run {
    let line = spec("paper_line.toml");
    let mut args = vec!["simulate", s(&line), "--gains", s(gains)];
    args.extend_from_slice(extra);
    synth(&args)
}

fn own() -> std::path::PathBuf {
    root().join("generated/gains/paper_line.gains.toml")
}

fn own_gains() -> String {
    std::fs::read_to_string(root().join("generated/gains/paper_line.gains.toml")).unwrap()
}

/// Item 1: a gains file cannot lower the level it is judged against.
#[test]
fn a_gains_file_cannot_set_its_own_decay_rate() {
    let dir = tempfile::tempdir().unwrap();
    // The printed gains (two unstable local loops) with a forged decay rate of -50.
    let forged = own_gains().split("[[rule]]").next().unwrap().replacen(
        "[certificate]\n",
        "[certificate]\ndecay_rate = -50.0\n",
        1,
    ) + &printed_gains()[printed_gains().find("[[rule]]").unwrap()..];
    let path = temp_spec(&dir, "forged.gains.toml", &forged);
    let run = synth(&["certify", s(&spec("paper_line.toml")), "--gains", s(&path)]);
    assert_ne!(run.code, exit::OK, "{}", run.stdout);
    assert!(!run.stdout.contains("certified"), "{}", run.stdout);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(
        run.stderr.contains("certificate.decay_rate") && run.stderr.contains("spec's level"),
        "{}",
        run.stderr
    );
    // Every other recorded level too: a sigma that disagrees with the spec is named.
    let sigma = own_gains().replacen("sigma1 = 0.1", "sigma1 = 100.0", 1);
    let path = temp_spec(&dir, "sigma.gains.toml", &sigma);
    let run = simulate_line(&path, &[]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(run.stderr.contains("certificate.sigma1"), "{}", run.stderr);
}

/// Item 1, the printed gains: certify still says not certified, and simulate says so.
#[test]
fn uncertified_gains_are_flagged_by_simulate() {
    let run = simulate_line(
        &root().join("specs/gains/paper_printed_line_f6_fixed.gains.toml"),
        &[],
    );
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert!(
        run.stderr
            .contains("are not certified for spec `paper_line`"),
        "{}",
        run.stderr
    );
    let run = simulate_line(&own(), &[]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert!(!run.stderr.contains("not certified"), "{}", run.stderr);
}

/// Item 2: a spec is never overwritten by its own gains.
#[test]
fn solve_never_writes_over_its_spec() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(spec("paper_line.toml")).unwrap();
    // The spec named `<name>.gains.toml`, solved into its own folder.
    let path = temp_spec(&dir, "paper_line.gains.toml", &text);
    let run = synth(&["solve", s(&path), "--out", s(dir.path()), "--no-code"]);
    assert_eq!(run.code, exit::USAGE, "{}", run.stderr);
    assert!(run.stderr.contains("it is the input"), "{}", run.stderr);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
    // The ordinary name cannot collide: the gains go to paper_line.gains.toml.
    let path = temp_spec(&dir, "paper_line.toml", &text);
    let run = synth(&["solve", s(&path), "--out", s(dir.path()), "--no-code"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
    assert!(dir.path().join("paper_line.gains.toml").is_file());
}

/// Item 3: `--out` alone puts the code beside the gains, never into `generated/src`.
#[test]
fn out_without_code_keeps_the_code_beside_the_gains() {
    let dir = tempfile::tempdir().unwrap();
    let run = synth(&["solve", s(&spec("paper_line.toml")), "--out", s(dir.path())]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    for f in ["paper_line.gains.toml", "paper_line.rs", "lib.rs"] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
    assert!(run.stdout.contains(s(&dir.path().join("paper_line.rs"))));
}

/// Item 4: a path holding a newline does not inject code, and the gains file parses.
#[test]
fn paths_are_escaped_in_everything_rendered() {
    let dir = tempfile::tempdir().unwrap();
    let evil = dir.path().join("a\nfn evil() {}\n.toml");
    std::fs::write(&evil, std::fs::read(spec("paper_line.toml")).unwrap()).unwrap();
    let out = dir.path().join("out");
    let run = synth(&["solve", s(&evil), "--out", s(&out)]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let module = std::fs::read_to_string(out.join("paper_line.rs")).unwrap();
    assert!(
        !module.lines().any(|l| l.starts_with("fn evil")),
        "injected: {module}"
    );
    assert!(module.contains("a\\u{a}fn evil() {}\\u{a}.toml"));
    let gains = std::fs::read_to_string(out.join("paper_line.gains.toml")).unwrap();
    toml::from_str::<synth::gains::GainsFile>(&gains).expect("the gains file parses");
}

/// Item 5: rates, durations and tolerances whose run cannot finish are refused up front.
#[test]
fn runs_that_cannot_finish_are_refused() {
    let line = spec("paper_line.toml");
    for rate in ["1e9", "1e300", "1e-300"] {
        let run = synth(&["simulate", s(&line), "--rate", rate]);
        assert_eq!(run.code, exit::USAGE, "--rate {rate}: {}", run.stderr);
        assert!(run.stderr.contains("--rate"), "{}", run.stderr);
        assert!(
            !run.stderr.contains("0000000000"),
            "long number: {}",
            run.stderr
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let long = temp_spec(
        &dir,
        "long.toml",
        &paper_line_with("duration = 100.0", "duration = 1e9"),
    );
    let run = synth(&["simulate", s(&long), "--rate", "40"]);
    assert_eq!(run.code, exit::USAGE, "{}", run.stderr);
    assert!(run.stderr.contains("controller ticks"), "{}", run.stderr);
    let tight = temp_spec(
        &dir,
        "tight.toml",
        &paper_line_with("rtol = 1e-3", "rtol = 1e-300"),
    );
    let run = synth(&["check", s(&tight)]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(run.stderr.contains("simulation.rtol"), "{}", run.stderr);
}

/// Item 5: an early stop reports the work done, not "0 steps".
#[test]
fn early_stops_report_their_steps() {
    let run = simulate_line(
        &root().join("specs/gains/paper_printed_line.gains.toml"),
        &["--json"],
    );
    assert_eq!(run.code, exit::SIM_STOPPED, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert!(v["steps"].as_u64().unwrap() > 10, "{v}");
    assert!(v["evaluations"].as_u64().unwrap() > 10, "{v}");
    // The stop is at an accepted state, where the tendon reaches zero, not at a trial stage.
    assert!(v["t_end"].as_f64().unwrap() > 41.0, "{v}");
}

/// Item 5: the CSV is streamed, complete, and the trajectory kept in memory is bounded.
#[test]
fn csv_is_streamed_and_memory_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let run = simulate_line(&own(), &["--rate", "2000", "--csv", s(&csv)]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert!(rows > synth::sim::MAX_RECORDED, "{rows} rows");
    let setup = {
        let sp = synth::spec::Spec::load(&spec("paper_line.toml")).unwrap();
        let mut s = synth::sim::Setup::from_spec(&sp);
        s.timing = synth::sim::Timing::Sampled { rate: 2000.0 };
        s.record = true;
        (s, sp)
    };
    let c = synth::sim::Jacobian::closed(&setup.1);
    let o = synth::sim::simulate(&setup.0, &c).unwrap();
    assert!(o.trajectory.len() <= synth::sim::MAX_RECORDED);
    assert!(o.trajectory.len() > synth::sim::MAX_RECORDED / 4);
}

/// Item 6: problems too large for the machine are refused with the estimate.
#[test]
fn oversized_problems_are_refused_before_they_are_built() {
    let dir = tempfile::tempdir().unwrap();
    let values = |lo: f64, hi: f64, n: usize| -> String {
        let v: Vec<String> = (0..n)
            .map(|i| format!("{:?}", lo + (hi - lo) * i as f64 / (n - 1) as f64))
            .collect();
        format!("values = [{}]", v.join(", "))
    };
    let base = std::fs::read_to_string(spec("paper_line.toml")).unwrap();
    let start = base.find("[fuzzy]").unwrap();
    let end = base.find("[reference]").unwrap();
    let fuzzy = format!(
        "[fuzzy]\nfidelity_grid = 5\n\n[fuzzy.x]\n{}\n\n[fuzzy.y]\n{}\n\n[fuzzy.z]\n{}\n\n",
        values(0.015, 0.075, 8),
        values(-0.075, 0.075, 8),
        values(0.04, 0.14, 8),
    );
    let text = format!("{}{fuzzy}{}", &base[..start], &base[end..]);
    let path = temp_spec(&dir, "big.toml", &text);
    let t = std::time::Instant::now();
    let run = synth(&["solve", s(&path), "--out", s(&dir.path().join("out"))]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(
        run.stderr.contains("too large for this machine") && run.stderr.contains("fuzzy.x/y/z"),
        "{}",
        run.stderr
    );
    assert!(t.elapsed().as_secs() < 20, "refused late");
    assert!(!dir.path().join("out").exists());
    // 20^3 rules: refused by validation.
    let fuzzy = format!(
        "[fuzzy]\nfidelity_grid = 5\n\n[fuzzy.x]\n{}\n\n[fuzzy.y]\n{}\n\n[fuzzy.z]\n{}\n\n",
        values(0.015, 0.075, 20),
        values(-0.075, 0.075, 20),
        values(0.04, 0.14, 20),
    );
    let path = temp_spec(
        &dir,
        "huge.toml",
        &format!("{}{fuzzy}{}", &base[..start], &base[end..]),
    );
    let run = synth(&["check", s(&path)]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(
        run.stderr.contains("expected at most 1024 rules"),
        "{}",
        run.stderr
    );
    // A robust grid whose validation grid would not finish.
    let fw = std::fs::read_to_string(spec("firmware_line.toml")).unwrap();
    let path = temp_spec(
        &dir,
        "grid.toml",
        &fw.replacen("certify_grid = 5", "certify_grid = 201", 1),
    );
    let run = synth(&["check", s(&path)]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(
        run.stderr.contains("synthesis.certify_grid"),
        "{}",
        run.stderr
    );
}

/// Item 6: input files are capped; /dev/zero is not read without end.
#[test]
fn input_size_is_capped() {
    let run = synth(&["check", "/dev/zero"]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(
        run.stderr.contains("at most 1048576 bytes"),
        "{}",
        run.stderr
    );
}

/// Item 7: arrays of the wrong length are located errors, too long as too short.
#[test]
fn wrong_array_lengths_are_errors() {
    for (from, to, field) in [
        (
            "initial = [0.06, 0.06, 0.03]",
            "initial = [0.06, 0.06, 0.03, 99]",
            "reference.initial",
        ),
        (
            "y = [-0.075, 0.075]",
            "y = [-0.075, 0.075, -5]",
            "workspace.y",
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let path = temp_spec(&dir, "bad.toml", &paper_line_with(from, to));
        let run = synth(&["check", s(&path)]);
        assert_eq!(run.code, exit::INVALID_SPEC, "{to}: {}", run.stderr);
        assert!(
            run.stderr.contains(field) && run.stderr.contains("invalid length"),
            "{to}: {}",
            run.stderr
        );
    }
    // A 5-entry gains row.
    let dir = tempfile::tempdir().unwrap();
    let text = own_gains();
    let row = text.lines().find(|l| l.starts_with("point = ")).unwrap();
    let long = text.replacen(row, &row.replacen(']', ", 1.0, 2.0]", 1), 1);
    let path = temp_spec(&dir, "long.gains.toml", &long);
    let run = synth(&["certify", s(&spec("paper_line.toml")), "--gains", s(&path)]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(run.stderr.contains("invalid length 5"), "{}", run.stderr);
}

/// Item 8: a failed write leaves nothing; concurrent solves into one folder keep every
/// module in lib.rs.
#[test]
fn outputs_are_a_set() {
    let dir = tempfile::tempdir().unwrap();
    let code = dir.path().join("code");
    // lib.rs cannot be written (a directory is in its place): the gains file must not appear.
    std::fs::create_dir_all(code.join("lib.rs")).unwrap();
    let run = synth(&[
        "solve",
        s(&spec("paper_line.toml")),
        "--out",
        s(dir.path()),
        "--code",
        s(&code),
    ]);
    assert_eq!(run.code, exit::FAILURE, "{}", run.stderr);
    assert!(!dir.path().join("paper_line.gains.toml").exists());
    assert!(!code.join("paper_line.rs").exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .chain(std::fs::read_dir(&code).unwrap())
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains("synth-tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    // Concurrent solves of different specs into one folder.
    let shared = tempfile::tempdir().unwrap();
    let specs = [
        "paper_line.toml",
        "paper_line_sigma100.toml",
        "prototype_line.toml",
    ];
    std::thread::scope(|scope| {
        for name in specs {
            let out = shared.path().to_path_buf();
            scope.spawn(move || {
                for _ in 0..3 {
                    let run = synth(&["solve", s(&spec(name)), "--out", s(&out)]);
                    assert_eq!(run.code, exit::OK, "{}", run.stderr);
                }
            });
        }
    });
    let lib = std::fs::read_to_string(shared.path().join("lib.rs")).unwrap();
    for m in ["paper_line", "paper_line_sigma100", "prototype_line"] {
        assert!(lib.contains(&format!("pub mod {m};")), "{m} lost: {lib}");
    }
}

/// Item 9: special files are written in place, symlinks through.
#[test]
fn special_files_are_not_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("real.svg");
    std::fs::write(&target, "old").unwrap();
    let link = dir.path().join("link.svg");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let g = own();
    let run = simulate_line(&g, &["--plot", s(&link)]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(std::fs::read_to_string(&target).unwrap().contains("<svg"));
    // /dev/full: the write fails with exit 1 and the device is still a device.
    let run = simulate_line(&g, &["--csv", "/dev/full"]);
    assert_eq!(run.code, exit::FAILURE, "{}", run.stderr);
    assert!(run.stderr.contains("cannot write"), "{}", run.stderr);
    assert!(!std::fs::metadata("/dev/full").unwrap().is_file());
    // /dev/null takes the plot and stays a device.
    let run = simulate_line(&g, &["--plot", "/dev/null"]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
}

/// Item 10: the smaller defects.
#[test]
fn smaller_defects() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["core", "std", "alloc", &"a".repeat(65)] {
        let path = temp_spec(
            &dir,
            "name.toml",
            &paper_line_with("name = \"paper_line\"", &format!("name = \"{name}\"")),
        );
        let run = synth(&["check", s(&path)]);
        assert_eq!(run.code, exit::INVALID_SPEC, "{name}: {}", run.stderr);
        assert!(run.stderr.contains("field `name`"), "{}", run.stderr);
    }
    // A missing spec is an I/O error.
    let run = synth(&["check", "/nonexistent/x.toml"]);
    assert_eq!(run.code, exit::FAILURE);
    // check --json on an invalid spec prints the errors as JSON.
    let path = temp_spec(
        &dir,
        "bad.toml",
        &paper_line_with("sigma1 = 0.1", "sigma1 = -1e300"),
    );
    let run = synth(&["check", s(&path), "--json"]);
    assert_eq!(run.code, exit::INVALID_SPEC);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).expect("JSON on stdout");
    assert_eq!(v["status"], "invalid");
    assert_eq!(v["errors"][0]["field"], "synthesis.sigma1");
    // Numbers in messages in short form.
    assert!(run.stderr.contains("-1e300"), "{}", run.stderr);
    assert!(!run.stderr.contains("00000000000"), "{}", run.stderr);
    // Nonsense that cannot be meant.
    for (from, to, field) in [
        ("widths = [0.0045]", "widths = [1e300]", "fuzzy.x.widths[0]"),
        (
            "tendon_angles_deg = [90.0, 210.0, 330.0]",
            "tendon_angles_deg = [1e300, 210.0, 330.0]",
            "manipulator.tendon_angles_deg[0]",
        ),
    ] {
        let path = temp_spec(&dir, "nonsense.toml", &paper_line_with(from, to));
        let run = synth(&["check", s(&path)]);
        assert_eq!(run.code, exit::INVALID_SPEC, "{to}: {}", run.stderr);
        assert!(run.stderr.contains(field), "{to}: {}", run.stderr);
    }
}

/// Item 8: temporaries a killed solve left behind (its process gone) are removed by the
/// next solve into that folder; a live process's are not touched.
#[test]
fn stale_temporaries_are_cleaned_up() {
    let dir = tempfile::tempdir().unwrap();
    // A pid that is not running: above the kernel's pid_max default range.
    let stale = dir.path().join(".paper_line.rs.p4194999-1a2b-0.synth-tmp");
    let live = dir.path().join(format!(
        ".other.rs.p{}-1a2b-0.synth-tmp",
        std::process::id()
    ));
    std::fs::write(&stale, "half a module").unwrap();
    std::fs::write(&live, "being written").unwrap();
    let run = synth(&["solve", s(&spec("paper_line.toml")), "--out", s(dir.path())]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    assert!(!stale.exists(), "stale temporary left");
    assert!(live.exists(), "a live process's temporary was removed");
}

/// Item 9: a FIFO is written in place (its reader gets the data), never replaced.
#[test]
fn a_fifo_is_written_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("plot.fifo");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo (coreutils) failed");
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let run = simulate_line(&own(), &["--plot", s(&fifo)]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let text = reader.join().unwrap();
    assert!(text.contains("<svg"), "the reader got {} bytes", text.len());
    use std::os::unix::fs::FileTypeExt as _;
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
}

/// Every limit of `specs/README.md` ("Limits") has its message: the ones not tested above.
#[test]
fn every_limit_has_its_message() {
    let dir = tempfile::tempdir().unwrap();
    let check = |name: &str, text: &str| {
        let path = temp_spec(&dir, name, text);
        synth(&["check", s(&path)])
    };
    // A 4-row a_r and d0.
    let ellipse = std::fs::read_to_string(spec("paper_ellipse.toml")).unwrap();
    let run = check(
        "a_r.toml",
        &ellipse.replacen("[0.2, 0.0, -0.1]]", "[0.2, 0.0, -0.1], [1.0, 1.0, 1.0]]", 1),
    );
    assert!(
        run.stderr.contains("reference.a_r") && run.stderr.contains("invalid length 4"),
        "{}",
        run.stderr
    );
    let run = check(
        "d0.toml",
        &paper_line_with("[0.2, 0.2, 0.2]] }", "[0.2, 0.2, 0.2], [0.0, 0.0, 0.0]] }"),
    );
    assert!(run.stderr.contains("invalid length 4"), "{}", run.stderr);
    // Fidelity work: 1024 rules on a 201^3 grid.
    let values = |n: usize, lo: f64, hi: f64| -> String {
        let v: Vec<String> = (0..n)
            .map(|i| format!("{:?}", lo + (hi - lo) * i as f64 / (n - 1) as f64))
            .collect();
        format!("values = [{}]", v.join(", "))
    };
    let base = std::fs::read_to_string(spec("paper_line.toml")).unwrap();
    let (a, b) = (
        base.find("[fuzzy]").unwrap(),
        base.find("[reference]").unwrap(),
    );
    let fuzzy = format!(
        "[fuzzy]\nfidelity_grid = 201\n\n[fuzzy.x]\n{}\n\n[fuzzy.y]\n{}\n\n[fuzzy.z]\n{}\n\n",
        values(16, 0.015, 0.075),
        values(8, -0.075, 0.075),
        values(8, 0.04, 0.14)
    );
    let run = check("work.toml", &format!("{}{fuzzy}{}", &base[..a], &base[b..]));
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(
        run.stderr.contains("fuzzy.fidelity_grid") && run.stderr.contains("rule-weight"),
        "{}",
        run.stderr
    );
    // Sample rates and tolerances outside their ranges.
    for (from, to, field) in [
        (
            "certify_grid = 21",
            "sample_rate_hz = 1e7",
            "synthesis.sample_rate_hz",
        ),
        ("atol = 1e-6", "atol = 5.0", "simulation.atol"),
        ("rtol = 1e-3", "rtol = 2.0", "simulation.rtol"),
    ] {
        let run = check("range.toml", &paper_line_with(from, to));
        assert_eq!(run.code, exit::INVALID_SPEC, "{to}: {}", run.stderr);
        assert!(run.stderr.contains(field), "{to}: {}", run.stderr);
    }
    // certify --grid beyond the grid budget.
    let run = synth(&[
        "certify",
        s(&spec("paper_line.toml")),
        "--gains",
        s(&own()),
        "--grid",
        "300",
    ]);
    assert_eq!(run.code, exit::USAGE, "{}", run.stderr);
    assert!(run.stderr.contains("--grid"), "{}", run.stderr);
}

/// `synth check` reports the plan `synth solve` is judged by: with `robust = "proved"`
/// every refinement round counted at its own size (each adds at most 16 points per
/// model-error vertex), and a plan over the limit refused by both with one message.
#[test]
fn check_and_solve_judge_the_same_plan() {
    let check = |path: &std::path::Path| -> serde_json::Value {
        let run = synth(&["check", s(path), "--json"]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        serde_json::from_str(&run.stdout).unwrap()
    };
    let fw = synth::spec::Spec::load(&spec("firmware_line.toml")).unwrap();
    let (size, solves, plan) = synth::synthesis::solve_plan(&fw);
    assert_eq!(solves, synth::refine::MAX_ROUNDS);
    let last = synth::budget::solve_estimate(&size, 1).seconds;
    assert!(
        plan.seconds > last && plan.seconds < solves as f64 * last,
        "{} s against {last} s for the last round",
        plan.seconds
    );
    let j = check(&spec("firmware_line.toml"));
    assert_eq!(j["lmi"]["solves"].as_u64(), Some(solves as u64));
    assert_eq!(j["lmi"]["estimated_seconds"].as_f64(), Some(plan.seconds));
    assert!(j["lmi"]["refused"].is_null());
    // firmware_line_pi (integral action, robust = "proved") on a 5^3 grid, not its 4^3: over
    // the limit.
    let dir = tempfile::tempdir().unwrap();
    let pi = std::fs::read_to_string(spec("firmware_line_pi.toml")).unwrap();
    assert!(check(&spec("firmware_line_pi.toml"))["lmi"]["refused"].is_null());
    let pi = pi.replacen("certify_grid = 4", "certify_grid = 5", 1);
    let path = temp_spec(&dir, "pi.toml", &pi);
    let refused = check(&path)["lmi"]["refused"]
        .as_str()
        .expect("refused")
        .to_string();
    assert!(refused.contains("8 solve(s)"), "{refused}");
    let run = synth(&["solve", s(&path), "--out", s(&dir.path().join("out"))]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(run.stderr.contains(&refused), "{}", run.stderr);
    assert!(!dir.path().join("out").exists());
}
