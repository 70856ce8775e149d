//! The controller of any arm (`S` sections, any number of tendons): plain data filled by
//! `synth` from an arm's gains file, and its rendering into a `no_std` Rust module and a
//! C99 module.
//!
//! The law is `u = sum_j w_j(eta) (F_j e + G_j eta_r (+ K_j z))` with `F_j`, `G_j`, `K_j`
//! of one row per tendon and `3 S` columns (docs/synthesis.md, "Any arm"). The rule weights
//! are products over every section's memberships, which act on the section's end in the
//! frame of its base; the module finds those local ends from `eta` with the rational end
//! frame of docs/kinematics.md ("The end frame from the tip"): no square root, no
//! trigonometry.

use minijinja::{Value, context};
use serde::Serialize;

use crate::layout::{self, Grade, RuleMatrix, vec3 as list};
use crate::{Float, RenderError, Sigmoid, Variable};

/// The ABI version of an arm's module: `control` takes `[Real; TASK]` positions (every
/// section's end) and returns `[Real; TENDONS]` speeds, so a loader built for one section
/// refuses it.
pub const ABI_VERSION_ARM: u32 = 3;

/// Most sections an arm module renders.
pub const MAX_SECTIONS: usize = 3;

/// One section of the arm and its premises.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSection {
    /// The tendons' distance from the backbone (m).
    pub d: f64,
    /// Its tendons' angles (degrees).
    pub tendon_angles_deg: Vec<f64>,
    /// The box of the section's end in the frame of its base, `[lo, hi]` per axis (m).
    pub workspace: [[f64; 2]; 3],
    /// Memberships of its end's local x, y, z.
    pub variables: [Variable; 3],
}

/// The certified bound on an arm's command: `|u_k| <= speed_k` for every error in the
/// certificate's Lyapunov ellipsoid, which holds every initial error up to `initial_error`.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmBound {
    /// The bound per tendon (m/s).
    pub speed: Vec<f64>,
    /// The largest initial error (m) the ellipsoid holds.
    pub initial_error: f64,
    /// `"proved"` (`A_r = 0`) or `"assumed"`: the ellipsoid's invariance under the
    /// reference.
    pub invariance: String,
}

/// Everything the renderer needs of a certified arm design.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmController {
    /// Module name (a snake_case Rust identifier).
    pub name: String,
    /// The spec's description.
    pub description: String,
    /// Path of the spec, as given to `synth`.
    pub spec_file: String,
    /// SHA-256 of what the design depends on in the spec.
    pub spec_sha256: String,
    /// Path of the gains file the numbers come from.
    pub gains_file: String,
    /// The command that renders this module.
    pub command: String,
    /// arcsynth's version.
    pub arcsynth_version: String,
    /// `F32` or `F64` (no integer module for an arm yet).
    pub float: Float,
    /// The sections, base outwards; rules are the product of every section's x, y, z terms,
    /// section 1's x outermost.
    pub sections: Vec<ArmSection>,
    /// Operating points `eta_j` (`3 S` each), one per rule.
    pub points: Vec<Vec<f64>>,
    /// `F_j`, tendons x `3 S`, by rows.
    pub f: Vec<Vec<Vec<f64>>>,
    /// `G_j`, tendons x `3 S`.
    pub g: Vec<Vec<Vec<f64>>>,
    /// `K_j`, tendons x `3 S`, for a PI design.
    pub k: Option<Vec<Vec<Vec<f64>>>>,
    /// The control period (s) the certificate assumes; required with integral action.
    pub period: Option<f64>,
    /// An orthonormal basis of the commands the arm cannot follow (the complement of the
    /// routing matrix's range; empty with three tendons a section): the module removes
    /// every command's part along them, so that what it sends is consistent to rounding.
    pub inconsistent: Vec<Vec<f64>>,
    /// The clamp per tendon (m/s).
    pub limit: Option<Vec<f64>>,
    /// The command's certified bound, checked for the gains as rendered.
    pub bound: Option<ArmBound>,
    /// H-infinity levels.
    pub sigma: [f64; 2],
    /// `eps1`, `eps2`.
    pub eps: [f64; 2],
    /// The worst slack of the independent check.
    pub margin: f64,
    /// What the independent check found for the gains as this module holds them.
    pub rendered_check: String,
    /// What the whole-workspace proof covered, when there is one (one sentence).
    pub proof: Option<String>,
}

