//! `docs/reproduction.md`: the paper's Tables I and II beside what arcsynth's simulator
//! gives for every controller, from the shipped specs and gains files. Rendered by
//! `synth reproduce` (run by `scripts/regenerate`) through `templates/reproduction.md.j2`;
//! a test fails when the checked-in file is stale.
//!
//! The rows are const tables ([`TABLE_I`], [`TABLE_II`], [`SAMPLED`]) and the paper's
//! printed numbers are looked up by row label ([`PAPER`]), never by position.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use crate::sim::{self, Controller, Fuzzy, Jacobian, Setup, Timing};
use crate::spec::Spec;

/// The paper's printed indices (IAE, ITAE, IAV), by row label of its Tables I and II.
pub const PAPER: &[(&str, [f64; 3])] = &[
    ("I-A", [0.3513, 11.4858, 0.1871]),
    ("I-B", [0.4279, 14.3184, 0.1906]),
    ("I-C", [0.9997, 45.9150, 0.1981]),
    ("I-D", [4.6803, 282.7586, 0.2741]),
    ("II-A", [0.0214, 0.6555, 0.8120]),
    ("II-B", [0.7800, 25.5389, 0.3570]),
    ("II-C", [0.6271, 24.8722, 0.4170]),
    ("II-D", [2.0268, 85.0483, 0.3893]),
];

/// The paper's printed indices of row `label`.
pub fn paper(label: &str) -> Option<[f64; 3]> {
    PAPER.iter().find(|(l, _)| *l == label).map(|(_, v)| *v)
}

