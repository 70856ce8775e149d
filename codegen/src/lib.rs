//! arcsynth code generation: renders certified designs through the minijinja templates in
//! `templates/` into the `generated` crate.
//!
//! The renderer knows nothing of the synthesis: it takes a [`Controller`], plain data that
//! `synth` fills from a certified design (gains, operating points, memberships, reference
//! model, float type, provenance), checks it, and renders
//!
//! - [`render_module`]: one self-contained `no_std` Rust module per spec
//!   (`generated/src/<name>.rs`), with the gains and the sigmoid memberships baked in;
//! - [`render_lib`]: the `generated/src/lib.rs` that declares the modules.
//!
//! Numbers are printed so that they parse back to the same value: shortest round-trip
//! formatting of the f64, or of the f64 rounded once to f32 for an f32 controller. The
//! output is rustfmt-clean as rendered (tables carry `#[rustfmt::skip]` and keep one matrix
//! row per line; everything else follows rustfmt's layout) and byte-identical across runs.

use std::fmt;

use minijinja::{Environment, context};

pub use contract::{ABI_VERSION, ABI_VERSION_FEEDFORWARD, CommandBound, Contract};

pub mod arm;
pub mod contract;
pub mod fixed;
mod layout;
mod layout_c;
mod layout_fixed;

/// The module template.
pub const MODULE_TEMPLATE: &str = include_str!("../../templates/controller.rs.j2");
/// The integer-only module template.
pub const FIXED_MODULE_TEMPLATE: &str = include_str!("../../templates/controller_fixed.rs.j2");
/// The C header template.
pub const C_HEADER_TEMPLATE: &str = include_str!("../../templates/controller.h.j2");
/// The C source template.
pub const C_SOURCE_TEMPLATE: &str = include_str!("../../templates/controller.c.j2");
/// The integer-only C header template.
pub const FIXED_C_HEADER_TEMPLATE: &str = include_str!("../../templates/controller_fixed.h.j2");
/// The integer-only C source template.
pub const FIXED_C_SOURCE_TEMPLATE: &str = include_str!("../../templates/controller_fixed.c.j2");
/// The partials the module templates include: the contract's Rust constants, C
/// declarations and C definitions, the Rust logistic and exponential, and the C
/// exponential.
pub const PARTIALS: [(&str, &str); 5] = [
    (
        "contract.rs.j2",
        include_str!("../../templates/contract.rs.j2"),
    ),
    (
        "contract.h.j2",
        include_str!("../../templates/contract.h.j2"),
    ),
    (
        "contract.c.j2",
        include_str!("../../templates/contract.c.j2"),
    ),
    ("exp.rs.j2", include_str!("../../templates/exp.rs.j2")),
    ("exp.c.j2", include_str!("../../templates/exp.c.j2")),
];
/// The crate-root template.
pub const LIB_TEMPLATE: &str = include_str!("../../templates/lib.rs.j2");
/// The template of `docs/reproduction.md` (prose around the tables synth computes).
pub const REPRODUCTION_TEMPLATE: &str = include_str!("../../templates/reproduction.md.j2");

/// A 3 x 3 matrix, row-major.
pub type Mat3 = [[f64; 3]; 3];

/// Float type of the generated controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Float {
    /// `f32` (single-precision FPUs such as the Cortex-M4F's).
    F32,
    /// `f64`.
    F64,
    /// Integers only (`control_fixed`), for MCUs without an FPU: [`fixed`].
    Fixed,
}

impl Float {
    /// The Rust type name.
    pub fn name(self) -> &'static str {
        match self {
            Float::F32 => "f32",
            Float::F64 => "f64",
            Float::Fixed => "fixed",
        }
    }

    /// The C type name.
    pub fn c_name(self) -> &'static str {
        match self {
            Float::F32 => "float",
            Float::F64 | Float::Fixed => "double",
        }
    }

    /// A Rust literal that parses back to `v` in this type (rounded once for `f32`; an
    /// `f64` literal for the fixed-point type, whose reals are documentation only).
    pub fn literal(self, v: f64) -> String {
        // `{:?}` is the shortest round-trip form, `1e-7` or `0.5`: both float literals.
        match self {
            Float::F32 => format!("{:?}", v as f32),
            Float::F64 | Float::Fixed => format!("{v:?}"),
        }
    }

    /// A C literal of this type that reads back as `v` (`f` suffix for `float`).
    pub fn c_literal(self, v: f64) -> String {
        match self {
            Float::F32 => format!("{:?}f", v as f32),
            Float::F64 | Float::Fixed => format!("{v:?}"),
        }
    }
}