impl ArmController {
    /// `3 S`: the length of `eta`.
    pub fn task(&self) -> usize {
        3 * self.sections.len()
    }

    /// Tendons, sections in order.
    pub fn tendons(&self) -> usize {
        self.sections
            .iter()
            .map(|s| s.tendon_angles_deg.len())
            .sum()
    }

    /// Rules: the product of every premise's term count.
    pub fn rules(&self) -> usize {
        self.sections
            .iter()
            .flat_map(|s| &s.variables)
            .map(|v| v.terms.len())
            .product()
    }
}

fn check_matrices(c: &ArmController, name: &str, ms: &[Vec<Vec<f64>>]) -> Result<(), String> {
    let (rules, rows, cols) = (c.rules(), c.tendons(), c.task());
    let shaped = |m: &Vec<Vec<f64>>| m.len() == rows && m.iter().all(|r| r.len() == cols);
    if ms.len() != rules || !ms.iter().all(shaped) {
        return Err(format!("{rules} rules of {rows} x {cols} {name}"));
    }
    Ok(())
}

/// Whether `c` can be rendered: sizes agree, every number is finite (and an f32 where the
/// module is f32), every sigmoid has a positive width.
pub(crate) fn check(c: &ArmController) -> Result<(), RenderError> {
    let bad = |m: String| Err(RenderError::Invalid(m));
    if !crate::is_module_name(&c.name) {
        return bad(format!("`{}` is not a module name", c.name));
    }
    if c.float == Float::Fixed {
        return bad("an arm's module is rendered in f32 or f64 (no integer module yet)".into());
    }
    if c.sections.is_empty() || c.sections.len() > MAX_SECTIONS {
        return bad(format!("an arm has 1 to {MAX_SECTIONS} sections"));
    }
    let vars = || c.sections.iter().flat_map(|s| &s.variables);
    if c.rules() == 0 || vars().any(|v| v.values.len() != v.terms.len()) {
        return bad("every variable needs one term per operating value".into());
    }
    if c.sections.iter().any(|s| s.tendon_angles_deg.len() < 3) {
        return bad("every section needs at least three tendons".into());
    }
    for (name, ms) in [("F", &c.f), ("G", &c.g)]
        .into_iter()
        .chain(c.k.iter().map(|k| ("K", k)))
    {
        check_matrices(c, name, ms).map_err(RenderError::Invalid)?;
    }
    if c.points.len() != c.rules() || c.points.iter().any(|p| p.len() != c.task()) {
        return bad(format!(
            "{} operating points of {} entries",
            c.rules(),
            c.task()
        ));
    }
    let nullity = c.tendons().saturating_sub(c.task());
    if c.inconsistent.len() != nullity || c.inconsistent.iter().any(|n| n.len() != c.tendons()) {
        return bad(format!(
            "{nullity} inconsistent directions of {} entries",
            c.tendons()
        ));
    }
    if c.period.is_some_and(|t| !(t > 0.0 && t.is_finite())) {
        return bad("the control period must be finite and > 0".into());
    }
    if c.k.is_some() && c.period.is_none() {
        return bad("integral action needs the control period its integrator steps by".into());
    }
    let per_tendon =
        |v: &[f64]| v.len() == c.tendons() && v.iter().all(|x| *x > 0.0 && x.is_finite());
    if c.limit.as_deref().is_some_and(|l| !per_tendon(l)) {
        return bad("one finite tendon-speed limit > 0 per tendon".into());
    }
    if c.bound.as_ref().is_some_and(|b| {
        !(per_tendon(&b.speed) && b.initial_error > 0.0 && b.initial_error.is_finite())
    }) {
        return bad("one finite command bound > 0 per tendon".into());
    }
    crate::check_sigmoids(vars())?;
    let numbers = c
        .points
        .iter()
        .flatten()
        .chain(
            [&c.f, &c.g]
                .into_iter()
                .chain(&c.k)
                .flatten()
                .flatten()
                .flatten(),
        )
        .chain(c.inconsistent.iter().flatten())
        .chain(c.sections.iter().flat_map(|s| s.workspace.iter().flatten()))
        .chain(
            c.sections
                .iter()
                .flat_map(|s| s.tendon_angles_deg.iter().chain([&s.d])),
        )
        .chain(vars().flat_map(|v| &v.values));
    crate::check_constants(c.float, numbers)
}