/// Which controller a row runs.
#[derive(Debug, Clone, Copy)]
enum Ctl {
    /// The fuzzy controller of a gains file (path from the repository root).
    Gains(&'static str),
    /// The closed-loop Jacobian baseline.
    JacobianClosed,
    /// The open-loop Jacobian baseline.
    JacobianOpen,
}

/// One row of a table: its label (the paper's, or empty), the spec it runs, what it is,
/// the controller, and whether the paper has the row.
#[derive(Debug, Clone, Copy)]
struct RowDef {
    label: &'static str,
    spec: &'static str,
    what: &'static str,
    ctl: Ctl,
}

const LINE: &str = "specs/paper_line.toml";
const LINE_100: &str = "specs/paper_line_sigma100.toml";
const ELLIPSE: &str = "specs/paper_ellipse.toml";
const LINEAR: &str = "specs/paper_linear_ellipse.toml";
const FIRMWARE: &str = "specs/firmware_line.toml";
const REALISTIC: &str = "specs/prototype_realistic.toml";
/// The same scenario's fuzzy PI design.
const REALISTIC_PI: &str = "specs/prototype_realistic_pi.toml";

/// Table III (the prototype's experiments): targeting precision (m), IAE, ITAE, IAV.
const TABLE_III: &[(&str, &str, [f64; 4])] = &[
    ("IV-A", "fuzzy", [7.165e-4, 0.2446, 6.5240, 48.0182]),
    (
        "IV-B",
        "Jacobian closed loop",
        [3.1e-3, 0.2968, 11.8942, 35.7483],
    ),
    (
        "IV-C",
        "Jacobian open loop",
        [5.2e-3, 0.4311, 18.2555, 29.3033],
    ),
];

const TABLE_I: &[RowDef] = &[
    RowDef {
        label: "I-A",
        spec: LINE,
        what: "arcsynth's design, sigma = 0.1 (`generated/gains/paper_line.gains.toml`)",
        ctl: Ctl::Gains("generated/gains/paper_line.gains.toml"),
    },
    RowDef {
        label: "I-A",
        spec: LINE,
        what: "the paper's printed gains, F6 sign corrected (`specs/gains/paper_printed_line_f6_fixed.gains.toml`)",
        ctl: Ctl::Gains("specs/gains/paper_printed_line_f6_fixed.gains.toml"),
    },
    RowDef {
        label: "I-A",
        spec: LINE,
        what: "the paper's printed gains as printed (`specs/gains/paper_printed_line.gains.toml`)",
        ctl: Ctl::Gains("specs/gains/paper_printed_line.gains.toml"),
    },
    RowDef {
        label: "I-B",
        spec: LINE_100,
        what: "arcsynth's design, sigma = 100 (`generated/gains/paper_line_sigma100.gains.toml`)",
        ctl: Ctl::Gains("generated/gains/paper_line_sigma100.gains.toml"),
    },
    RowDef {
        label: "I-C",
        spec: LINE,
        what: "closed-loop Jacobian, K = 0.1 I",
        ctl: Ctl::JacobianClosed,
    },
    RowDef {
        label: "I-D",
        spec: LINE,
        what: "open-loop Jacobian",
        ctl: Ctl::JacobianOpen,
    },
];

const TABLE_II: &[RowDef] = &[
    RowDef {
        label: "II-A",
        spec: ELLIPSE,
        what: "arcsynth's design, sigma = 1 (`generated/gains/paper_ellipse.gains.toml`)",
        ctl: Ctl::Gains("generated/gains/paper_ellipse.gains.toml"),
    },
    RowDef {
        label: "II-B",
        spec: LINEAR,
        what: "arcsynth's one-rule linear design at [0.04, 0, 0.075] (`generated/gains/paper_linear_ellipse.gains.toml`)",
        ctl: Ctl::Gains("generated/gains/paper_linear_ellipse.gains.toml"),
    },
    RowDef {
        label: "II-C",
        spec: ELLIPSE,
        what: "closed-loop Jacobian, K = 0.1 I",
        ctl: Ctl::JacobianClosed,
    },
    RowDef {
        label: "II-D",
        spec: ELLIPSE,
        what: "open-loop Jacobian",
        ctl: Ctl::JacobianOpen,
    },
];

/// Run at [`SAMPLED_RATE`]; the paper has no such rows.
const SAMPLED: &[RowDef] = &[
    RowDef {
        label: "",
        spec: FIRMWARE,
        what: "arcsynth's firmware design: 40 Hz, proved on the whole workspace with the true J for dJ in conv{0, 0.2 ones}, tendons certified within 0.3 m/s (`generated/gains/firmware_line.gains.toml`)",
        ctl: Ctl::Gains("generated/gains/firmware_line.gains.toml"),
    },
    RowDef {
        label: "",
        spec: LINE,
        what: "arcsynth's design (`generated/gains/paper_line.gains.toml`)",
        ctl: Ctl::Gains("generated/gains/paper_line.gains.toml"),
    },
    RowDef {
        label: "",
        spec: LINE,
        what: "the paper's printed gains, F6 corrected",
        ctl: Ctl::Gains("specs/gains/paper_printed_line_f6_fixed.gains.toml"),
    },
    RowDef {
        label: "",
        spec: LINE,
        what: "closed-loop Jacobian, K = 0.1 I",
        ctl: Ctl::JacobianClosed,
    },
];

/// The firmware's control rate (Hz), the prototype's.
const SAMPLED_RATE: f64 = 40.0;

/// The designs whose recorded true-Jacobian certificates are tabulated.
const GRID_DESIGNS: &[(&str, &str)] = &[
    (FIRMWARE, "generated/gains/firmware_line.gains.toml"),
    (LINE, "generated/gains/paper_line.gains.toml"),
];

/// The page's context for the template.
#[derive(Debug, Serialize)]
struct Page {
    table_i: String,
    line_model_only: String,
    table_ii: String,
    ellipse_model_only: String,
    ellipse_at_100: String,
    table_sampled: String,
    grid_rows: Vec<String>,
    table_realistic: String,
    seeds: u64,
}

/// The specs the tables run, loaded once each.
struct Specs<'a> {
    root: &'a Path,
    loaded: Vec<(&'static str, Spec)>,
}

impl Specs<'_> {
    fn get(&mut self, file: &'static str) -> Result<&Spec, String> {
        if !self.loaded.iter().any(|(f, _)| *f == file) {
            let spec = Spec::load(&self.root.join(file)).map_err(|e| e.to_string())?;
            self.loaded.push((file, spec));
        }
        self.loaded
            .iter()
            .find(|(f, _)| *f == file)
            .map(|(_, s)| s)
            .ok_or_else(|| format!("{file} did not load"))
    }
}

fn controller(root: &Path, spec: &Spec, ctl: Ctl) -> Result<Box<dyn Controller>, String> {
    Ok(match ctl {
        Ctl::Gains(g) => {
            Box::new(Fuzzy::load(spec, &root.join(g), g.to_string()).map_err(|e| e.to_string())?)
        }
        Ctl::JacobianClosed => Box::new(Jacobian::closed(spec)),
        Ctl::JacobianOpen => Box::new(Jacobian::open(spec)),
    })
}

fn cell(v: f64) -> String {
    format!("{v:.4}")
}

fn deviation(got: f64, paper: f64) -> String {
    format!("{:+.1} %", 100.0 * (got - paper) / paper)
}

/// The largest relative deviation of `got` from `paper`, over the three indices.
fn worst_deviation(got: [f64; 3], paper: [f64; 3]) -> f64 {
    got.iter()
        .zip(paper)
        .map(|(g, p)| (g / p - 1.0).abs())
        .fold(0.0, f64::max)
}

