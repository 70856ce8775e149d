//! Fuzz-style test of the whole command line, in process: mutations of the shipped specs
//! and gains files (numbers to NaN, infinities, huge and tiny values; arrays lengthened
//! and shortened; tables dropped; bytes flipped) go through `check`, `solve`, `certify`
//! and `simulate`. Never a panic, never a write outside the given output folder, and never
//! "certified" for gains that the independent check, run here from the spec's own levels,
//! rejects. A seeded generator makes every case reproducible (the failing seed is printed).

use std::path::{Path, PathBuf};

use arcsynth_tests::{root, synth};
use synth::exit;

use arcsynth_tests::{SplitMix as Rng, number_spans as numbers};

const NUMBERS: &[&str] = &[
    "nan", "inf", "-inf", "1e300", "-1e300", "1e-300", "0", "-0.0", "5e-324", "1e9", "-1", "0.5",
    "3",
];

/// One mutation of `text`.
fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut t = text.to_string();
    for _ in 0..1 + rng.below(3) {
        match rng.below(6) {
            0 | 1 => {
                let spans = numbers(&t);
                if spans.is_empty() {
                    continue;
                }
                let (a, b) = spans[rng.below(spans.len())];
                let v = NUMBERS[rng.below(NUMBERS.len())];
                t.replace_range(a..b, v);
            }
            2 => {
                // Lengthen or shorten an array.
                let closes: Vec<usize> = t.match_indices(']').map(|(i, _)| i).collect();
                if closes.is_empty() {
                    continue;
                }
                let at = closes[rng.below(closes.len())];
                if rng.below(2) == 0 {
                    t.insert_str(at, ", 0.5");
                } else if let Some(comma) = t[..at].rfind(',')
                    && !t[comma..at].contains('\n')
                    && !t[comma..at].contains('[')
                {
                    t.replace_range(comma..at, "");
                }
            }
            3 => {
                // Drop a table.
                let heads: Vec<usize> = t.match_indices("\n[").map(|(i, _)| i + 1).collect();
                if heads.is_empty() {
                    continue;
                }
                let k = rng.below(heads.len());
                let end = heads.get(k + 1).copied().unwrap_or(t.len());
                t.replace_range(heads[k]..end, "");
            }
            4 => {
                // Flip a byte (kept valid UTF-8 by flipping ASCII only).
                let bytes: Vec<usize> = t
                    .char_indices()
                    .filter(|(_, c)| c.is_ascii())
                    .map(|(i, _)| i)
                    .collect();
                let i = bytes[rng.below(bytes.len())];
                let c = (t.as_bytes()[i] ^ (1 << rng.below(7))) & 0x7f;
                t.replace_range(i..=i, &char::from(c).to_string());
            }
            _ => {
                // Delete a line.
                let lines: Vec<&str> = t.lines().collect();
                let k = rng.below(lines.len());
                t = lines
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, l)| *l)
                    .collect::<Vec<_>>()
                    .join("\n");
            }
        }
    }
    t
}

/// Every file under `dir`, with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name().is_some_and(|n| n != ".synth.lock") {
                out.push((p.clone(), std::fs::read(&p).unwrap_or_default()));
            }
        }
    }
    out.sort();
    out
}

/// Runs `args`, failing on a panic.
fn run_caught(args: &[&str], seed: u64) -> arcsynth_tests::Run {
    std::panic::catch_unwind(|| synth(args))
        .unwrap_or_else(|_| panic!("seed {seed}: synth {args:?} panicked"))
}

/// The independent check with the spec's own levels: `certify`'s "certified" must agree.
fn independently_certified(spec: &Path, gains: &Path, x: &serde_json::Value) -> bool {
    let Ok(spec) = synth::spec::Spec::load(spec) else {
        return false;
    };
    let Ok(file) = synth::gains::GainsFile::load_for(gains, &spec) else {
        return false;
    };
    let Ok(x) = serde_json::from_value::<synth::dense::Dense>(x.clone()) else {
        return false;
    };
    let claimed = file.certificate.as_ref().and_then(|c| c.decay_rate);
    let problem = synth::synthesis::judged_problem(&spec, claimed);
    synth::verify::verify(&problem, &x, &file.f(), &file.k(), &file.g()).certified
}