/// One premise variable: the name of the local coordinate it acts on (`y1`: section 1's
/// end, local y) and its terms' grades over the distinct sigmoids.
struct Premise {
    name: String,
    values: Vec<f64>,
    grades: Vec<Grade>,
}

/// The distinct sigmoids (with the coordinate each acts on) and the premises of `c`, in
/// rule order: the variables of one term are left out (their grade is 1).
fn premises(c: &ArmController) -> (Vec<(String, Sigmoid)>, Vec<Premise>) {
    let mut sigmoids = Vec::new();
    let mut premises = Vec::new();
    for (s, section) in c.sections.iter().enumerate() {
        let e = layout::edges(&section.variables);
        let offset = sigmoids.len();
        let name = |axis: usize| format!("{}{}", layout::AXES[axis], s + 1);
        sigmoids.extend(e.sigmoids.iter().map(|(axis, sg)| (name(*axis), *sg)));
        for (axis, values, grades) in e.premises {
            let shift = |g: Option<usize>| g.map(|k| k + offset);
            premises.push(Premise {
                name: name(axis),
                values,
                grades: grades.iter().map(|(r, f)| (shift(*r), shift(*f))).collect(),
            });
        }
    }
    (sigmoids, premises)
}

/// Rule `j`'s weight as a product of the premises' grades, `g` followed by the premise's
/// name indexed by its term (`gy1[0] * gy2[2]`); `"1.0"` for a single rule.
fn rule_products(premises: &[Premise], rules: usize) -> Vec<String> {
    (0..rules)
        .map(|j| {
            let mut rest = j;
            let mut factors: Vec<String> = premises
                .iter()
                .rev()
                .map(|p| {
                    let n = p.grades.len();
                    let t = rest % n;
                    rest /= n;
                    format!("g{}[{t}]", p.name)
                })
                .collect();
            factors.reverse();
            if factors.is_empty() {
                "1.0".to_string()
            } else {
                factors.join(" * ")
            }
        })
        .collect()
}

/// Every local coordinate the premises read, `_` for the others: `[[_, y1, _], [_, y2, _]]`.
fn ends_pattern(c: &ArmController, premises: &[Premise]) -> Vec<Vec<String>> {
    (1..=c.sections.len())
        .map(|s| {
            layout::AXES
                .iter()
                .map(|a| {
                    let name = format!("{a}{s}");
                    if premises.iter().any(|p| p.name == name) {
                        name
                    } else {
                        "_".to_string()
                    }
                })
                .collect()
        })
        .collect()
}

/// A matrix's rows, each printed by `row`.
fn rows_of(m: &[Vec<f64>], row: &impl Fn(&[f64]) -> String) -> Vec<String> {
    m.iter().map(|r| row(r)).collect()
}

fn rule_matrices(
    c: &ArmController,
    ms: &[Vec<Vec<f64>>],
    row: &impl Fn(&[f64]) -> String,
) -> Vec<RuleMatrix> {
    ms.iter()
        .zip(&c.points)
        .enumerate()
        .map(|(j, (m, p))| RuleMatrix {
            rule: j + 1,
            point: list(Float::F64, p),
            rows: rows_of(m, row),
        })
        .collect()
}