/// A logistic sigmoid `1 / (1 + exp(-(v - at) / width))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sigmoid {
    /// Where it is 1/2.
    pub at: f64,
    /// Width (> 0).
    pub width: f64,
}

/// One fuzzy term: `rise(v) - fall(v)`, a missing rise standing for 1, a missing fall for 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Term {
    /// Rising edge.
    pub rise: Option<Sigmoid>,
    /// Falling edge.
    pub fall: Option<Sigmoid>,
}

/// The terms of one task variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Operating values, one per term.
    pub values: Vec<f64>,
    /// Terms, one per operating value.
    pub terms: Vec<Term>,
}

/// Everything the renderer needs of a certified design.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    /// Module name (a snake_case Rust identifier).
    pub name: String,
    /// The spec's description.
    pub description: String,
    /// Path of the spec, as given to `synth`.
    pub spec_file: String,
    /// SHA-256 of the spec's bytes.
    pub spec_sha256: String,
    /// Path of the gains file the numbers come from.
    pub gains_file: String,
    /// The command that renders this module.
    pub command: String,
    /// arcsynth's version.
    pub arcsynth_version: String,
    /// Float type.
    pub float: Float,
    /// Workspace box, `[lo, hi]` per axis (m).
    pub workspace: [[f64; 2]; 3],
    /// Memberships of x, y, z; rules are their Cartesian product, x outermost.
    pub variables: [Variable; 3],
    /// Operating points, one per rule.
    pub points: Vec<[f64; 3]>,
    /// `F_j`.
    pub f: Vec<Mat3>,
    /// `G_j`.
    pub g: Vec<Mat3>,
    /// `L_j`, the feedforward of `r`: 3 rows of `m` entries per rule (empty without; the P
    /// law only).
    pub l: Vec<[Vec<f64>; 3]>,
    /// Local models `B_j = J(eta_j)`.
    pub local_models: Vec<Mat3>,
    /// `A_r`.
    pub a_r: Mat3,
    /// `B_r`: 3 rows of `m` entries.
    pub b_r: [Vec<f64>; 3],
    /// H-infinity levels and margins the design is certified for.
    pub sigma: [f64; 2],
    /// `eps1`, `eps2`.
    pub eps: [f64; 2],
    /// Worst slack of the independent check.
    pub margin: f64,
    /// What the independent check found for the gains as this module holds them (rounded
    /// to its precision), one line for the header.
    pub rendered_check: String,
    /// Integral action (a PI design); `None` for eq. (29)'s P law.
    pub integral: Option<Integral>,
    /// What the module states about itself: rate, clamp, command bound, tendon layout,
    /// task ([`contract`]).
    pub contract: Contract,
}

/// A PI design's additions (docs/synthesis.md, "Integral action"): the law
/// `u' = sum_j w_j (F_j e + K_j z + G_j eta_r)` with the integrator `z[k+1] = z[k] + T e[k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Integral {
    /// `K_j`, one per rule. The integrator steps by the contract's period, and the
    /// contract's clamp comes with anti-windup.
    pub k: Vec<Mat3>,
}

/// Why a controller could not be rendered.
#[derive(Debug, Clone, PartialEq)]
pub enum RenderError {
    /// The data is inconsistent (a bug in the caller; nothing is rendered).
    Invalid(String),
    /// The template engine failed.
    Template(String),
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RenderError::Invalid(m) => write!(f, "cannot render the controller: {m}"),
            RenderError::Template(m) => write!(f, "template error: {m}"),
        }
    }
}

impl std::error::Error for RenderError {}

/// Words a generated module may not be named: Rust's keywords (strict, reserved and
/// weak), `lib` (the crate root's file) and the crates a `no_std` crate can name (`core`,
/// `std`, `alloc`), which a module of that name would shadow.
pub const RESERVED_NAMES: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut",
    "pub", "ref", "return", "self", "static", "struct", "super", "trait", "true", "type", "unsafe",
    "use", "where", "while", "abstract", "become", "box", "do", "final", "macro", "override",
    "priv", "typeof", "unsized", "virtual", "yield", "try", "lib", "core", "std", "alloc",
];

/// Longest module name (bytes): the name becomes file names such as
/// `<name>.gains.toml` and temporaries beside them, which must fit a file system's
/// 255-byte limit with room to spare.
pub const MAX_NAME_LEN: usize = 64;

