//! No accepted field is silently ignored (hardening issue, item 6): every field that
//! `specs/README.md` documents is fed to `synth` in a context where it can act, and changing
//! it must change what the user sees (the fuzzy model `synth check` prints, the gains file,
//! the generated modules, the solve's report or exit code, or the simulated indices of
//! `synth compare`), or the spec must be refused. The list of fields is read from the
//! README's tables, so a field documented without a case here fails the test.

use std::collections::BTreeMap;
use std::path::Path;

use arcsynth_tests::{spec, synth};
use synth::exit;

/// One edit of the spec's TOML: a dotted path and its new value (TOML), or `None` to remove.
type Edit = (&'static str, Option<&'static str>);

/// What a field must do when `change` is applied on top of `context`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Expect {
    /// Both specs are accepted and something the user sees differs.
    Changes,
    /// The context is accepted, the changed spec is refused as invalid (exit 3).
    Refused,
}

struct Case {
    /// The field as `specs/README.md` documents it: `section.field`.
    field: &'static str,
    context: &'static [Edit],
    change: &'static [Edit],
    expect: Expect,
}

use Expect::{Changes, Refused};

/// A context in which the sensor and actuator imperfections act: a sampled-data run.
const SAMPLED: &[Edit] = &[("synthesis.sample_rate_hz", Some("40.0"))];
/// A context with a bending mode of the arm.
const MODE: &[Edit] = &[
    ("manipulator.dynamics.frequency_hz", Some("20.0")),
    ("manipulator.dynamics.damping_ratio", Some("0.3")),
];
/// A context with a certificate with the arm's bending mode (a range `paper_line`'s loop
/// holds in one cell, so that each case is one small solve).
const MODE_CERTIFICATE: &[Edit] = &[
    ("synthesis.mode.frequency_hz", Some("[30.0, 40.0]")),
    ("synthesis.mode.damping_ratio", Some("[0.5, 1.0]")),
];
/// The same at a sample rate.
const MODE_SAMPLED: &[Edit] = &[
    ("synthesis.sample_rate_hz", Some("200.0")),
    ("synthesis.mode.frequency_hz", Some("[30.0, 40.0]")),
    ("synthesis.mode.damping_ratio", Some("[0.5, 1.0]")),
];
/// A context with an ellipsoid of initial errors (A_r = 0 needs a decay rate for it).
const ELLIPSOID: &[Edit] = &[
    ("synthesis.decay_rate", Some("0.1")),
    ("synthesis.max_initial_error", Some("0.01")),
];
const PROVE: &[Edit] = &[
    ("synthesis.prove", Some("true")),
    ("synthesis.prove_boxes", Some("1500")),
];
/// Eqs. (22)-(24) as printed, with the label swap of docs/conventions.md erratum 2.
const LITERAL_Y: &str = "{ values = [-0.075, 0.0, 0.075], terms = [\
    { fall = { at = -0.03, width = 0.0075 } }, { rise = { at = 0.03, width = 0.0075 } },\
    { rise = { at = -0.03, width = 0.0075 }, fall = { at = 0.03, width = 0.0075 } }] }";
const TERMS_Y: &str = "{ values = [-0.075, 0.0, 0.075], terms = [\
    { fall = { at = -0.03, width = 0.0075 } },\
    { rise = { at = -0.03, width = 0.0075 }, fall = { at = 0.03, width = 0.0075 } },\
    { rise = { at = 0.03, width = 0.0075 } }] }";
const TERMS_Y_WIDER: &str = "{ values = [-0.075, 0.0, 0.075], terms = [\
    { fall = { at = -0.03, width = 0.0075 } },\
    { rise = { at = -0.03, width = 0.0075 }, fall = { at = 0.03, width = 0.01 } },\
    { rise = { at = 0.03, width = 0.01 } }] }";
const VERTICES: &str = "[[[0.3, 0.3, 0.3], [0.3, 0.3, 0.3], [0.3, 0.3, 0.3]], \
    [[-0.3, 0.0, 0.0], [0.0, -0.3, 0.0], [0.0, 0.0, -0.3]]]";

/// A case, as a `const`.
const fn case(
    field: &'static str,
    context: &'static [Edit],
    change: &'static [Edit],
    expect: Expect,
) -> Case {
    Case {
        field,
        context,
        change,
        expect,
    }
}

