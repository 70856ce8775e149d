//! `synth simulate --csv/--plot` and `synth compare --plot` of an arm given by `[[section]]`
//! (docs/simulation.md, "An arm's runs"): the CSV holds one row per control tick with every
//! section's end, the reference, the tendon lengths and the motors' speeds, and agrees with
//! the run's own indices; the figure draws every section's end and every tendon; the outputs
//! are deterministic, refuse to replace an input and are written whole or not at all.

use arcsynth_tests::{root, spec, synth};
use synth::exit;

fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

/// The shipped gains file of `name`.
fn gains(name: &str) -> std::path::PathBuf {
    root().join(format!("generated/gains/{name}.gains.toml"))
}

/// `synth simulate specs/NAME.toml --gains ... --json EXTRA...`: the run's JSON.
fn simulate(name: &str, extra: &[&str]) -> serde_json::Value {
    let path = spec(&format!("{name}.toml"));
    let g = gains(name);
    let mut args = vec!["simulate", s(&path), "--gains", s(&g), "--json"];
    args.extend_from_slice(extra);
    let run = synth(&args);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    serde_json::from_str(&run.stdout).unwrap()
}

/// The CSV's header and rows of numbers.
fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn the_csv_of_a_two_section_run_is_its_ticks() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let v = simulate("two_section_line", &["--csv", s(&csv)]);
    let run = &v["runs"][0];
    let (header, rows) = read_csv(&csv);
    let expected: Vec<String> = "t,x1,y1,z1,x2,y2,z2,x1_r,y1_r,z1_r,x2_r,y2_r,z2_r"
        .split(',')
        .map(String::from)
        .chain((1..=6).map(|k| format!("u{k}")))
        .chain((1..=6).map(|k| format!("du{k}")))
        .collect();
    assert_eq!(header, expected);
    assert_eq!(rows.len() as u64, run["ticks"].as_u64().unwrap());
    assert!(rows.iter().all(|r| r.len() == header.len()));
    // The start: the spec's [simulation].initial against [reference].initial.
    let text = std::fs::read_to_string(spec("two_section_line.toml")).unwrap();
    let spec = synth::spec::ArmSpec::parse(&spec("two_section_line.toml"), text).unwrap();
    assert_eq!(rows[0][0], 0.0);
    assert_eq!(rows[0][1..7], spec.simulation.initial[..]);
    assert_eq!(rows[0][7..13], spec.reference.initial[..]);
    // The run's indices from the rows: the largest error and the IAE at the ticks, and the
    // largest motor speed, to the CSV's 17 digits.
    let period = 1.0 / 40.0;
    let error = |r: &Vec<f64>| {
        (1..7)
            .map(|i| (r[i] - r[i + 6]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let max_error = rows.iter().map(error).fold(0.0, f64::max);
    let iae: f64 = rows.iter().map(|r| error(r) * period).sum();
    let max_speed = (rows.iter().flat_map(|r| &r[19..25])).fold(0.0f64, |m, v| m.max(v.abs()));
    let close = |a: f64, b: &serde_json::Value| (a - b.as_f64().unwrap()).abs() <= 1e-12 * a;
    assert!(close(max_error, &run["max_error"]), "{max_error} {run}");
    assert!(close(iae, &run["iae"]), "{iae} {run}");
    assert!(close(max_speed, &run["max_speed"]), "{max_speed} {run}");
    // Ticks a period apart; the lengths are those of the arm at each row's ends.
    assert!(
        rows.windows(2)
            .all(|w| (w[1][0] - w[0][0] - period).abs() < 1e-12)
    );
    for r in rows.iter().step_by(100) {
        let lengths = spec.model.arm.tendon_lengths(&r[1..7]).unwrap();
        for (a, b) in lengths.iter().zip(&r[13..19]) {
            assert!((a - b).abs() <= 1e-15, "{lengths:?} {r:?}");
        }
    }
}

#[test]
fn four_tendons_give_four_columns_each() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    simulate(
        "catheter4",
        &["--controller", "jacobian-closed", "--csv", s(&csv)],
    );
    let (header, rows) = read_csv(&csv);
    assert_eq!(header.len(), 1 + 3 + 3 + 4 + 4, "{header:?}");
    assert_eq!(
        &header[7..],
        ["u1", "u2", "u3", "u4", "du1", "du2", "du3", "du4"]
    );
    // The baseline's speeds are consistent: u1 + u3 = u2 + u4 to rounding.
    for r in &rows {
        let du = &r[11..15];
        let largest = du.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            (du[0] + du[2] - du[1] - du[3]).abs() <= 1e-9 * largest.max(1e-12),
            "{r:?}"
        );
    }
}