/// Whether `s` is a snake_case identifier usable as a module name: a lowercase letter or
/// `_` first, then lowercase letters, digits and `_`, at most [`MAX_NAME_LEN`] bytes, not
/// `_` and none of [`RESERVED_NAMES`].
pub fn is_module_name(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some('a'..='z' | '_'))
        && chars.all(|c| matches!(c, 'a'..='z' | '0'..='9' | '_'))
        && s != "_"
        && s.len() <= MAX_NAME_LEN
        && !RESERVED_NAMES.contains(&s)
}

/// `text` safe to place in a comment or a one-line message: every control character
/// (newlines included), Unicode line and paragraph separator and bidirectional-override
/// character becomes a visible `\u{..}` escape, so no input (a path holding a newline,
/// say) can end a comment line and inject code, or reorder what a reader sees.
pub fn escape_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        let invisible = c.is_control()
            || matches!(
                c,
                '\u{2028}' | '\u{2029}' | '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}'
                    | '\u{2066}'..='\u{2069}' | '\u{feff}'
            );
        if invisible {
            out.push_str(&format!("\\u{{{:x}}}", u32::from(c)));
        } else {
            out.push(c);
        }
    }
    out
}

fn check(c: &Controller) -> Result<(), RenderError> {
    let bad = |m: String| Err(RenderError::Invalid(m));
    if !is_module_name(&c.name) {
        return bad(format!("`{}` is not a module name", c.name));
    }
    let rules: usize = c.variables.iter().map(|v| v.terms.len()).product();
    if rules == 0 || c.variables.iter().any(|v| v.values.len() != v.terms.len()) {
        return bad("every variable needs one term per operating value".into());
    }
    if [c.points.len(), c.f.len(), c.g.len(), c.local_models.len()] != [rules; 4] {
        return bad(format!(
            "{rules} rules, but {} points, {} F, {} G and {} local models",
            c.points.len(),
            c.f.len(),
            c.g.len(),
            c.local_models.len()
        ));
    }
    if let Some(i) = &c.integral {
        if i.k.len() != rules {
            return bad(format!("{rules} rules, but {} K", i.k.len()));
        }
        if c.float == Float::Fixed {
            return bad("the integer controller has no integral action yet".into());
        }
    }
    let m = c.b_r[0].len();
    if m == 0 || c.b_r.iter().any(|row| row.len() != m) {
        return bad("B_r needs 3 rows of equal, non-zero length".into());
    }
    if !c.l.is_empty() {
        if c.l.len() != rules || c.l.iter().flatten().any(|row| row.len() != m) {
            return bad(format!(
                "{rules} rules of 3 x {m} L, found {} L or rows of another length",
                c.l.len()
            ));
        }
        if c.integral.is_some() || c.float == Float::Fixed {
            return bad(
                "the feedforward of r is rendered for the P law in f32 and f64 only".into(),
            );
        }
    }
    contract::check(c).map_err(RenderError::Invalid)?;
    check_sigmoids(c.variables.iter())?;
    let numbers = c
        .points
        .iter()
        .flatten()
        .chain(c.f.iter().flatten().flatten())
        .chain(c.g.iter().flatten().flatten())
        .chain(
            c.integral
                .iter()
                .flat_map(|i| i.k.iter().flatten().flatten()),
        )
        .chain(c.local_models.iter().flatten().flatten())
        .chain(c.a_r.iter().flatten())
        .chain(c.b_r.iter().flatten())
        .chain(c.workspace.iter().flatten())
        .chain(c.variables.iter().flat_map(|v| &v.values));
    check_constants(c.float, numbers)
}

/// Every sigmoid of `variables` has a finite break point and a finite width > 0.
pub(crate) fn check_sigmoids<'a>(
    variables: impl Iterator<Item = &'a Variable>,
) -> Result<(), RenderError> {
    let mut sigmoids = variables
        .flat_map(|v| &v.terms)
        .flat_map(|t| [t.rise, t.fall])
        .flatten();
    if sigmoids.any(|s| !(s.width > 0.0 && s.width.is_finite() && s.at.is_finite())) {
        return Err(RenderError::Invalid(
            "every sigmoid needs a finite break point and a finite width > 0".into(),
        ));
    }
    Ok(())
}