#[derive(Serialize)]
struct PremiseLines {
    name: String,
    values: String,
    grades: Vec<String>,
}

/// Everything an arm's templates show, each number printed by `literal` and each row by
/// `row`; `one` is the literal 1 of the output's language.
fn context_with(
    c: &ArmController,
    literal: &impl Fn(f64) -> String,
    row: &impl Fn(&[f64]) -> String,
    one: &str,
) -> Value {
    let (sigmoids, premises) = premises(c);
    let args: Vec<String> = sigmoids
        .iter()
        .map(|(v, s)| layout::scaled(literal, v, s))
        .collect();
    let lanes = args.len().div_ceil(4) * 4;
    let mut padded = args.clone();
    padded.resize(lanes, literal(0.0));
    let double = |v: f64| Float::F64.literal(v);
    let tendon_section: Vec<usize> = c
        .sections
        .iter()
        .enumerate()
        .flat_map(|(s, sec)| std::iter::repeat_n(s + 1, sec.tendon_angles_deg.len()))
        .collect();
    let sci = |v: f64| format!("{v:e}");
    context! {
        name => c.name.clone(),
        upper => c.name.to_uppercase(),
        description => layout::markdown_literal(&crate::escape_text(&layout::one_line(&c.description))),
        spec_file => crate::escape_text(&c.spec_file),
        spec_sha256 => c.spec_sha256.clone(),
        gains_file => crate::escape_text(&c.gains_file),
        command => crate::escape_text(&c.command),
        version => c.arcsynth_version.clone(),
        abi_version => ABI_VERSION_ARM,
        real => c.float.name(),
        c_real => c.float.c_name(),
        real_size => if c.float == Float::F32 { 4 } else { 8 },
        sections => c.sections.len(),
        task => c.task(),
        tendons => c.tendons(),
        states => if c.k.is_some() { 2 * c.task() } else { c.task() },
        rules => c.rules(),
        sigma1 => sci(c.sigma[0]),
        sigma2 => sci(c.sigma[1]),
        eps1 => sci(c.eps[0]),
        eps2 => sci(c.eps[1]),
        margin => format!("{:.3e}", c.margin),
        rendered_check => crate::escape_text(&layout::one_line(&c.rendered_check)),
        proof => c.proof.as_deref().map(|p| crate::escape_text(&layout::one_line(p))),
        tendon_section => tendon_section,
        tendon_angles => c.sections.iter().flat_map(|s| s.tendon_angles_deg.iter().map(|v| double(*v))).collect::<Vec<_>>(),
        tendon_radius => c.sections.iter().flat_map(|s| std::iter::repeat_n(double(s.d), s.tendon_angles_deg.len())).collect::<Vec<_>>(),
        workspace => c.sections.iter().map(|s| s.workspace.iter().map(|r| row(r)).collect::<Vec<_>>()).collect::<Vec<_>>(),
        points => c.points.iter().map(|p| row(p)).collect::<Vec<_>>(),
        f => layout::ser(rule_matrices(c, &c.f, row)),
        g => layout::ser(rule_matrices(c, &c.g, row)),
        has_g => c.g.iter().flatten().flatten().any(|v| *v != 0.0),
        integral => c.k.is_some(),
        k => layout::ser(c.k.as_ref().map(|k| rule_matrices(c, k, row))),
        period => c.period.map(literal),
        period_ns => c.period.map_or(0, |t| (t * 1e9).round() as u64),
        rate => c.period.map(|t| double(1.0 / t)),
        limit => c.limit.as_ref().map(|l| row(l)),
        inconsistent => c.inconsistent.iter().map(|n| row(n)).collect::<Vec<_>>(),
        limit_text => c.limit.as_ref().map(|l| l.iter().map(|v| double(*v)).collect::<Vec<_>>().join(", ")),
        bound => c.bound.as_ref().map(|b| b.speed.iter().map(|v| double(*v)).collect::<Vec<_>>()),
        bound_text => c.bound.as_ref().map(|b| b.speed.iter().map(|v| format!("{v:.4e}")).collect::<Vec<_>>().join(", ")),
        bound_error => c.bound.as_ref().map(|b| double(b.initial_error)),
        bound_invariance => c.bound.as_ref().map(|b| if b.invariance == "proved" { "proved invariant (A_r = 0)" } else { "assumed invariant" }),
        logistic_args => padded,
        sigmoid_count => args.len(),
        lanes => lanes,
        premises => layout::ser(premises.iter().map(|p| PremiseLines {
            name: p.name.clone(),
            values: list(Float::F64, &p.values),
            grades: p.grades.iter().map(|g| layout::grade_expr(*g, one)).collect(),
        }).collect::<Vec<_>>()),
        weights => rule_products(&premises, c.rules()),
        example_eta => row(&c.points[0]),
        eta_names => (1..=c.sections.len()).flat_map(|s| layout::AXES.map(|a| format!("e{a}{s}"))).collect::<Vec<_>>(),
        chain => (1..=c.sections.len()).map(|n| context! { n => n, frame => n < c.sections.len() }).collect::<Vec<_>>(),
        ends_pattern => ends_pattern(c, &premises),
    }
}

