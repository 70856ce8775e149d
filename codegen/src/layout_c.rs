//! The C templates' contexts: the float module (`float_context`) and the integer-only one
//! (`fixed_context`), every number printed as a C literal.

use minijinja::{Value, context};
use serde::Serialize;

use crate::fixed::FixedDesign;
use crate::layout::{self, AXES, Edges, ser};
use crate::{Controller, Float, Mat3};

/// `text` safe inside a C block comment: no `*/` or `/*` (which `-Wcomment` rejects), and
/// no two `?` in a row, so no trigraph (`??/` would splice lines): a backslash goes between
/// every pair, in runs of any length.
pub(crate) fn comment(text: &str) -> String {
    let text = text.replace("*/", "*\\/").replace("/*", "/\\*");
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        out.push(c);
        if c == '?' && chars.peek() == Some(&'?') {
            out.push('\\');
        }
    }
    out
}

/// The header fields that come from user input, made safe for C comments: the description
/// and the check on one line, paths and the command with their control characters
/// escaped, exactly as the Rust module shows them.
fn c_provenance(c: &Controller) -> Value {
    let line = |s: &str| comment(&crate::escape_text(&layout::one_line(s)));
    let path = |s: &str| comment(&crate::escape_text(s));
    // `merge_maps`: a later map's keys replace an earlier one's.
    minijinja::value::merge_maps([
        layout::provenance(c),
        context! {
            description => line(&c.description),
            spec_file => path(&c.spec_file),
            gains_file => path(&c.gains_file),
            command => path(&c.command),
            rendered_check => line(&c.rendered_check),
        },
    ])
}

/// `{a, b, c}`.
fn braces(items: impl IntoIterator<Item = String>) -> String {
    format!("{{{}}}", items.into_iter().collect::<Vec<_>>().join(", "))
}

/// The rule matrices `ms` of `c`, each row `{a, b, c}` of `literal`s.
fn matrices<T: Copy>(
    c: &Controller,
    ms: &[[[T; 3]; 3]],
    literal: impl Fn(T) -> String,
) -> Vec<layout::RuleMatrix> {
    layout::rule_matrices(c, ms, |r| braces(r.iter().map(|v| literal(*v))))
}

#[derive(Serialize)]
struct Premise {
    name: &'static str,
    values: String,
    grades: String,
    count: usize,
}

/// The premises' grade arrays as C declarations of `ty`, with `one` the literal 1.
fn premises(e: &Edges, ty: &str, one: &str) -> Vec<Premise> {
    e.premises
        .iter()
        .map(|(axis, values, grades)| {
            let name = AXES[*axis];
            let g = grades.iter().map(|g| layout::grade_expr(*g, one));
            Premise {
                name,
                values: format!("{values:?}"),
                grades: format!("const {ty} g{name}[{}] = {};", grades.len(), braces(g)),
                count: grades.len(),
            }
        })
        .collect()
}

/// `const <ty> x = eta[0];` for every premise variable.
fn input_lines(e: &Edges, ty: &str) -> Vec<String> {
    e.premises
        .iter()
        .map(|(axis, ..)| format!("const {ty} {} = eta[{axis}];", AXES[*axis]))
        .collect()
}