#[test]
fn the_figures_draw_every_end_and_tendon_and_are_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let spec_path = spec("two_section_line.toml");
    let g = gains("two_section_line");
    let figure = |name: &str, command: &str| {
        let out = dir.path().join(name);
        let flag = if command == "simulate" {
            "--gains"
        } else {
            "--design"
        };
        let run = synth(&[command, s(&spec_path), flag, s(&g), "--plot", s(&out)]);
        assert_eq!(run.code, exit::OK, "{}", run.stderr);
        std::fs::read_to_string(out).unwrap()
    };
    let one = figure("one.svg", "simulate");
    assert_eq!(one, figure("again.svg", "simulate"), "not deterministic");
    // Two ends in each path panel, their two references dashed, the error, six tendons.
    assert_eq!(one.matches("<polyline").count(), 2 * 2 + 2 * 2 + 1 + 6);
    assert_eq!(one.matches("stroke-dasharray").count(), 2 * 2 + 5);
    assert!(one.contains("section ends' paths, xy plane"));
    assert!(one.contains("two_section_line: fuzzy"));
    let all = figure("all.svg", "compare");
    // Three laws: 3 x (2 + 2) paths, the references, 3 errors and 3 x 6 tendons.
    assert_eq!(all.matches("<polyline").count(), 3 * 4 + 4 + 3 + 3 * 6);
    for law in ["fuzzy", "jacobian-closed", "jacobian-open"] {
        assert!(all.contains(&format!(">{law}</text>")), "{law}");
    }
}

#[test]
fn the_outputs_refuse_an_input_and_a_failed_write_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let spec_path = dir.path().join("two_section_line.toml");
    std::fs::copy(spec("two_section_line.toml"), &spec_path).unwrap();
    let gains = gains("two_section_line");
    let before = std::fs::read(&spec_path).unwrap();
    let sp = s(&spec_path);
    let gp = s(&gains);
    for args in [
        vec!["simulate", sp, "--gains", gp, "--csv", sp],
        vec!["simulate", sp, "--gains", gp, "--plot", sp],
        vec!["compare", sp, "--design", gp, "--plot", sp],
    ] {
        let run = synth(&args);
        assert_eq!(run.code, exit::USAGE, "{args:?}: {}", run.stderr);
        assert!(run.stderr.contains("it is the input"), "{}", run.stderr);
        assert_eq!(std::fs::read(&spec_path).unwrap(), before, "{args:?}");
    }
    // A CSV whose write fails: exit 1, and the device stays a device.
    let run = synth(&["simulate", sp, "--gains", gp, "--csv", "/dev/full"]);
    assert_eq!(run.code, exit::FAILURE, "{}", run.stderr);
    assert!(run.stderr.contains("cannot write"), "{}", run.stderr);
    // A run refused for a flag writes nothing.
    let csv = dir.path().join("run.csv");
    let run = synth(&[
        "simulate",
        sp,
        "--gains",
        gp,
        "--rate",
        "10",
        "--csv",
        s(&csv),
    ]);
    assert_eq!(run.code, exit::USAGE, "{}", run.stderr);
    assert!(!csv.exists());
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "stray files: {names:?}");
}

