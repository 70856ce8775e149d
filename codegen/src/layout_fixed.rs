//! The integer-only Rust module's context, and the numbers its C twin shares.

use minijinja::{Value, context};
use serde::Serialize;

use crate::Controller;
use crate::fixed::{FRAC_BITS, FixedDesign, TABLE_SPAN};
use crate::layout::{self, AXES, ser};

/// Table entries per line.
const TABLE_PER_LINE: usize = 8;

/// The table as lines of `TABLE_PER_LINE` comma-terminated entries.
pub(crate) fn table_lines(table: &[i32]) -> Vec<String> {
    table
        .chunks(TABLE_PER_LINE)
        .map(|c| {
            c.iter()
                .map(|v| format!("{v},"))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect()
}

/// `v > 0` rounded up to 4 significant digits (a printed bound never understates).
fn round_up(v: f64) -> f64 {
    let scale = 10f64.powi(v.log10().floor() as i32 - 3);
    (v / scale).ceil() * scale
}

/// The metres of a position unit and the m/s of a speed unit.
pub(crate) fn units(d: &FixedDesign) -> (f64, f64) {
    (2f64.powi(-d.position_shift), 2f64.powi(-d.speed_shift))
}

/// The clamp in speed units: `floor(mu_k / SPEED_LSB)`, at most `i32::MAX` (a limit the
/// command cannot reach). The exact law clamped to these same values is what
/// `ERROR_BOUND` compares against (clamping is 1-Lipschitz).
pub(crate) fn limit_units(c: &Controller, d: &FixedDesign) -> Option<[i32; 3]> {
    let lsb = 2f64.powi(-d.speed_shift);
    c.contract
        .limit
        .map(|l| l.map(|mu| (mu / lsb).floor().min(f64::from(i32::MAX)) as i32))
}

/// The design's formats and bounds, printed (shared by the Rust and C templates).
pub(crate) fn numbers(d: &FixedDesign) -> Value {
    let speed_lsb = 2f64.powi(-d.speed_shift);
    let bound_lsb = (d.error_bound / speed_lsb).ceil();
    context! {
        position_shift => d.position_shift,
        speed_shift => d.speed_shift,
        position_lsb => format!("{:?}", 2f64.powi(-d.position_shift)),
        speed_lsb => format!("{speed_lsb:?}"),
        error_bound => format!("{:.3e}", round_up(d.error_bound)),
        error_bound_lsb => bound_lsb as u64,
        error_percent => format!("{:.4}", 100.0 * d.error_bound / d.largest_command),
        input_limit => d.input_limit,
        gain_shift => d.gain_shift,
        output_shift => d.output_shift,
        frac_bits => FRAC_BITS,
        sub_bits => crate::fixed::SUB_BITS,
        intervals => d.intervals(),
        table_span => format!("{TABLE_SPAN:?}"),
        table_last => d.table[d.intervals()],
    }
}

#[derive(Serialize)]
struct Premise {
    name: &'static str,
    values: String,
    grades: String,
}

/// `[a, b, c]`.
fn brackets<T: ToString>(v: &[T]) -> String {
    let items: Vec<String> = v.iter().map(ToString::to_string).collect();
    format!("[{}]", items.join(", "))
}

/// `v - at`, written `v + |at|` for a negative `at`.
/// `v 2^SUB_BITS - at` for axis `v`, written `+ |at|` for a negative `at`.
pub(crate) fn offset(v: &str, at: i64) -> String {
    let scale = 1u32 << crate::fixed::SUB_BITS;
    if at < 0 {
        format!("{v} * {scale} + {}", at.unsigned_abs())
    } else {
        format!("{v} * {scale} - {at}")
    }
}

pub(crate) fn module_context(c: &Controller, d: &FixedDesign) -> Value {
    let e = layout::edges(&c.variables);
    let units = |v: f64| (v * 2f64.powi(d.position_shift)).round() as i32;
    let matrices = |ms: &[[[i32; 3]; 3]]| layout::rule_matrices(c, ms, |r| brackets(r));
    let calls: Vec<String> = d
        .sigmoids
        .iter()
        .map(|s| {
            format!(
                "sigmoid({}, {}, {}, {})",
                offset(AXES[s.axis], s.at),
                s.k,
                s.ks,
                s.clamp
            )
        })
        .collect();
    let premises: Vec<Premise> = e
        .premises
        .iter()
        .map(|(axis, values, grades)| {
            let g: Vec<String> = grades
                .iter()
                .map(|g| layout::grade_expr(*g, "one"))
                .collect();
            Premise {
                name: AXES[*axis],
                values: format!("{values:?}"),
                grades: format!("let g{} = {};", AXES[*axis], brackets(&g)),
            }
        })
        .collect();
    let sigmoid_lines = if calls.is_empty() {
        Vec::new()
    } else {
        let mut lines = vec!["let s = [".to_string()];
        lines.extend(calls.iter().map(|c| format!("    {c},")));
        lines.push("];".to_string());
        lines
    };
    let second = c.points.get(1).unwrap_or(&c.points[0]);
    minijinja::value::merge_maps([
        context! {
            workspace => c.workspace.iter().map(|r| brackets(&r.map(units))).collect::<Vec<_>>(),
            points => c.points.iter().map(|p| brackets(&p.map(units))).collect::<Vec<_>>(),
            f => ser(matrices(&d.f)),
            g => ser(matrices(&d.g)),
            premises => ser(premises),
            sigmoid_lines => sigmoid_lines,
            eta_pattern => layout::eta_pattern(&e),
            table => table_lines(&d.table),
            example_eta => format!("{:?}", c.points[0]),
            example_eta_r => format!("{second:?}"),
            limit => limit_units(c, d).map(|l| brackets(&l)),
        },
        numbers(d),
        layout::provenance(c),
        crate::contract::context(c, crate::layout_fixed::units(d)),
    ])
}