/// Every number a module of `float` holds as a constant is finite (and an f32 where the
/// module is f32).
pub(crate) fn check_constants<'a>(
    float: Float,
    numbers: impl Iterator<Item = &'a f64>,
) -> Result<(), RenderError> {
    let f32_max = f64::from(f32::MAX);
    for v in numbers {
        if !v.is_finite() || (float == Float::F32 && v.abs() > f32_max) {
            return Err(RenderError::Invalid(format!(
                "{v} cannot be a constant of a {} controller",
                float.name()
            )));
        }
    }
    Ok(())
}

/// Renders the controller module `generated/src/<name>.rs`: floating point, or the
/// integer-only controller for [`Float::Fixed`].
pub fn render_module(c: &Controller) -> Result<String, RenderError> {
    check(c)?;
    match c.float {
        Float::Fixed => {
            let d = fixed::design(c)?;
            render(
                FIXED_MODULE_TEMPLATE,
                "controller_fixed.rs",
                layout_fixed::module_context(c, &d),
            )
        }
        _ => render(MODULE_TEMPLATE, "controller.rs", layout::module_context(c)),
    }
}

/// A C module: `<name>.h` and `<name>.c`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CModule {
    /// The header.
    pub header: String,
    /// The source.
    pub source: String,
}

/// Renders the C99 module `<name>.h`, `<name>.c` (floating point or integer-only).
pub fn render_c(c: &Controller) -> Result<CModule, RenderError> {
    check(c)?;
    if c.name.starts_with('_') {
        // Identifiers that begin with `_` are reserved at file scope in C.
        return Err(RenderError::Invalid(format!(
            "`{}` cannot name a C module: C reserves names beginning with `_`",
            c.name
        )));
    }
    let (h, s, ctx) = match c.float {
        Float::Fixed => {
            let d = fixed::design(c)?;
            let ctx = layout_c::fixed_context(c, &d);
            (FIXED_C_HEADER_TEMPLATE, FIXED_C_SOURCE_TEMPLATE, ctx)
        }
        _ => (
            C_HEADER_TEMPLATE,
            C_SOURCE_TEMPLATE,
            layout_c::float_context(c),
        ),
    };
    Ok(CModule {
        header: render(h, "controller.h", ctx.clone())?,
        source: render(s, "controller.c", ctx)?,
    })
}

/// Renders `generated/src/lib.rs`, declaring the modules `names` (sorted, duplicates
/// removed).
pub fn render_lib(names: &[String], arcsynth_version: &str) -> Result<String, RenderError> {
    if let Some(n) = names.iter().find(|n| !is_module_name(n)) {
        return Err(RenderError::Invalid(format!("`{n}` is not a module name")));
    }
    let mut names = names.to_vec();
    names.sort();
    names.dedup();
    render(
        LIB_TEMPLATE,
        "lib.rs",
        context! { modules => names, version => arcsynth_version },
    )
}

/// Renders `docs/reproduction.md` from its plain-data context (tables and numbers as text,
/// made by synth's simulations).
pub fn render_reproduction(ctx: &impl serde::Serialize) -> Result<String, RenderError> {
    render(
        REPRODUCTION_TEMPLATE,
        "reproduction.md",
        minijinja::Value::from(minijinja::value::Serde(ctx)),
    )
}

pub(crate) fn render(
    source: &str,
    name: &str,
    ctx: minijinja::Value,
) -> Result<String, RenderError> {
    let mut env = Environment::new();
    let syntax = minijinja::syntax::SyntaxConfig::builder()
        .trim_blocks(true)
        .lstrip_blocks(true)
        .keep_trailing_newline(true)
        .build()
        .map_err(|e| RenderError::Template(e.to_string()))?;
    env.set_syntax(syntax);
    env.set_undefined_behavior(minijinja::UndefinedBehavior::Strict);
    for (partial, text) in PARTIALS {
        env.add_template(partial, text)
            .map_err(|e| RenderError::Template(e.to_string()))?;
    }
    env.add_template(name, source)
        .map_err(|e| RenderError::Template(e.to_string()))?;
    env.get_template(name)
        .and_then(|t| t.render(ctx))
        .map_err(|e| RenderError::Template(e.to_string()))
}

/// The first line of a module file rendered by arcsynth: how [`is_generated`] recognises one.
pub const HEADER: &str = "//! Generated by arcsynth";