#[test]
fn compare_runs_more_designs_of_the_arms_own_spec() {
    let dir = tempfile::tempdir().unwrap();
    let spec_path = spec("two_section_line.toml");
    let copy = dir.path().join("copy.gains.toml");
    std::fs::copy(gains("two_section_line"), &copy).unwrap();
    let svg = dir.path().join("all.svg");
    let run = synth(&[
        "compare",
        s(&spec_path),
        "--design",
        s(&gains("two_section_line")),
        "--gains",
        s(&copy),
        "--json",
        "--plot",
        s(&svg),
    ]);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let runs = v["runs"].as_array().unwrap();
    let names: Vec<&str> = runs
        .iter()
        .map(|r| r["controller"].as_str().unwrap())
        .collect();
    let extra = format!("fuzzy ({})", copy.display());
    assert_eq!(names, ["fuzzy", &extra, "jacobian-closed", "jacobian-open"]);
    // The same gains from another file run the same, number for number.
    assert_eq!(runs[0]["final_error"], runs[1]["final_error"]);
    assert_eq!(runs[0]["iae"], runs[1]["iae"]);
    // Four laws in the figure: 4 x (2 + 2) paths, the references, 4 errors, 4 x 6 tendons.
    let figure = std::fs::read_to_string(&svg).unwrap();
    assert_eq!(figure.matches("<polyline").count(), 4 * 4 + 4 + 4 + 4 * 6);
    // Gains of another spec are refused at their field.
    let other = gains("catheter4");
    let run = synth(&[
        "compare",
        s(&spec_path),
        "--design",
        s(&gains("two_section_line")),
        "--gains",
        s(&other),
    ]);
    assert_eq!(run.code, exit::INVALID_SPEC, "{}", run.stderr);
    assert!(run.stderr.contains("design.spec_name"), "{}", run.stderr);
}

#[test]
fn compare_runs_another_specs_design_on_the_same_plant_only() {
    let slow = spec("two_section_line_slow.toml");
    let line = spec("two_section_line.toml");
    let (sg, lg) = (gains("two_section_line_slow"), gains("two_section_line"));
    let with = |extra: &[&str]| {
        let mut args = vec!["compare", s(&slow), "--design", s(&sg), "--with", s(&line)];
        args.extend(["--with-gains", s(&lg), "--json"]);
        args.extend_from_slice(extra);
        synth(&args)
    };
    // two_section_line_slow's [simulation] has a 7-Hz mode, two_section_line's none.
    let run = with(&[]);
    assert_eq!(run.code, exit::USAGE, "{}", run.stderr);
    assert!(
        run.stderr.contains("a different [simulation]"),
        "{}",
        run.stderr
    );
    // With the same dynamics from the flags, both designs run on the 7-Hz arm: the slow one
    // holds, the fast one is thrown off, each as its own compare has it.
    let flags = ["--mode-frequency", "7", "--mode-damping", "0.27"];
    let run = with(&flags);
    assert_eq!(run.code, exit::OK, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let runs = v["runs"].as_array().unwrap();
    let expected = format!("fuzzy ({})", lg.display());
    assert_eq!(runs[1]["controller"], expected.as_str());
    let alone = synth(&[
        "compare",
        s(&line),
        "--design",
        s(&lg),
        "--json",
        flags[0],
        flags[1],
        flags[2],
        flags[3],
    ]);
    let alone: serde_json::Value = serde_json::from_str(&alone.stdout).unwrap();
    assert_eq!(runs[1]["iae"], alone["runs"][0]["iae"]);
    assert!(runs[0]["max_error"].as_f64().unwrap() < 4.25e-3);
    assert!(runs[1]["max_error"].as_f64().unwrap() > 0.1);
    // Another arm, or a spec of one section, is refused at the flag.
    for other in ["catheter4.toml", "paper_line.toml"] {
        let o = spec(other);
        let run = synth(&["compare", s(&slow), "--design", s(&sg), "--with", s(&o)]);
        assert_eq!(run.code, exit::USAGE, "{other}: {}", run.stderr);
    }
}