/// One case per documented field, in a context where it acts; then the contexts where a
/// field cannot act and is refused.
const CASES: &[Case] = &[
    case(
        "synthesis.feedforward",
        &[],
        &[("synthesis.feedforward", Some("true"))],
        Changes,
    ),
    case(
        "synthesis.max_bandwidth",
        &[],
        &[("synthesis.max_bandwidth", Some("5.0"))],
        Changes,
    ),
    case(
        "synthesis.mode.frequency_hz",
        MODE_CERTIFICATE,
        &[("synthesis.mode.frequency_hz", Some("[30.0, 35.0]"))],
        Changes,
    ),
    case(
        "synthesis.mode.damping_ratio",
        MODE_CERTIFICATE,
        &[("synthesis.mode.damping_ratio", Some("[0.5, 0.8]"))],
        Changes,
    ),
    case(
        "synthesis.mode.grid",
        MODE_CERTIFICATE,
        &[("synthesis.mode.grid", Some("2"))],
        Changes,
    ),
    case(
        "synthesis.mode.prove",
        MODE_CERTIFICATE,
        &[
            ("synthesis.mode.prove", Some("true")),
            ("synthesis.prove_boxes", Some("2000")),
        ],
        Changes,
    ),
    case(
        "synthesis.mode.samples",
        MODE_SAMPLED,
        &[("synthesis.mode.samples", Some("3"))],
        Changes,
    ),
    case(
        "synthesis.mode.samples",
        MODE_CERTIFICATE,
        &[("synthesis.mode.samples", Some("3"))],
        Refused,
    ),
    case(
        "synthesis.mode.frequency_hz",
        &[("synthesis.model_error_bound", Some("0.05"))],
        MODE_CERTIFICATE,
        Refused,
    ),
    case("name", &[], &[("name", Some("\"line_two\""))], Changes),
    case(
        "description",
        &[],
        &[("description", Some("\"other\""))],
        Changes,
    ),
    case(
        "manipulator.d",
        &[],
        &[("manipulator.d", Some("0.006"))],
        Changes,
    ),
    case(
        "manipulator.tendon_angles_deg",
        &[],
        &[(
            "manipulator.tendon_angles_deg",
            Some("[80.0, 200.0, 320.0]"),
        )],
        Changes,
    ),
    case(
        "manipulator.dynamics.frequency_hz",
        MODE,
        &[("manipulator.dynamics.frequency_hz", Some("9.0"))],
        Changes,
    ),
    case(
        "manipulator.dynamics.damping_ratio",
        MODE,
        &[("manipulator.dynamics.damping_ratio", Some("0.5"))],
        Changes,
    ),
    case(
        "manipulator.dynamics.actuator_lag",
        &[],
        &[("manipulator.dynamics.actuator_lag", Some("0.05"))],
        Changes,
    ),
    case(
        "manipulator.dynamics.damping_ratio",
        &[],
        &[("manipulator.dynamics.damping_ratio", Some("0.5"))],
        Refused,
    ),
    case(
        "workspace.x",
        &[],
        &[("workspace.x", Some("[0.015, 0.08]"))],
        Changes,
    ),
    case(
        "workspace.y",
        &[],
        &[("workspace.y", Some("[-0.08, 0.075]"))],
        Changes,
    ),
    case(
        "workspace.z",
        &[],
        &[("workspace.z", Some("[0.015, 0.14]"))],
        Changes,
    ),
    case(
        "fuzzy.fidelity_grid",
        &[],
        &[("fuzzy.fidelity_grid", Some("21"))],
        Changes,
    ),
    case(
        "fuzzy.max_condition",
        &[],
        &[("fuzzy.max_condition", Some("1.5"))],
        Refused,
    ),
    case(
        "fuzzy.allow_label_mismatch",
        &[
            ("fuzzy.y", Some(LITERAL_Y)),
            ("fuzzy.allow_label_mismatch", Some("true")),
        ],
        &[("fuzzy.allow_label_mismatch", Some("false"))],
        Refused,
    ),
    case(
        "fuzzy.x",
        &[],
        &[("fuzzy.x", Some("{ values = [0.015, 0.045, 0.075] }"))],
        Changes,
    ),
    case(
        "fuzzy.y",
        &[],
        &[("fuzzy.y", Some("{ values = [-0.075, 0.075] }"))],
        Changes,
    ),
    case(
        "fuzzy.z",
        &[],
        &[("fuzzy.z", Some("{ values = [0.05, 0.1] }"))],
        Changes,
    ),
    case(
        "fuzzy.values",
        &[],
        &[("fuzzy.z.values", Some("[0.08]"))],
        Changes,
    ),
    case(
        "fuzzy.breaks",
        &[],
        &[("fuzzy.y.breaks", Some("[-0.02, 0.03]"))],
        Changes,
    ),
    case(
        "fuzzy.widths",
        &[],
        &[("fuzzy.y.widths", Some("[0.01, 0.0075]"))],
        Changes,
    ),
    case(
        "fuzzy.terms",
        &[("fuzzy.y", Some(TERMS_Y))],
        &[("fuzzy.y", Some(TERMS_Y_WIDER))],
        Changes,
    ),
    case(
        "reference.a_r",
        &[],
        &[(
            "reference.a_r",
            Some("[[-0.1, 0.0, 0.0], [0.0, -0.1, 0.0], [0.0, 0.0, -0.1]]"),
        )],
        Changes,
    ),
    case(
        "reference.b_r",
        &[],
        &[("reference.b_r", Some("[[-0.0004], [-0.002], [0.00175]]"))],
        Changes,
    ),
    case(
        "reference.initial",
        &[],
        &[("reference.initial", Some("[0.06, 0.05, 0.03]"))],
        Changes,
    ),
    case(
        "reference.schedule",
        &[],
        &[(
            "reference.schedule",
            Some("[{ from = 0.0, r = [1.0] }, { from = 10.0, r = [0.0] }]"),
        )],
        Changes,
    ),
    case(
        "synthesis.sigma1",
        &[],
        &[("synthesis.sigma1", Some("0.2"))],
        Changes,
    ),
    case(
        "synthesis.sigma2",
        &[],
        &[("synthesis.sigma2", Some("0.2"))],
        Changes,
    ),
    case(
        "synthesis.eps1",
        &[],
        &[("synthesis.eps1", Some("0.01"))],
        Changes,
    ),
    case(
        "synthesis.eps2",
        &[],
        &[("synthesis.eps2", Some("0.01"))],
        Changes,
    ),
    case(
        "synthesis.sample_rate_hz",
        &[],
        &[("synthesis.sample_rate_hz", Some("40.0"))],
        Changes,
    ),
    case(
        "synthesis.robust",
        &[],
        &[("synthesis.robust", Some("\"grid\""))],
        Changes,
    ),
    case(
        "synthesis.model_error_vertices",
        &[],
        &[("synthesis.model_error_vertices", Some(VERTICES))],
        Changes,
    ),
    case(
        "synthesis.objective",
        ELLIPSOID,
        &[("synthesis.objective", Some("\"min-gain\""))],
        Changes,
    ),
    case(
        "synthesis.decay_rate",
        &[],
        &[("synthesis.decay_rate", Some("0.5"))],
        Changes,
    ),
    case(
        "synthesis.max_initial_error",
        &[("synthesis.decay_rate", Some("0.1"))],
        &[("synthesis.max_initial_error", Some("0.01"))],
        Changes,
    ),
    case(
        "synthesis.max_tendon_speed",
        ELLIPSOID,
        &[("synthesis.max_tendon_speed", Some("[0.3, 0.3, 0.3]"))],
        Changes,
    ),
    case(
        "synthesis.model_error_bound",
        &[],
        &[("synthesis.model_error_bound", Some("0.1"))],
        Changes,
    ),
    case(
        "synthesis.prove",
        &[],
        &[("synthesis.prove", Some("true"))],
        Changes,
    ),
    case(
        "synthesis.prove_boxes",
        PROVE,
        &[("synthesis.prove_boxes", Some("3000"))],
        Changes,
    ),
    // 1500 boxes prove part of the paper's workspace: refused whole, written at any share.
    case(
        "synthesis.prove_at_least",
        PROVE,
        &[("synthesis.prove_at_least", Some("0.0"))],
        Changes,
    ),
    case(
        "synthesis.integral",
        SAMPLED,
        &[("synthesis.integral", Some("true"))],
        Changes,
    ),
    case(
        "synthesis.certify_grid",
        &[],
        &[("synthesis.certify_grid", Some("6"))],
        Changes,
    ),
    case(
        "simulation.duration",
        &[],
        &[("simulation.duration", Some("15.0"))],
        Changes,
    ),
    case(
        "simulation.initial",
        &[],
        &[("simulation.initial", Some("[0.055, 0.06, 0.03]"))],
        Changes,
    ),
    case(
        "simulation.model_error",
        &[],
        &[(
            "simulation.model_error",
            Some(
                "{ d0 = [[0.2, 0.2, 0.2], [0.2, 0.2, 0.2], [0.2, 0.2, 0.2]], \
                     d1 = [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]], omega = 1.0 }",
            ),
        )],
        Changes,
    ),
    case(
        "simulation.rtol",
        &[],
        &[("simulation.rtol", Some("1e-6"))],
        Changes,
    ),
    case(
        "simulation.atol",
        &[],
        &[("simulation.atol", Some("1e-9"))],
        Changes,
    ),
    case(
        "simulation.jacobian_gain",
        &[],
        &[("simulation.jacobian_gain", Some("[0.2, 0.1, 0.1]"))],
        Changes,
    ),
    case(
        "simulation.seed",
        &[
            ("synthesis.sample_rate_hz", Some("40.0")),
            ("simulation.sensor.noise", Some("[0.0001, 0.0001, 0.0001]")),
        ],
        &[("simulation.seed", Some("7"))],
        Changes,
    ),
    case(
        "simulation.sensor.noise",
        SAMPLED,
        &[("simulation.sensor.noise", Some("[0.0001, 0.0001, 0.0001]"))],
        Changes,
    ),
    case(
        "simulation.sensor.latency",
        SAMPLED,
        &[("simulation.sensor.latency", Some("0.05"))],
        Changes,
    ),
    case(
        "simulation.actuator.backlash",
        SAMPLED,
        &[("simulation.actuator.backlash", Some("0.0005"))],
        Changes,
    ),
    case(
        "simulation.actuator.max_speed",
        SAMPLED,
        &[(
            "simulation.actuator.max_speed",
            Some("[0.001, 0.001, 0.001]"),
        )],
        Changes,
    ),
    case(
        "simulation.actuator.start_delay",
        SAMPLED,
        &[("simulation.actuator.start_delay", Some("1.0"))],
        Changes,
    ),
    case(
        "output.float",
        &[],
        &[("output.float", Some("\"f64\""))],
        Changes,
    ),
    case("output.c", &[], &[("output.c", Some("false"))], Changes),
    case(
        "output.max_relative_error",
        &[("output.float", Some("\"fixed\""))],
        &[("output.max_relative_error", Some("1e-9"))],
        Changes,
    ),
    // Where a field cannot act, it is refused rather than ignored.
    case(
        "synthesis.model_error_vertices",
        &[("synthesis.certify_grid", None)],
        &[("synthesis.model_error_vertices", Some(VERTICES))],
        Refused,
    ),
    case(
        "synthesis.prove_boxes",
        &[],
        &[("synthesis.prove_boxes", Some("3000"))],
        Refused,
    ),
    case(
        "synthesis.prove_at_least",
        &[],
        &[("synthesis.prove_at_least", Some("0.5"))],
        Refused,
    ),
    case(
        "synthesis.max_tendon_speed",
        &[],
        &[("synthesis.max_tendon_speed", Some("[0.3, 0.3, 0.3]"))],
        Refused,
    ),
];