/// The Rust module's template context.
fn rust_context(c: &ArmController) -> Value {
    let float = c.float;
    let literal = |v: f64| float.literal(v);
    let row = |r: &[f64]| list(float, r);
    minijinja::value::merge_maps([
        context_with(c, &literal, &row, "1.0"),
        layout::exp_context(float, "let ", literal),
    ])
}

/// The C module's template context.
fn c_context(c: &ArmController) -> Value {
    let float = c.float;
    let literal = |v: f64| float.c_literal(v);
    let row = |r: &[f64]| {
        let items: Vec<String> = r.iter().map(|x| float.c_literal(*x)).collect();
        format!("{{{}}}", items.join(", "))
    };
    let one = float.c_literal(1.0);
    let line = |s: &str| crate::layout_c::comment(&crate::escape_text(&layout::one_line(s)));
    let path = |s: &str| crate::layout_c::comment(&crate::escape_text(s));
    // `merge_maps`: a later map's keys replace an earlier one's.
    minijinja::value::merge_maps([
        context_with(c, &literal, &row, &one),
        layout::exp_context(float, "const real ", literal),
        context! {
            zero => float.c_literal(0.0),
            one => one.clone(),
            two => float.c_literal(2.0),
            description => line(&c.description),
            spec_file => path(&c.spec_file),
            gains_file => path(&c.gains_file),
            command => path(&c.command),
            rendered_check => line(&c.rendered_check),
            proof => c.proof.as_deref().map(line),
        },
    ])
}

/// The arm module's Rust template.
pub const ARM_TEMPLATE: &str = include_str!("../../templates/arm.rs.j2");
/// The arm module's C header template.
pub const ARM_C_HEADER_TEMPLATE: &str = include_str!("../../templates/arm.h.j2");
/// The arm module's C source template.
pub const ARM_C_SOURCE_TEMPLATE: &str = include_str!("../../templates/arm.c.j2");

/// Renders the arm's `no_std` Rust module `<name>.rs`.
pub fn render_arm_module(c: &ArmController) -> Result<String, RenderError> {
    check(c)?;
    crate::render(ARM_TEMPLATE, "arm.rs", rust_context(c))
}

