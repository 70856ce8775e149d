//! Helpers for arcsynth's end-to-end tests: run the `synth` command line in-process and
//! find the repository's files.

use std::path::{Path, PathBuf};

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// A shipped spec, by file name.
pub fn spec(name: &str) -> PathBuf {
    root().join("specs").join(name)
}

/// Every shipped spec of one section of three tendons (`Spec` reads it), sorted.
pub fn shipped_specs() -> Vec<PathBuf> {
    all_specs().into_iter().filter(|p| !is_arm(p)).collect()
}

/// The shipped specs of arms given by `[[section]]` (`specs/*.toml` that `ArmSpec` reads),
/// sorted.
pub fn shipped_arm_specs() -> Vec<PathBuf> {
    all_specs().into_iter().filter(|p| is_arm(p)).collect()
}

fn is_arm(p: &Path) -> bool {
    synth::spec::arm::has_sections(&std::fs::read_to_string(p).expect("readable spec"))
}

fn all_specs() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("specs"))
        .expect("specs/ exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

/// What one run of `synth` gave.
#[derive(Debug)]
pub struct Run {
    /// Exit code.
    pub code: i32,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

/// Runs `synth ARGS...` in-process.
pub fn synth(args: &[&str]) -> Run {
    let mut out = Vec::new();
    let mut err = Vec::new();
    let argv = std::iter::once("synth").chain(args.iter().copied());
    let code = synth::cli::run(argv, &mut out, &mut err);
    Run {
        code,
        stdout: String::from_utf8(out).expect("utf-8 stdout"),
        stderr: String::from_utf8(err).expect("utf-8 stderr"),
    }
}

/// `synth simulate SPEC --json EXTRA...` of shipped spec `name` (without `.toml`) with its
/// shipped gains; the run must end (exit 0) or stop early (exit 7), and its JSON is returned.
pub fn simulate_shipped(name: &str, extra: &[&str]) -> serde_json::Value {
    let path = spec(&format!("{name}.toml"));
    let gains = root().join(format!("generated/gains/{name}.gains.toml"));
    let (path, gains) = (path.to_string_lossy(), gains.to_string_lossy());
    let mut args = vec!["simulate", &path, "--gains", &gains, "--json"];
    args.extend_from_slice(extra);
    let run = synth(&args);
    assert!(
        run.code == synth::exit::OK || run.code == synth::exit::SIM_STOPPED,
        "{}",
        run.stderr
    );
    serde_json::from_str(&run.stdout).expect("simulate --json gives JSON")
}

/// The paper's line spec with `from` replaced by `to` (exactly once), for bad-input tests.
pub fn paper_line_with(from: &str, to: &str) -> String {
    let src = std::fs::read_to_string(spec("paper_line.toml")).expect("paper_line.toml");
    assert_eq!(
        src.matches(from).count(),
        1,
        "`{from}` must occur exactly once in paper_line.toml"
    );
    src.replacen(from, to, 1)
}

/// `paper_line`'s arm, workspace, memberships, reference and levels written as one
/// `[[section]]` of three tendons (specs/README.md, "Any arm").
pub const PAPER_LINE_SECTION: &str = r#"name = "paper_line_section"

[[section]]
d = 0.005
tendon_angles_deg = [90.0, 210.0, 330.0]
workspace = { x = [0.015, 0.075], y = [-0.075, 0.075], z = [0.015, 0.15] }
fuzzy = { x = { values = [0.015, 0.075], breaks = [0.045], widths = [0.0045] }, y = { values = [-0.075, 0.0, 0.075], breaks = [-0.03, 0.03], widths = [0.0075, 0.0075] }, z = { values = [0.075] } }

[reference]
b_r = [[-0.0005], [-0.002], [0.00175]]
initial = [0.06, 0.06, 0.03]
schedule = [{ from = 0.0, r = [1.0] }, { from = 60.0, r = [0.0] }]

[synthesis]
sigma1 = 0.1
sigma2 = 0.1
"#;

/// Writes `text` to a fresh file in a fresh temporary directory; returns the file.
pub fn temp_spec(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).expect("write temp spec");
    p
}

/// B1..B6 as printed in eq. (19).
pub const PRINTED_B: [[[f64; 3]; 3]; 6] = [
    [
        [-0.50, 5.77, -5.15],
        [-3.91, 2.11, 1.17],
        [-6.15, 2.29, 4.49],
    ],
    [
        [0.06, 4.34, -4.21],
        [-5.07, 2.53, 2.53],
        [0.32, -0.83, 1.48],
    ],
    [
        [-0.50, -5.15, 5.77],
        [3.91, -1.17, -2.11],
        [-6.15, 4.49, 2.29],
    ],
    [
        [-2.24, 5.70, -2.96],
        [-5.16, 4.42, 0.26],
        [-6.04, -2.11, 8.64],
    ],
    [
        [0.21, 3.36, -2.93],
        [-6.37, 3.18, 3.18],
        [0.21, -5.30, 5.73],
    ],
    [
        [2.57, 3.29, -5.37],
        [-4.84, 0.58, 4.74],
        [6.37, -8.31, 2.43],
    ],
];

/// SplitMix64: a fixed, seedable sequence, so that a failing case reproduces from its seed.
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A number in `0..n` (0 for `n = 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

/// Byte ranges of every number in a TOML text (digits with an optional sign, point and
/// exponent, not part of a name).
pub fn number_spans(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let start_ok = (b[i].is_ascii_digit() || b[i] == b'-')
            && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != b'_');
        if start_ok {
            let mut j = i + 1;
            while j < b.len()
                && (b[j].is_ascii_digit() || matches!(b[j], b'.' | b'e' | b'E' | b'-' | b'+'))
            {
                j += 1;
            }
            if b[i..j].iter().any(u8::is_ascii_digit) {
                spans.push((i, j));
            }
            i = j;
        } else {
            i += 1;
        }
    }
    spans
}

/// `synth compare specs/paper_line.toml` with the shipped design and the paper's printed
/// gains (F6 corrected), as JSON; panics unless it exits 0.
pub fn compare_line_json() -> serde_json::Value {
    let design = root().join("generated/gains/paper_line.gains.toml");
    let printed = root().join("specs/gains/paper_printed_line_f6_fixed.gains.toml");
    let run = synth(&[
        "compare",
        spec("paper_line.toml").to_str().expect("utf-8 path"),
        "--design",
        design.to_str().expect("utf-8 path"),
        "--gains",
        printed.to_str().expect("utf-8 path"),
        "--json",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    serde_json::from_str(&run.stdout).expect("JSON")
}

/// `examples/arms/two_section.toml` with a third section of four tendons (ten tendons for
/// nine task variables) and two premises in y per section: eight rules.
pub fn three_section_arm() -> String {
    let premises = "fuzzy = { x = { values = [0.0375] }, y = { values = [-0.02, 0.02] }, z = { values = [0.075] } }";
    std::fs::read_to_string(root().join("examples/arms/two_section.toml"))
        .unwrap()
        .replace(
            "fuzzy = { x = { values = [0.015, 0.06] }, y = { values = [-0.05, 0.0, 0.05] }, z = { values = [0.075] } }",
            premises,
        )
        .replace(
            "[reference]",
            &format!("[[section]]\nd = 0.003\ntendon_angles_deg = [0.0, 90.0, 180.0, 270.0]\nworkspace = {{ x = [0.015, 0.06], y = [-0.05, 0.05], z = [0.05, 0.1] }}\n{premises}\n\n[reference]"),
        )
        .replace("b_r = [[0.0], [0.0], [0.0], [0.0], [0.0], [0.0]]", "b_r = [[0.0], [0.0], [0.0], [0.0], [0.0], [0.0], [0.0], [0.0], [0.0]]")
        // Every end at (0.03, 0, 0.075) in the frame of its base.
        .replace(
            "0.10862068965517241]",
            "0.10862068965517241, 0.17982164090368608, 0.0, 0.08231272294887038]",
        )
        .replace("max_tendon_speed = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3]", "max_tendon_speed = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]")
        .replace("name = \"two_section\"", "name = \"three_section\"")
}