/// The base: the paper's line on a 5^3 certification grid and a 20-s run (fast to solve).
fn base() -> toml::Table {
    let text = std::fs::read_to_string(spec("paper_line.toml")).unwrap();
    let mut t: toml::Table = text.parse().unwrap();
    apply(
        &mut t,
        &[
            ("synthesis.certify_grid", Some("5")),
            ("simulation.duration", Some("20.0")),
        ],
    );
    t
}

fn apply(t: &mut toml::Table, edits: &[Edit]) {
    for &(path, value) in edits {
        let keys: Vec<&str> = path.split('.').collect();
        let (last, parents) = keys.split_last().unwrap();
        let mut table = &mut *t;
        for k in parents {
            table = table
                .entry(k.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .unwrap_or_else(|| panic!("{path}: `{k}` is not a table"));
        }
        match value {
            None => {
                table.remove(*last);
            }
            Some(v) => {
                let parsed: toml::Table = format!("v = {v}").parse().unwrap();
                table.insert(last.to_string(), parsed["v"].clone());
            }
        }
    }
}

/// Everything a user sees from one spec, with the things that must differ between any two
/// runs (the folder, the spec's hash, wall-clock times) taken out.
#[derive(Debug, PartialEq)]
struct Seen {
    check: (i32, String),
    solve: (i32, String),
    files: BTreeMap<String, String>,
    compare: Option<(i32, String)>,
}

fn observe(t: &toml::Table) -> Seen {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("spec.toml");
    std::fs::write(&spec, toml::to_string(t).unwrap()).unwrap();
    let out = dir.path().join("out");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let scrub = |text: &str| scrub(text, &s(dir.path()));
    let check = synth(&["check", &s(&spec), "--json"]);
    let solve = synth(&["solve", &s(&spec), "--out", &s(&out)]);
    let mut files = BTreeMap::new();
    for entry in std::fs::read_dir(&out).into_iter().flatten() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        files.insert(name, scrub(&std::fs::read_to_string(&path).unwrap()));
    }
    let gains = files.keys().find(|k| k.ends_with(".gains.toml")).cloned();
    let compare = gains.map(|g| {
        let run = synth(&["compare", &s(&spec), "--design", &s(&out.join(g)), "--json"]);
        (run.code, scrub(&run.stdout) + &scrub(&run.stderr))
    });
    Seen {
        check: (check.code, scrub(&check.stdout) + &scrub(&check.stderr)),
        solve: (solve.code, scrub(&solve.stdout) + &scrub(&solve.stderr)),
        files,
        compare,
    }
}