/// The float module's context.
pub(crate) fn float_context(c: &Controller) -> Value {
    let float = c.float;
    let lit = |v: f64| float.c_literal(v);
    let e = layout::edges(&c.variables);
    let sigmoid_lines: Vec<String> = e
        .sigmoids
        .iter()
        .enumerate()
        .map(|(k, (axis, s))| {
            format!(
                "s[{k}] = logistic({});",
                layout::scaled(lit, AXES[*axis], s)
            )
        })
        .collect();
    let vec = |v: &[f64]| braces(v.iter().map(|x| lit(*x)));
    let mat = |m: &Mat3| m.iter().map(|r| vec(r)).collect::<Vec<_>>();
    minijinja::value::merge_maps([
        context! {
            c_real => float.c_name(),
            zero => lit(0.0),
            negative_zero => lit(-0.0),
            one => lit(1.0),
            workspace => c.workspace.iter().map(|r| vec(r)).collect::<Vec<_>>(),
            points => c.points.iter().map(|p| vec(p)).collect::<Vec<_>>(),
            f => ser(matrices(c, &c.f, lit)),
            g => ser(matrices(c, &c.g, lit)),
            local_models => ser(matrices(c, &c.local_models, lit)),
            a_r => mat(&c.a_r),
            b_r => c.b_r.iter().map(|r| vec(r)).collect::<Vec<_>>(),
            g_note => g_note(c),
            premises => ser(premises(&e, "real", &lit(1.0))),
            input_lines => input_lines(&e, "real"),
            sigmoid_count => e.sigmoids.len(),
            sigmoid_lines => sigmoid_lines,
            integral => c.integral.is_some(),
            k => ser(c.integral.as_ref().map(|i| matrices(c, &i.k, lit))),
            ff => !c.l.is_empty(),
            l => ser(layout::feedforward_rows(c, |r| vec(r))),
            period => c.contract.period.map(lit),
            rate => c.contract.period.map(|t| Float::F64.literal(1.0 / t)),
            limit => c.contract.limit.map(|l| vec(&l)),
        },
        crate::contract::context(c, (1.0, 1.0)),
        c_provenance(c),
        layout::exp_context(float, "const real ", lit),
    ])
}

fn g_note(c: &Controller) -> &'static str {
    if c.g.iter().flatten().flatten().all(|v| *v == 0.0) {
        ": all exactly 0 (A_r = 0, so N_j = 0 is optimal and the synthesis dropped it)"
    } else {
        ""
    }
}

/// The integer-only module's context, shared by its C header and source.
pub(crate) fn fixed_context(c: &Controller, d: &FixedDesign) -> Value {
    let e = layout::edges(&c.variables);
    let int = |v: i32| v.to_string();
    let sigmoid_lines: Vec<String> = d
        .sigmoids
        .iter()
        .enumerate()
        .map(|(k, s)| {
            format!(
                "const int64_t s{k} = sigmoid({}, {}, {}u, {});",
                crate::layout_fixed::offset(AXES[s.axis], s.at),
                s.k,
                s.ks,
                s.clamp
            )
        })
        .collect();
    // The grades read `s[k]`; in C the sigmoids are named `s0`, `s1`, ...
    let mut ps = premises(&e, "int64_t", "one");
    for p in &mut ps {
        for k in (0..e.sigmoids.len()).rev() {
            p.grades = p.grades.replace(&format!("s[{k}]"), &format!("s{k}"));
        }
    }
    let units = |v: f64| (v * 2f64.powi(d.position_shift)).round() as i32;
    minijinja::value::merge_maps([
        context! {
            workspace => c.workspace.iter().map(|r| braces(r.iter().map(|v| int(units(*v))))).collect::<Vec<_>>(),
            points => c.points.iter().map(|p| braces(p.iter().map(|v| int(units(*v))))).collect::<Vec<_>>(),
            f => ser(matrices(c, &d.f, int)),
            g => ser(matrices(c, &d.g, int)),
            g_note => g_note(c),
            premises => ser(ps),
            input_lines => input_lines(&e, "int64_t"),
            sigmoid_lines => sigmoid_lines,
            table => crate::layout_fixed::table_lines(&d.table),
            limit => crate::layout_fixed::limit_units(c, d).map(|l| braces(l.iter().map(|v| int(*v)))),
        },
        crate::layout_fixed::numbers(d),
        crate::contract::context(c, crate::layout_fixed::units(d)),
        c_provenance(c),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_cannot_be_closed_from_input() {
        assert_eq!(comment("a */ b /* c ??/"), "a *\\/ b /\\* c ?\\?/");
        // No `??` survives a run of three or more.
        assert_eq!(comment("???/"), "?\\?\\?/");
        for run in 2..7 {
            assert!(!comment(&"?".repeat(run)).contains("??"), "{run}");
        }
    }
}
