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

/// One premise variable's grade function.
#[derive(Serialize)]
struct Premise {
    /// `x`, `y` or `z`.
    name: &'static str,
    /// Index in `eta`.
    axis: usize,
    /// Number of terms.
    terms: usize,
    /// Operating values, for the doc comment.
    values: String,
    /// `let sK = logistic(...);` lines, one per distinct sigmoid.
    lets: Vec<String>,
    /// The returned array, laid out at indent 4.
    grades: String,
}

/// `(v - at) / width`, written `v + |at|` for a negative break point.
fn scaled(float: Float, s: &Sigmoid) -> String {
    let shift = if s.at < 0.0 || (s.at == 0.0 && s.at.is_sign_negative()) {
        format!("v + {}", float.literal(-s.at))
    } else {
        format!("v - {}", float.literal(s.at))
    };
    format!("({shift}) / {}", float.literal(s.width))
}

fn premise(float: Float, axis: usize, values: &[f64], terms: &[Term]) -> Premise {
    // Distinct sigmoids, in order of first use: partition-form neighbours share one.
    let mut sigmoids: Vec<Sigmoid> = Vec::new();
    let mut index = |s: Sigmoid| match sigmoids
        .iter()
        .position(|t| t.at.to_bits() == s.at.to_bits() && t.width.to_bits() == s.width.to_bits())
    {
        Some(k) => k,
        None => {
            sigmoids.push(s);
            sigmoids.len() - 1
        }
    };
    let grades: Vec<String> = terms
        .iter()
        .map(|t| {
            let rise = t.rise.map(&mut index);
            let fall = t.fall.map(&mut index);
            match (rise, fall) {
                (Some(r), Some(f)) => format!("s{r} - s{f}"),
                (Some(r), None) => format!("s{r}"),
                (None, Some(f)) => format!("1.0 - s{f}"),
                (None, None) => "1.0".to_string(),
            }
        })
        .collect();
    let lets = sigmoids
        .iter()
        .enumerate()
        .map(|(k, s)| format!("let s{k} = logistic({});", scaled(float, s)))
        .collect();
    Premise {
        name: ["x", "y", "z"][axis],
        axis,
        terms: terms.len(),
        values: vec3(Float::F64, values),
        lets,
        grades: array(&grades, 4),
    }
}

pub(crate) fn module_context(c: &Controller) -> Value {
    let float = c.float;
    let premises: Vec<Premise> = c
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.terms.len() > 1)
        .map(|(axis, v)| premise(float, axis, &v.values, &v.terms))
        .collect();
    let pattern: Vec<&str> = (0..3)
        .map(|axis| match premises.iter().find(|p| p.axis == axis) {
            Some(p) => p.name,
            None => "_",
        })
        .collect();
    let has_g = c.g.iter().flatten().flatten().any(|v| *v != 0.0);
    let rules = c.points.len();
    let sci = |v: f64| format!("{v:e}");
    context! {
        name => c.name.clone(),
        description => one_line(&c.description),
        spec_file => c.spec_file.clone(),
        spec_sha256 => c.spec_sha256.clone(),
        gains_file => c.gains_file.clone(),
        command => c.command.clone(),
        version => c.arcsynth_version.clone(),
        real => float.name(),
        exp => match float { Float::F32 => "libm::expf", Float::F64 => "libm::exp" },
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
        premises => ser(&premises),
        eta_pattern => format!("[{}]", pattern.join(", ")),
        example_eta => vec3(float, &c.points[0]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_follow_rustfmt_width() {
        let short: Vec<String> = ["1.0 - s0", "s0"].iter().map(|s| s.to_string()).collect();
        assert_eq!(array(&short, 4), "[1.0 - s0, s0]");
        let long: Vec<String> = (0..8).map(|k| format!("s{k} - s{}", k + 1)).collect();
        let v = array(&long, 4);
        assert!(v.starts_with("[\n        s0 - s1,\n"), "{v}");
        assert!(v.ends_with(",\n    ]"), "{v}");
    }

    #[test]
    fn negative_breaks_are_added() {
        let s = Sigmoid {
            at: -0.03,
            width: 0.0075,
        };
        assert_eq!(scaled(Float::F64, &s), "(v + 0.03) / 0.0075");
    }
}
