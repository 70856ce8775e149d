//! The template context: every number formatted, every line laid out, so that the templates
//! only place text.

use minijinja::{Value, context};
use serde::Serialize;

use crate::{Controller, Float, Mat3, Sigmoid, Term};

/// A serializable value as a template value.
pub(crate) fn ser<T: Serialize>(v: T) -> Value {
    Value::from(minijinja::value::Serde(v))
}

/// rustfmt's default `array_width`: an array literal wider than this is laid out vertically.
const ARRAY_WIDTH: usize = 60;

/// `text` on one line, whitespace runs collapsed (safe inside a `//!` comment).
pub(crate) fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// `text` as literal Markdown for a doc comment: a backslash before every character that
/// could start a code span or a fenced code block (which `cargo test --doc` would run), a
/// link (`[`, `]`) or an HTML tag (`<`, `>`), and before a backslash itself.
pub(crate) fn markdown_literal(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if matches!(c, '\\' | '`' | '[' | ']' | '<' | '>') {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// An array literal as rustfmt lays it out at `indent` spaces, items not all simple: on one
/// line when it is at most [`ARRAY_WIDTH`] wide, else one item per line with a trailing comma.
fn array(items: &[String], indent: usize) -> String {
    let flat = format!("[{}]", items.join(", "));
    if flat.len() <= ARRAY_WIDTH {
        return flat;
    }
    let pad = " ".repeat(indent + 4);
    let mut s = String::from("[\n");
    for item in items {
        s.push_str(&format!("{pad}{item},\n"));
    }
    s.push_str(&" ".repeat(indent));
    s.push(']');
    s
}

/// `[a, b, ...]`, each entry a literal of `float` (any length).
pub(crate) fn vec3(float: Float, v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| float.literal(*x)).collect();
    format!("[{}]", items.join(", "))
}

fn rows(float: Float, m: &Mat3) -> Vec<String> {
    m.iter().map(|r| vec3(float, r)).collect()
}

/// One rule's matrix for a template: its number, its operating point (a comment) and its
/// rows, each printed by the output's language.
#[derive(Serialize)]
pub(crate) struct RuleMatrix {
    pub(crate) rule: usize,
    pub(crate) point: String,
    pub(crate) rows: Vec<String>,
}

/// The rule matrices `ms` of `c`, each row printed by `row`.
pub(crate) fn rule_matrices<T>(
    c: &Controller,
    ms: &[[[T; 3]; 3]],
    row: impl Fn(&[T; 3]) -> String,
) -> Vec<RuleMatrix> {
    ms.iter()
        .zip(&c.points)
        .enumerate()
        .map(|(j, (m, p))| RuleMatrix {
            rule: j + 1,
            point: vec3(Float::F64, p),
            rows: m.iter().map(&row).collect(),
        })
        .collect()
}

/// The feedforward `L_j` of `c` (3 x m each), each row printed by `row`.
pub(crate) fn feedforward_rows(c: &Controller, row: impl Fn(&[f64]) -> String) -> Vec<RuleMatrix> {
    c.l.iter()
        .zip(&c.points)
        .enumerate()
        .map(|(j, (l, p))| RuleMatrix {
            rule: j + 1,
            point: vec3(Float::F64, p),
            rows: l.iter().map(|r| row(r)).collect(),
        })
        .collect()
}

fn matrices(c: &Controller, ms: &[Mat3]) -> Vec<RuleMatrix> {
    rule_matrices(c, ms, |r| vec3(c.float, r))
}

/// One premise variable's grades.
#[derive(Serialize)]
struct Premise {
    /// `x`, `y` or `z`.
    name: &'static str,
    /// Operating values, for the comment.
    values: String,
    /// `let gx = [...];`, laid out at indent 4.
    grades: String,
}

/// The names of the task variables in generated code.
pub(crate) const AXES: [&str; 3] = ["x", "y", "z"];

/// A term's grade as indices into the distinct sigmoids: `(rise, fall)`.
pub(crate) type Grade = (Option<usize>, Option<usize>);

/// The membership functions as every output language needs them: the distinct sigmoids
/// of the premise variables (those with more than one term), in order of first use
/// (partition-form neighbours share one), and each premise's grades.
pub(crate) struct Edges {
    /// `(axis, sigmoid)`.
    pub(crate) sigmoids: Vec<(usize, Sigmoid)>,
    /// `(axis, operating values, grades)` per premise variable.
    pub(crate) premises: Vec<(usize, Vec<f64>, Vec<Grade>)>,
}

pub(crate) fn edges(variables: &[crate::Variable; 3]) -> Edges {
    let mut sigmoids: Vec<(usize, Sigmoid)> = Vec::new();
    let mut premises = Vec::new();
    for (axis, v) in variables.iter().enumerate() {
        if v.terms.len() < 2 {
            continue;
        }
        let mut index = |s: Sigmoid| {
            let same = |(a, t): &(usize, Sigmoid)| {
                *a == axis
                    && t.at.to_bits() == s.at.to_bits()
                    && t.width.to_bits() == s.width.to_bits()
            };
            match sigmoids.iter().position(same) {
                Some(k) => k,
                None => {
                    sigmoids.push((axis, s));
                    sigmoids.len() - 1
                }
            }
        };
        let grades: Vec<Grade> = v
            .terms
            .iter()
            .map(|t: &Term| {
                let rise = t.rise.map(&mut index);
                (rise, t.fall.map(&mut index))
            })
            .collect();
        premises.push((axis, v.values.clone(), grades));
    }
    Edges { sigmoids, premises }
}

/// A grade as an expression over `s[k]`, with `one` the literal 1.
pub(crate) fn grade_expr(g: Grade, one: &str) -> String {
    match g {
        (Some(r), Some(f)) => format!("s[{r}] - s[{f}]"),
        (Some(r), None) => format!("s[{r}]"),
        (None, Some(f)) => format!("{one} - s[{f}]"),
        (None, None) => one.to_string(),
    }
}

/// `v = (x, y, z)` as a pattern binding only the premise variables, e.g. `[x, y, _]`.
pub(crate) fn eta_pattern(e: &Edges) -> String {
    let names: Vec<&str> = (0..3)
        .map(|axis| match e.premises.iter().find(|p| p.0 == axis) {
            Some(_) => AXES[axis],
            None => "_",
        })
        .collect();
    format!("[{}]", names.join(", "))
}

/// The premise variables and the logistic call that evaluates every distinct sigmoid of
/// theirs at once: `let s = logistic([...]);`, its lanes padded with `0.0` to a multiple of
/// [`LANES`] so that the compiler can evaluate them as vectors.
struct Memberships {
    premises: Vec<Premise>,
    logistic: String,
    lanes: usize,
}

/// `(v - at) / width`, written `(v + |at|)` for a negative break point and with the
/// reciprocal of the width (a product is cheaper than a quotient; they differ by an ulp).
/// `literal` prints a number in the output's language.
pub(crate) fn scaled(literal: impl Fn(f64) -> String, v: &str, s: &Sigmoid) -> String {
    let shift = if s.at < 0.0 || (s.at == 0.0 && s.at.is_sign_negative()) {
        format!("{v} + {}", literal(-s.at))
    } else {
        format!("{v} - {}", literal(s.at))
    };
    format!("({shift}) * {}", literal(1.0 / s.width))
}

/// Sigmoid lanes are padded to a multiple of this (four f32 or two f64 to a 128-bit vector).
const LANES: usize = 4;

fn memberships(float: Float, e: &Edges) -> Memberships {
    let premises = e
        .premises
        .iter()
        .map(|(axis, values, grades)| {
            let name = AXES[*axis];
            let g: Vec<String> = grades.iter().map(|g| grade_expr(*g, "1.0")).collect();
            Premise {
                name,
                values: vec3(Float::F64, values),
                grades: format!("let g{name} = {};", array(&g, 4)),
            }
        })
        .collect();
    let mut args: Vec<String> = e
        .sigmoids
        .iter()
        .map(|(axis, s)| scaled(|v| float.literal(v), AXES[*axis], s))
        .collect();
    let lanes = args.len().div_ceil(LANES) * LANES;
    args.resize(lanes, "0.0".to_string());
    Memberships {
        premises,
        logistic: format!("let s = logistic({});", array(&args, 4)),
        lanes,
    }
}

/// `1/n!` for the Taylor polynomial of `e^r` on `|r| <= ln(2)/2`: through `r^7` for f32
/// (truncation `0.347^8/8! < 5e-9`, below an f32 ulp) and `r^13` for f64 (`< 5e-18`).
fn exp_taylor(float: Float) -> Vec<f64> {
    let terms = match float {
        Float::F32 => 8,
        Float::F64 | Float::Fixed => 14,
    };
    let mut fact = 1.0f64;
    (0..terms)
        .map(|n| {
            if n > 0 {
                fact *= f64::from(n);
            }
            1.0 / fact
        })
        .collect()
}

/// Estrin's scheme for `sum_n c[n] r^n` with `n` coefficients: pairs `c[2i] + c[2i+1] r`,
/// then pairs of those with `r^2`, and so on; returns the `let` lines and the name of the
/// result. Its chain of dependent operations is `log2(n)` deep, Horner's `n`.
fn estrin(n: usize) -> (Vec<String>, String) {
    let mut lines = Vec::new();
    let mut terms: Vec<String> = (0..n).map(|i| format!("c[{i}]")).collect();
    let mut power = "r".to_string();
    let mut level = 0;
    while terms.len() > 1 {
        let mut next = Vec::new();
        for (i, pair) in terms.chunks(2).enumerate() {
            match pair {
                [lo, hi] => {
                    let name = format!("p{level}_{i}");
                    lines.push(format!("let {name} = {lo} + {hi} * {power};"));
                    next.push(name);
                }
                [odd] => next.push(odd.clone()),
                _ => {}
            }
        }
        terms = next;
        level += 1;
        if terms.len() > 1 {
            let squared = format!("r{}", 1 << level);
            lines.push(format!("let {squared} = {power} * {power};"));
            power = squared;
        }
    }
    (lines, terms.pop().unwrap_or_else(|| "0.0".to_string()))
}

/// What every output's header says: provenance, description and the certified levels.
pub(crate) fn provenance(c: &Controller) -> Value {
    let sci = |v: f64| format!("{v:e}");
    context! {
        name => c.name.clone(),
        upper => c.name.to_uppercase(),
        description => markdown_literal(&crate::escape_text(&one_line(&c.description))),
        spec_file => crate::escape_text(&c.spec_file),
        spec_sha256 => c.spec_sha256.clone(),
        gains_file => crate::escape_text(&c.gains_file),
        command => crate::escape_text(&c.command),
        version => c.arcsynth_version.clone(),
        rules => c.points.len(),
        inputs => c.b_r[0].len(),
        sigma1 => sci(c.sigma[0]),
        sigma2 => sci(c.sigma[1]),
        eps1 => sci(c.eps[0]),
        eps2 => sci(c.eps[1]),
        margin => format!("{:.3e}", c.margin),
        rendered_check => crate::escape_text(&one_line(&c.rendered_check)),
        has_g => c.g.iter().flatten().flatten().any(|v| *v != 0.0),
    }
}

/// The exponential's constants for a float type: its Taylor coefficients, Estrin's scheme
/// with `decl` before each intermediate (`let` in Rust), and the reduction's constants
/// printed by `literal`.
pub(crate) fn exp_context(float: Float, decl: &str, literal: impl Fn(f64) -> String) -> Value {
    let terms = exp_taylor(float);
    let (lines, result) = estrin(terms.len());
    let f32 = float == Float::F32;
    let pick = |a: f64, b: f64| if f32 { literal(a) } else { literal(b) };
    context! {
        exp_terms => terms.iter().map(|t| literal(*t)).collect::<Vec<_>>(),
        exp_estrin => lines.iter().map(|l| l.replacen("let ", decl, 1)).collect::<Vec<_>>(),
        exp_result => result,
        exp_truncation => if f32 { "5e-9" } else { "5e-18" },
        // e^87 < f32::MAX and e^700 < f64::MAX, and 2^k stays a normal number.
        exp_limit => pick(87.0, 700.0),
        exp_ulps => "2",
        libm_exp => if f32 { "expf" } else { "exp" },
        log2_e => pick(f64::from(std::f32::consts::LOG2_E), std::f64::consts::LOG2_E),
        ln2_hi => pick(f64::from(0.693_145_75f32), 6.931_471_803_691_238e-1),
        ln2_lo => pick(f64::from(1.428_606_8e-6f32), 1.908_214_929_270_587_7e-10),
        round_magic => pick(12_582_912.0, 6_755_399_441_055_744.0),
        mantissa_bits => if f32 { 23 } else { 52 },
        exp_bias => if f32 { 127 } else { 1023 },
        bits_type => if f32 { "uint32_t" } else { "uint64_t" },
    }
}

pub(crate) fn module_context(c: &Controller) -> Value {
    let float = c.float;
    let e = edges(&c.variables);
    let m = memberships(float, &e);
    minijinja::value::merge_maps([
        context! {
            real => float.name(),
            workspace => c.workspace.iter().map(|r| vec3(float, r)).collect::<Vec<_>>(),
            points => c.points.iter().map(|p| vec3(float, p)).collect::<Vec<_>>(),
            f => ser(matrices(c, &c.f)),
            g => ser(matrices(c, &c.g)),
            local_models => ser(matrices(c, &c.local_models)),
            a_r => rows(float, &c.a_r),
            b_r => c.b_r.iter().map(|r| vec3(float, r)).collect::<Vec<_>>(),
            premises => ser(&m.premises),
            logistic_call => m.logistic,
            lanes => m.lanes,
            eta_pattern => eta_pattern(&e),
            example_eta => vec3(float, &c.points[0]),
            integral => c.integral.is_some(),
            k => ser(c.integral.as_ref().map(|i| matrices(c, &i.k))),
            ff => !c.l.is_empty(),
            l => ser(feedforward_rows(c, |r| vec3(float, r))),
            period => c.contract.period.map(|t| float.literal(t)),
            rate => c.contract.period.map(|t| Float::F64.literal(1.0 / t)),
            limit => c.contract.limit.map(|l| vec3(float, &l)),
        },
        provenance(c),
        crate::contract::context(c, (1.0, 1.0)),
        exp_context(float, "let ", |v| float.literal(v)),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_follow_rustfmt_width() {
        let short: Vec<String> = ["1.0 - s0", "s0"]
            .iter()
            .map(std::string::ToString::to_string)
            .collect();
        assert_eq!(array(&short, 4), "[1.0 - s0, s0]");
        let long: Vec<String> = (0..8).map(|k| format!("s{k} - s{}", k + 1)).collect();
        let v = array(&long, 4);
        assert!(v.starts_with("[\n        s0 - s1,\n"), "{v}");
        assert!(v.ends_with(",\n    ]"), "{v}");
    }

    #[test]
    fn estrin_pairs_then_squares() {
        let (lines, result) = estrin(5);
        assert_eq!(
            lines,
            [
                "let p0_0 = c[0] + c[1] * r;",
                "let p0_1 = c[2] + c[3] * r;",
                "let r2 = r * r;",
                "let p1_0 = p0_0 + p0_1 * r2;",
                "let r4 = r2 * r2;",
                "let p2_0 = p1_0 + c[4] * r4;",
            ]
        );
        assert_eq!(result, "p2_0");
    }

    #[test]
    fn negative_breaks_are_added() {
        let s = Sigmoid {
            at: -0.03,
            width: 0.0075,
        };
        assert_eq!(
            scaled(|v| Float::F64.literal(v), "y", &s),
            "(y + 0.03) * 133.33333333333334"
        );
    }
}