/// Removes the folder, 64-digit hashes, host tick timings and wall-clock durations.
fn scrub(text: &str, dir: &str) -> String {
    let mut out = String::new();
    for line in text.replace(dir, "DIR").lines() {
        if line.contains("tick") || line.contains("Clarabel") {
            continue;
        }
        let words: Vec<String> = line
            .split(' ')
            .map(|w| {
                let hex = w.trim_matches(|c: char| !c.is_ascii_hexdigit());
                if hex.len() == 64 {
                    "HASH".to_string()
                } else {
                    w.to_string()
                }
            })
            .collect();
        let mut kept: Vec<String> = Vec::new();
        for w in words {
            let unit = ["ms", "s", "ms)", "s)", "ms,", "s,"].contains(&w.as_str());
            let timed = unit
                && kept
                    .last()
                    .is_some_and(|p| p.trim_start_matches('(').parse::<f64>().is_ok());
            if timed {
                kept.pop();
                kept.push("TIME".into());
            }
            kept.push(w);
        }
        out += &kept.join(" ");
        out.push('\n');
    }
    out
}

/// The fields the README's tables document, as `section.field` (`name` at the top level).
fn documented_fields() -> Vec<String> {
    let text = std::fs::read_to_string(arcsynth_tests::root().join("specs/README.md")).unwrap();
    let mut section: Option<String> = None;
    let mut fields = Vec::new();
    for line in text.lines() {
        if let Some(h) = line.strip_prefix("## ") {
            // The spec's sections: "Top level" and the `[table]` headings; not the shipped
            // specs, the limits or the gains files.
            section = match h.split('`').nth(1) {
                Some(t) if t.starts_with('[') => Some(t.trim_matches(['[', ']']).to_string()),
                _ if h == "Top level" => Some(String::new()),
                _ => None,
            };
            continue;
        }
        let Some(section) = &section else { continue };
        let Some(first) = line.strip_prefix("| `").and_then(|l| l.split(" |").next()) else {
            continue;
        };
        for name in format!("`{first}")
            .split(',')
            .map(|n| n.trim().trim_matches('`'))
        {
            if name.is_empty() {
                continue;
            }
            fields.push(if section.is_empty() {
                name.to_string()
            } else {
                format!("{section}.{name}")
            });
        }
    }
    fields.push("workspace.x".into());
    fields.push("workspace.y".into());
    fields.push("workspace.z".into());
    fields
}