/// Whether `text` is a module rendered by arcsynth.
pub fn is_generated(text: &str) -> bool {
    text.starts_with(HEADER)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A two-by-three-rule design on the paper's workspace with made-up gains.
    pub(crate) fn tiny() -> Controller {
        let edge = |at: f64, width: f64| Some(Sigmoid { at, width });
        let x = Variable {
            values: vec![0.015, 0.075],
            terms: vec![
                Term {
                    rise: None,
                    fall: edge(0.045, 0.0045),
                },
                Term {
                    rise: edge(0.045, 0.0045),
                    fall: None,
                },
            ],
        };
        let y = Variable {
            values: vec![-0.075, 0.0, 0.075],
            terms: vec![
                Term {
                    rise: None,
                    fall: edge(-0.03, 0.0075),
                },
                Term {
                    rise: edge(-0.03, 0.0075),
                    fall: edge(0.03, 0.0075),
                },
                Term {
                    rise: edge(0.03, 0.0075),
                    fall: None,
                },
            ],
        };
        let z = Variable {
            values: vec![0.075],
            terms: vec![Term {
                rise: None,
                fall: None,
            }],
        };
        let gain = |j: usize| {
            let s = j as f64;
            [
                [-5.0 - s, 20.0 - 7.0 * s, 7.0],
                [-4.5, 16.0, 4.6 - s],
                [-4.8, 20.0, 6.0],
            ]
        };
        Controller {
            name: "tiny".into(),
            description: "A test design".into(),
            spec_file: "specs/tiny.toml".into(),
            spec_sha256: "0".repeat(64),
            gains_file: "tiny.gains.toml".into(),
            command: "synth solve specs/tiny.toml".into(),
            arcsynth_version: "0.1.0".into(),
            float: Float::Fixed,
            workspace: [[0.015, 0.075], [-0.075, 0.075], [0.015, 0.15]],
            variables: [x, y, z],
            points: (0..6u8)
                .map(|j| [0.015, -0.075 + 0.075 * f64::from(j % 3), 0.075])
                .collect(),
            f: (0..6).map(gain).collect(),
            g: vec![[[0.0; 3]; 3]; 6],
            l: Vec::new(),
            local_models: vec![[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]; 6],
            a_r: [[0.0; 3]; 3],
            b_r: [vec![-0.0005], vec![-0.002], vec![0.00175]],
            sigma: [0.1, 0.1],
            integral: None,
            eps: [1e-3, 1e-3],
            margin: 3.7e-3,
            rendered_check: "The gains as rendered: checked.".into(),
            contract: Contract {
                period: Some(0.025),
                limit: Some([0.3; 3]),
                bound: None,
                tendon_angles_deg: [90.0, 210.0, 330.0],
                tendon_radius: 0.005,
                reference_initial: [0.06, 0.06, 0.03],
                schedule: vec![(0.0, vec![1.0]), (60.0, vec![0.0])],
            },
        }
    }

    #[test]
    fn every_output_renders() {
        let mut c = tiny();
        for float in [Float::Fixed, Float::F32, Float::F64] {
            c.float = float;
            render_module(&c).unwrap();
            render_c(&c).unwrap();
        }
    }

    #[test]
    fn literals_round_trip() {
        for v in [
            0.1,
            -0.075,
            1e-7,
            1e21,
            -0.0,
            0.0,
            123456.789,
            f64::MIN_POSITIVE,
            1.0 / 3.0,
        ] {
            let s = Float::F64.literal(v);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
            let s = Float::F32.literal(v);
            assert_eq!(
                s.parse::<f32>().unwrap().to_bits(),
                (v as f32).to_bits(),
                "{s}"
            );
        }
    }

    #[test]
    fn escaped_text_has_no_line_breaks() {
        let e = escape_text("a\nfn evil() {}\r\u{2028}x\u{202e}y\tz");
        assert_eq!(e, "a\\u{a}fn evil() {}\\u{d}\\u{2028}x\\u{202e}y\\u{9}z");
        assert_eq!(
            escape_text("specs/paper_line.toml"),
            "specs/paper_line.toml"
        );
    }

    #[test]
    fn module_names() {
        assert!(is_module_name("paper_line"));
        assert!(is_module_name("_x1"));
        assert!(!is_module_name("Paper"));
        assert!(!is_module_name("1x"));
        assert!(!is_module_name("lib"));
        assert!(!is_module_name(""));
        for reserved in ["core", "std", "alloc", "fn", "lib"] {
            assert!(!is_module_name(reserved), "{reserved}");
        }
        assert!(is_module_name(&"a".repeat(MAX_NAME_LEN)));
        assert!(!is_module_name(&"a".repeat(MAX_NAME_LEN + 1)));
    }
}