/// Runs one case; returns the command and its exit code.
fn one_case(seed: u64, base_specs: &[(String, String, Vec<String>)]) -> (&'static str, i32) {
    let mut rng = Rng(seed);
    let work = tempfile::tempdir().unwrap();
    let inputs = work.path().join("in");
    let out = work.path().join("out");
    std::fs::create_dir_all(&inputs).unwrap();
    let (name, text, gains_files) = &base_specs[rng.below(base_specs.len())];
    let gains = &gains_files[rng.below(gains_files.len())];
    let spec_text = if rng.below(3) == 0 {
        text.clone()
    } else {
        mutate(text, &mut rng)
    };
    let spec = inputs.join(name);
    std::fs::write(&spec, &spec_text).unwrap();
    let gains_text = if rng.below(2) == 0 {
        mutate(gains, &mut rng)
    } else {
        gains.clone()
    };
    let gains_path = inputs.join("g.gains.toml");
    std::fs::write(&gains_path, &gains_text).unwrap();
    let before = snapshot(&inputs);
    let sp = spec.to_str().unwrap();
    let gp = gains_path.to_str().unwrap();
    let op = out.to_str().unwrap();
    let csv = out.join("run.csv");
    let outcome = match rng.below(4) {
        0 => ("check", run_caught(&["check", sp], seed).code),
        1 => ("solve", run_caught(&["solve", sp, "--out", op], seed).code),
        2 => {
            let r = run_caught(&["certify", sp, "--gains", gp, "--json"], seed);
            if r.code == exit::OK {
                let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
                assert!(
                    independently_certified(&spec, &gains_path, &v["X"]),
                    "seed {seed}: certified, but the independent check rejects it\n{spec_text}\n{gains_text}"
                );
            }
            ("certify", r.code)
        }
        _ => {
            let rate = ["10", "40", "1e9", "0"][rng.below(4)];
            let mut args = vec!["simulate", sp, "--gains", gp, "--rate", rate];
            let c = csv.to_str().unwrap();
            if rng.below(2) == 0 {
                args.extend(["--csv", c]);
            }
            ("simulate", run_caught(&args, seed).code)
        }
    };
    assert_eq!(
        before,
        snapshot(&inputs),
        "seed {seed}: an input was written"
    );
    let stray: Vec<_> = std::fs::read_dir(work.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .filter(|n| n != "in" && n != "out")
        .collect();
    assert!(stray.is_empty(), "seed {seed}: wrote {stray:?}");
    outcome
}

/// A base spec with gains files for it: its own design, solved here, without the spec hash
/// (so that mutated specs of the same name and rules are judged, not only refused for the
/// hash), and for the line the paper's printed gains.
fn base_case(name: &str) -> (String, String, Vec<String>) {
    let t = std::fs::read_to_string(root().join("specs").join(name)).unwrap();
    // A coarse fidelity grid keeps each case cheap; mutations may still change it.
    let t = t.replacen("fidelity_grid = 41", "fidelity_grid = 5", 1);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, &t).unwrap();
    let out = dir.path().to_str().unwrap();
    let r = synth(&["solve", path.to_str().unwrap(), "--out", out, "--no-code"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let stem = name.trim_end_matches(".toml");
    let own: Vec<String> = std::fs::read_to_string(dir.path().join(format!("{stem}.gains.toml")))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("spec_sha256"))
        .map(str::to_string)
        .collect();
    let mut gains = vec![own.join("\n")];
    if name == "paper_line.toml" {
        for g in ["paper_printed_line", "paper_printed_line_f6_fixed"] {
            let p = root().join(format!("specs/gains/{g}.gains.toml"));
            gains.push(std::fs::read_to_string(p).unwrap());
        }
    }
    (name.to_string(), t, gains)
}

#[test]
fn mutated_inputs_never_panic_write_elsewhere_or_forge_a_certificate() {
    let specs: Vec<(String, String, Vec<String>)> = [
        "paper_line.toml",
        "paper_ellipse.toml",
        "paper_linear_ellipse.toml",
    ]
    .iter()
    .map(|n| base_case(n))
    .collect();
    let cases: u64 = std::env::var("ARCSYNTH_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000);
    // Two workers (the CI machine's cores), seeds interleaved.
    let mut tally: std::collections::BTreeMap<(&str, i32), usize> = Default::default();
    let results: Vec<Vec<(&str, i32)>> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..2u64)
            .map(|w| {
                let specs = &specs;
                scope.spawn(move || {
                    (w..cases)
                        .step_by(2)
                        .map(|seed| one_case(seed, specs))
                        .collect()
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|h| h.join().expect("a fuzz worker failed"))
            .collect()
    });
    for outcome in results.into_iter().flatten() {
        *tally.entry(outcome).or_default() += 1;
    }
    eprintln!("{cases} cases, (command, exit code): count\n{tally:#?}");
    // The mutations must leave enough inputs valid for the commands to do real work.
    for cmd in ["check", "solve", "certify", "simulate"] {
        let ok = tally.get(&(cmd, exit::OK)).copied().unwrap_or(0);
        assert!(
            ok * 20 >= cases as usize / 4,
            "{cmd}: only {ok} successful runs: {tally:?}"
        );
    }
}
