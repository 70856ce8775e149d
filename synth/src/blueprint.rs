//! What the renderer takes from the spec alone, before any gains: the controller's
//! memberships, operating points, levels and contract ([`bare`]), and the integer design
//! the generator makes for given gains ([`fixed_design`]), which the synthesis needs to know
//! what an integer module holds. Below both the synthesis and `crate::emit`, so neither
//! depends on the other.

use codegen::{Controller, Float, Sigmoid, Term, Variable};

use crate::membership;
use crate::spec::{FloatType, Spec};

/// What the renderer's input takes from the spec alone: no gains (empty `f`, `g`), the
/// spec's operating points, its levels, no provenance beyond its name and hash.
pub fn bare(spec: &Spec) -> Controller {
    let variables = variables(&spec.model.rules);
    let s = &spec.synthesis;
    Controller {
        name: spec.name.clone(),
        description: spec.description.clone(),
        spec_file: String::new(),
        spec_sha256: spec.design_sha256.clone(),
        gains_file: String::new(),
        command: String::new(),
        arcsynth_version: crate::ARCSYNTH_VERSION.to_string(),
        float: float_of(spec.output.float),
        workspace: spec.workspace.axes(),
        variables,
        points: spec.model.local.iter().map(|m| m.point).collect(),
        f: Vec::new(),
        g: Vec::new(),
        l: Vec::new(),
        local_models: spec.model.local.iter().map(|m| m.b).collect(),
        a_r: spec.reference.a_r,
        b_r: spec.reference.b_r.clone(),
        sigma: [s.sigma1, s.sigma2],
        eps: [s.eps1, s.eps2],
        margin: f64::NAN,
        rendered_check: String::new(),
        integral: None,
        contract: codegen::Contract {
            period: s.sample_rate_hz.map(|r| 1.0 / r),
            limit: s.max_tendon_speed,
            bound: None,
            tendon_angles_deg: spec.manipulator.psi_deg(),
            tendon_radius: spec.manipulator.d(),
            reference_initial: spec.reference.initial,
            schedule: spec.reference.schedule.clone(),
        },
    }
}

/// The memberships of a rule base's x, y, z as the renderer takes them.
pub(crate) fn variables(rules: &membership::RuleBase) -> [Variable; 3] {
    let term = |t: &membership::Term| Term {
        rise: t.rise.map(|s| Sigmoid {
            at: s.at,
            width: s.width,
        }),
        fall: t.fall.map(|s| Sigmoid {
            at: s.at,
            width: s.width,
        }),
    };
    rules.vars.clone().map(|p| Variable {
        terms: p.terms.iter().map(term).collect(),
        values: p.values,
    })
}

/// The renderer's number type for the spec's `output.float`.
pub(crate) fn float_of(t: FloatType) -> Float {
    match t {
        FloatType::F32 => Float::F32,
        FloatType::F64 => Float::F64,
        FloatType::Fixed => Float::Fixed,
    }
}

/// The fixed-point design the generator makes for `spec` with gains `f`, `g` (the
/// integer gains, formats and error bound of its `control_fixed`).
pub fn fixed_design(
    spec: &Spec,
    f: &[codegen::Mat3],
    g: &[codegen::Mat3],
) -> Result<codegen::fixed::FixedDesign, String> {
    let c = Controller {
        f: f.to_vec(),
        g: g.to_vec(),
        float: Float::Fixed,
        ..bare(spec)
    };
    codegen::fixed::design(&c).map_err(|e| e.to_string())
}