#[test]
fn every_documented_field_has_a_case() {
    let fields = documented_fields();
    assert!(fields.len() > 40, "parsed too few fields: {fields:?}");
    let cases = CASES;
    for field in &fields {
        assert!(
            cases.iter().any(|c| c.field == field),
            "specs/README.md documents `{field}`, but tests/tests/every_field.rs has no case \
             that shows what it does"
        );
    }
    for c in cases {
        assert!(
            fields.iter().any(|f| f == c.field),
            "case for undocumented `{}`",
            c.field
        );
    }
}

#[test]
fn every_field_changes_what_the_user_sees_or_is_refused() {
    let mut failures = Vec::new();
    for c in CASES {
        let mut context = base();
        apply(&mut context, c.context);
        let mut changed = context.clone();
        apply(&mut changed, c.change);
        let before = observe(&context);
        let after = observe(&changed);
        let what = format!("`{}` ({:?} on {:?})", c.field, c.change, c.context);
        if before.check.0 != exit::OK {
            failures.push(format!(
                "{what}: the context is refused: {}",
                before.check.1
            ));
            continue;
        }
        let ok = match c.expect {
            Changes => {
                if after.check.0 != exit::OK {
                    failures.push(format!("{what}: refused: {}", after.check.1));
                    continue;
                }
                before != after
            }
            Refused => after.check.0 == exit::INVALID_SPEC && after.solve.0 == exit::INVALID_SPEC,
        };
        if !ok {
            let saw = match c.expect {
                Changes => "nothing the user sees changed",
                Refused => "the spec was accepted",
            };
            failures.push(format!(
                "{what}: {saw} (check exit {}, solve exit {}, compare {:?})",
                after.check.0,
                after.solve.0,
                after.compare.as_ref().map(|c| c.0)
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
