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

fn vec3(float: Float, v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| float.literal(*x)).collect();
    format!("[{}]", items.join(", "))
}

fn rows(float: Float, m: &Mat3) -> Vec<String> {
    m.iter().map(|r| vec3(float, r)).collect()
}

#[derive(Serialize)]
struct RuleMatrix {
    rule: usize,
    point: String,
    rows: Vec<String>,
}

fn matrices(c: &Controller, ms: &[Mat3]) -> Vec<RuleMatrix> {
    ms.iter()
        .zip(&c.points)
        .enumerate()
        .map(|(j, (m, p))| RuleMatrix {
            rule: j + 1,
            point: vec3(Float::F64, p),
            rows: rows(c.float, m),
        })
        .collect()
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

/// The premise variables (those with more than one term) and the logistic call that
/// evaluates every distinct sigmoid of theirs at once: `let s = logistic([...]);`, its
/// lanes padded with `0.0` to a multiple of [`LANES`] so that the compiler can evaluate
/// them as vectors.
struct Memberships {
    premises: Vec<Premise>,
    logistic: String,
    lanes: usize,
}

/// `(v - at) / width`, written `(v + |at|)` for a negative break point and with the
/// reciprocal of the width (a product is cheaper than a quotient; they differ by an ulp).
fn scaled(float: Float, v: &str, s: &Sigmoid) -> String {
    let shift = if s.at < 0.0 || (s.at == 0.0 && s.at.is_sign_negative()) {
        format!("{v} + {}", float.literal(-s.at))
    } else {
        format!("{v} - {}", float.literal(s.at))
    };
    format!("({shift}) * {}", float.literal(1.0 / s.width))
}

/// Sigmoid lanes are padded to a multiple of this (four f32 or two f64 to a 128-bit vector).
const LANES: usize = 4;

fn memberships(float: Float, variables: &[crate::Variable; 3]) -> Memberships {
    let mut sigmoids: Vec<(usize, Sigmoid)> = Vec::new();
    let mut premises = Vec::new();
    for (axis, v) in variables.iter().enumerate() {
        if v.terms.len() < 2 {
            continue;
        }
        let name = ["x", "y", "z"][axis];
        // Distinct sigmoids, in order of first use: partition-form neighbours share one.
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
        let grades: Vec<String> = v
            .terms
            .iter()
            .map(|t: &Term| {
                let rise = t.rise.map(&mut index);
                let fall = t.fall.map(&mut index);
                match (rise, fall) {
                    (Some(r), Some(f)) => format!("s[{r}] - s[{f}]"),
                    (Some(r), None) => format!("s[{r}]"),
                    (None, Some(f)) => format!("1.0 - s[{f}]"),
                    (None, None) => "1.0".to_string(),
                }
            })
            .collect();
        premises.push(Premise {
            name,
            values: vec3(Float::F64, &v.values),
            grades: format!("let g{name} = {};", array(&grades, 4)),
        });
    }
    let mut args: Vec<String> = sigmoids
        .iter()
        .map(|(axis, s)| scaled(float, ["x", "y", "z"][*axis], s))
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
fn exp_taylor(float: Float) -> Vec<String> {
    let terms = match float {
        Float::F32 => 8,
        Float::F64 => 14,
    };
    let mut fact = 1.0f64;
    (0..terms)
        .map(|n| {
            if n > 0 {
                fact *= f64::from(n);
            }
            float.literal(1.0 / fact)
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

pub(crate) fn module_context(c: &Controller) -> Value {
    let float = c.float;
    let m = memberships(float, &c.variables);
    let pattern: Vec<&str> = (0..3)
        .map(|axis| {
            let name = ["x", "y", "z"][axis];
            match m.premises.iter().find(|p| p.name == name) {
                Some(p) => p.name,
                None => "_",
            }
        })
        .collect();
    let has_g = c.g.iter().flatten().flatten().any(|v| *v != 0.0);
    let rules = c.points.len();
    let sci = |v: f64| format!("{v:e}");
    context! {
        name => c.name.clone(),
        description => crate::escape_text(&one_line(&c.description)),
        spec_file => crate::escape_text(&c.spec_file),
        spec_sha256 => c.spec_sha256.clone(),
        gains_file => crate::escape_text(&c.gains_file),
        command => crate::escape_text(&c.command),
        version => c.arcsynth_version.clone(),
        real => float.name(),
        exp_terms => exp_taylor(float),
        exp_estrin => estrin(exp_taylor(float).len()).0,
        exp_result => estrin(exp_taylor(float).len()).1,
        exp_truncation => match float { Float::F32 => "5e-9", Float::F64 => "5e-18" },
        // e^87 < f32::MAX and e^700 < f64::MAX, and 2^k stays a normal number.
        exp_limit => match float { Float::F32 => "87.0", Float::F64 => "700.0" },
        exp_ulps => match float { Float::F32 => "2", Float::F64 => "2" },
        libm_exp => match float { Float::F32 => "expf", Float::F64 => "exp" },
        ln2_hi => match float { Float::F32 => "0.693_145_75", Float::F64 => "6.931_471_803_691_238e-1" },
        ln2_lo => match float { Float::F32 => "1.428_606_8e-6", Float::F64 => "1.908_214_929_270_587_7e-10" },
        round_magic => match float { Float::F32 => "12_582_912.0", Float::F64 => "6_755_399_441_055_744.0" },
        mantissa_bits => match float { Float::F32 => 23, Float::F64 => 52 },
        exp_bias => match float { Float::F32 => 127, Float::F64 => 1023 },
        rules => rules,
        inputs => c.b_r[0].len(),
        sigma1 => sci(c.sigma[0]),
        sigma2 => sci(c.sigma[1]),
        eps1 => sci(c.eps[0]),
        eps2 => sci(c.eps[1]),
        margin => format!("{:.3e}", c.margin),
        workspace => c.workspace.iter().map(|r| vec3(float, r)).collect::<Vec<_>>(),
        points => c.points.iter().map(|p| vec3(float, p)).collect::<Vec<_>>(),
        f => ser(matrices(c, &c.f)),
        g => ser(matrices(c, &c.g)),
        has_g => has_g,
        local_models => ser(matrices(c, &c.local_models)),
        a_r => rows(float, &c.a_r),
        b_r => c.b_r.iter().map(|r| vec3(float, r)).collect::<Vec<_>>(),
        premises => ser(&m.premises),
        logistic_call => m.logistic,
        lanes => m.lanes,
        eta_pattern => format!("[{}]", pattern.join(", ")),
        example_eta => vec3(float, &c.points[0]),
    }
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
            scaled(Float::F64, "y", &s),
            "(y + 0.03) * 133.33333333333334"
        );
    }
}