/// Per row of a table: its label and its largest deviation from the paper (a fraction).
type Deviations = Vec<(&'static str, f64)>;

/// One table: its markdown, and the rows' deviations from the paper.
fn table(
    specs: &mut Specs<'_>,
    rows: &[RowDef],
    rate: Option<f64>,
) -> Result<(String, Deviations), String> {
    let mut out = String::from(
        "| row | controller | paper IAE | ITAE | IAV | arcsynth IAE | ITAE | IAV | vs paper (IAE, ITAE, IAV) | final error (m) | largest tendon speed (m/s) |\n\
| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    let mut worst = Vec::new();
    for r in rows {
        let root = specs.root;
        let spec = specs.get(r.spec)?;
        let mut setup = Setup::from_spec(spec);
        if let Some(rate) = rate {
            setup.timing = Timing::Sampled { rate };
        }
        let c = controller(root, spec, r.ctl)?;
        let o = sim::simulate(&setup, c.as_ref()).map_err(|e| e.to_string())?;
        let i = &o.indices;
        let got = [i.iae, i.itae, i.iav];
        let printed = paper(r.label);
        worst.push((r.label, printed.map_or(0.0, |p| worst_deviation(got, p))));
        let (p, dev) = match printed {
            Some(p) => (
                p.map(cell),
                format!(
                    "{}, {}, {}",
                    deviation(got[0], p[0]),
                    deviation(got[1], p[1]),
                    deviation(got[2], p[2])
                ),
            ),
            None => (["".into(), "".into(), "".into()], String::new()),
        };
        let note = match (&o.stopped, o.flags.left_workspace_at) {
            (Some(why), _) => format!(" **{why}**"),
            (None, Some(t)) => format!(" (tip left the workspace at t = {t:.1} s)"),
            _ => String::new(),
        };
        let _ = writeln!(
            out,
            "| {} | {}{note} | {} | {} | {} | {} | {} | {} | {dev} | {:.2e} | {:.2e} |",
            r.label,
            r.what,
            p[0],
            p[1],
            p[2],
            cell(i.iae),
            cell(i.itae),
            cell(i.iav),
            i.final_error,
            i.max_tendon_speed
        );
    }
    Ok((out, worst))
}

/// The largest deviation among the rows labelled `labels`, in percent, one decimal.
fn percent_of(worst: &[(&str, f64)], labels: &[&str], decimals: usize) -> String {
    let w = worst
        .iter()
        .filter(|(l, _)| labels.contains(l))
        .fold(0.0f64, |a, (_, d)| a.max(*d));
    format!("{:.*}", decimals, 100.0 * w)
}

/// The largest relative deviation from the paper's rows II-C and II-D of the Jacobian runs
/// of `spec` over `duration` seconds.
fn jacobian_deviation_over(spec: &Spec, duration: f64) -> Result<f64, String> {
    let mut longer = spec.clone();
    longer.simulation.duration = duration;
    let setup = Setup::from_spec(&longer);
    let mut worst = 0.0f64;
    let runs = [
        (Jacobian::closed(spec), "II-C"),
        (Jacobian::open(spec), "II-D"),
    ];
    for (c, label) in &runs {
        let i = sim::simulate(&setup, c).map_err(|e| e.to_string())?.indices;
        let p = paper(label).ok_or_else(|| format!("no printed row {label}"))?;
        worst = worst.max(worst_deviation([i.iae, i.itae, i.iav], p));
    }
    Ok(worst)
}

/// The recorded true-Jacobian certificates of [`GRID_DESIGNS`], one table row each.
fn grid_rows(specs: &mut Specs<'_>) -> Result<Vec<String>, String> {
    let mut rows = Vec::new();
    for (spec_file, gains) in GRID_DESIGNS {
        let root = specs.root;
        let spec = specs.get(spec_file)?;
        let file = crate::gains::GainsFile::load_for(&root.join(gains), spec)
            .map_err(|e| e.to_string())?;
        let c = file
            .certificate
            .ok_or_else(|| format!("{gains} has no [certificate]: run scripts/regenerate"))?;
        let grid = |r: &Option<crate::verify::GridReport>| match r {
            Some(r) => (
                format!("{}^3", r.n),
                format!("{} of {} ({:.1} %)", r.holds, r.points, 100.0 * r.fraction),
                format!("{:.3e}", r.worst_margin),
            ),
            None => ("none".into(), String::new(), String::new()),
        };
        let (g, gh, gm) = grid(&c.true_jacobian);
        let (v, vh, _) = grid(&c.validation);
        let bound = c.tendon_bound.map_or("none".into(), |b| {
            format!("[{:.3}, {:.3}, {:.3}]", b[0], b[1], b[2])
        });
        rows.push(format!(
            "| `{gains}` | {g} | {gh} | {gm} | {v} | {vh} | {bound} |"
        ));
    }
    Ok(rows)
}

/// The real-loop scenario table: every controller of `specs/prototype_realistic.toml` over
/// [`crate::scenario::SEEDS`] seeds, mean and spread, beside the paper's Table III.
fn realistic(specs: &mut Specs<'_>) -> Result<String, String> {
    let root = specs.root;
    let spec = specs.get(REALISTIC)?.clone();
    let pi_spec = specs.get(REALISTIC_PI)?;
    // The PI design has a spec of its own (its gains file is checked against it); its runs
    // are the same runs only if every field of the set-up agrees, seed by seed.
    for seed in 1..=crate::scenario::SEEDS {
        let (a, b) = (
            crate::scenario::setup(&spec, seed)?,
            crate::scenario::setup(pi_spec, seed)?,
        );
        if a != b {
            return Err(format!(
                "{REALISTIC_PI} must simulate exactly as {REALISTIC} does (same plant, reference, imperfections)"
            ));
        }
    }
    let pi = controller(
        root,
        pi_spec,
        Ctl::Gains("generated/gains/prototype_realistic_pi.gains.toml"),
    )?;
    let pi_rows = crate::scenario::run(pi_spec, &[pi.as_ref()], crate::scenario::SEEDS)?;
    let fuzzy = controller(
        root,
        &spec,
        Ctl::Gains("generated/gains/prototype_realistic.gains.toml"),
    )?;
    let closed = controller(root, &spec, Ctl::JacobianClosed)?;
    let open = controller(root, &spec, Ctl::JacobianOpen)?;
    let runs = [fuzzy.as_ref(), closed.as_ref(), open.as_ref()];
    let mut rows = crate::scenario::run(&spec, &runs, crate::scenario::SEEDS)?;
    // Table III's rows, with the fuzzy PI design (which the paper did not build) second.
    let mut labels: Vec<(&str, &str, Option<&[f64; 4]>)> = TABLE_III
        .iter()
        .map(|(l, w, p)| (*l, *w, Some(p)))
        .collect();
    labels.insert(1, ("", "fuzzy PI", None));
    rows.splice(1..1, pi_rows);
    let mut out = String::from(
        "| row | controller | paper precision (mm) | IAE | ITAE | IAV | arcsynth final error (mm) | IAE | ITAE | IAV | largest tendon speed (mm/s) |\n\
| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (label, r) in labels.into_iter().zip(&rows) {
        let _ = writeln!(out, "{}", realistic_row(label, r));
    }
    Ok(out)
}

/// One row of the scenario table: the paper's Table III entry (none for the fuzzy PI
/// design, which the paper did not build) and arcsynth's means ± spreads.
fn realistic_row(
    (label, what, paper): (&str, &str, Option<&[f64; 4]>),
    r: &crate::scenario::Row,
) -> String {
    let pm = |s: crate::scenario::Spread, scale: f64, d: usize| {
        format!("{:.d$} ± {:.d$}", s.mean * scale, s.std * scale)
    };
    let note = r.stopped.as_ref().map_or(String::new(), |(n, why)| {
        format!(" **{n} runs stopped: {why}**")
    });
    let paper = paper.map_or_else(
        || "— | — | — | —".to_string(),
        |p| {
            format!(
                "{:.4} | {} | {} | {}",
                p[0] * 1e3,
                cell(p[1]),
                cell(p[2]),
                cell(p[3])
            )
        },
    );
    format!(
        "| {label} | {what}{note} | {paper} | {} | {} | {} | {} | {} |",
        pm(r.final_error, 1e3, 3),
        pm(r.indices[0], 1.0, 4),
        pm(r.indices[1], 1.0, 3),
        pm(r.indices[2], 1.0, 3),
        pm(r.max_tendon_speed, 1e3, 2),
    )
}

/// Renders `docs/reproduction.md` from the specs and gains files under `root`.
pub fn render(root: &Path) -> Result<String, String> {
    let mut specs = Specs {
        root,
        loaded: Vec::new(),
    };
    let (table_i, worst_i) = table(&mut specs, TABLE_I, None)?;
    let (table_ii, worst_ii) = table(&mut specs, TABLE_II, None)?;
    let at_100 = jacobian_deviation_over(specs.get(ELLIPSE)?, 100.0)?;
    let (table_sampled, _) = table(&mut specs, SAMPLED, Some(SAMPLED_RATE))?;
    let page = Page {
        table_i,
        line_model_only: percent_of(&worst_i, &["I-C", "I-D"], 1),
        table_ii,
        ellipse_model_only: percent_of(&worst_ii, &["II-C", "II-D"], 1),
        ellipse_at_100: format!("{:.0}", 100.0 * at_100),
        table_sampled,
        grid_rows: grid_rows(&mut specs)?,
        table_realistic: realistic(&mut specs)?,
        seeds: crate::scenario::SEEDS,
    };
    codegen::render_reproduction(&page).map_err(|e| e.to_string())
}