/// Renders the arm's C99 module `<name>.h`, `<name>.c`.
pub fn render_arm_c(c: &ArmController) -> Result<crate::CModule, RenderError> {
    check(c)?;
    if c.name.starts_with('_') {
        return Err(RenderError::Invalid(format!(
            "`{}` cannot name a C module: C reserves names beginning with `_`",
            c.name
        )));
    }
    let ctx = c_context(c);
    Ok(crate::CModule {
        header: crate::render(ARM_C_HEADER_TEMPLATE, "arm.h", ctx.clone())?,
        source: crate::render(ARM_C_SOURCE_TEMPLATE, "arm.c", ctx)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Term;

    /// Two sections of three tendons, two rules (section 2's y), made-up gains.
    fn tiny() -> ArmController {
        let one = || Variable {
            values: vec![0.0375],
            terms: vec![Term {
                rise: None,
                fall: None,
            }],
        };
        let edge = Some(Sigmoid {
            at: 0.0,
            width: 0.01,
        });
        let y = Variable {
            values: vec![-0.02, 0.02],
            terms: vec![
                Term {
                    rise: None,
                    fall: edge,
                },
                Term {
                    rise: edge,
                    fall: None,
                },
            ],
        };
        let section = |variables| ArmSection {
            d: 0.005,
            tendon_angles_deg: vec![90.0, 210.0, 330.0],
            workspace: [[0.015, 0.06], [-0.05, 0.05], [0.05, 0.1]],
            variables,
        };
        let gain = |s: f64| vec![vec![-1.0 - s, 0.5, 0.0, 0.1, 0.0, 0.2]; 6];
        ArmController {
            name: "tiny_arm".into(),
            description: "a test arm".into(),
            spec_file: "tiny.toml".into(),
            spec_sha256: "0".repeat(64),
            gains_file: "tiny.gains.toml".into(),
            command: "synth solve tiny.toml".into(),
            arcsynth_version: "0.1.0".into(),
            float: Float::F32,
            sections: vec![section([one(), one(), one()]), section([one(), y, one()])],
            points: vec![vec![0.03, 0.0, 0.075, 0.1, 0.0, 0.11]; 2],
            f: vec![gain(0.0), gain(1.0)],
            g: vec![vec![vec![0.0; 6]; 6]; 2],
            k: None,
            inconsistent: Vec::new(),
            period: Some(0.025),
            limit: Some(vec![0.3; 6]),
            bound: None,
            sigma: [1.0, 1.0],
            eps: [1e-3, 1e-3],
            margin: 0.05,
            rendered_check: "checked".into(),
            proof: None,
        }
    }

    #[test]
    fn an_arm_renders_in_both_languages() {
        let mut c = tiny();
        for float in [Float::F32, Float::F64] {
            c.float = float;
            let rust = render_arm_module(&c).unwrap();
            assert!(rust.contains("pub const TASK: usize = 6;"), "{rust}");
            assert!(
                rust.contains("gy2[0],") && rust.contains("fn end_frame"),
                "{rust}"
            );
            let m = render_arm_c(&c).unwrap();
            assert!(m.header.contains("#define TINY_ARM_TENDONS 6"));
            assert!(m.source.contains("w[1] = gy2[1];"), "{}", m.source);
        }
    }

    #[test]
    fn inconsistent_data_is_refused() {
        let bad = |edit: &dyn Fn(&mut ArmController)| {
            let mut c = tiny();
            edit(&mut c);
            assert!(matches!(
                render_arm_module(&c),
                Err(RenderError::Invalid(_))
            ));
        };
        bad(&|c| c.float = Float::Fixed);
        bad(&|c| {
            c.f.pop();
        });
        bad(&|c| c.g[0][0].push(1.0));
        bad(&|c| c.inconsistent = vec![vec![0.5; 6]]);
        bad(&|c| c.limit = Some(vec![0.3; 5]));
        bad(&|c| {
            c.k = Some(c.f.clone());
            c.period = None;
        });
        bad(&|c| c.f[1][2][3] = f64::NAN);
        bad(&|c| c.f[1][2][3] = 1e39);
        bad(&|c| c.sections[0].tendon_angles_deg.truncate(2));
    }
}
