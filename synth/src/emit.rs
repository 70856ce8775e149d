//! From a certified design to code: fills [`codegen::Controller`] from the spec and the
//! gains file, renders the module and the crate root, and writes them atomically.
//!
//! The rendered code is a pure function of the spec and the gains file: rendering the
//! checked-in gains file gives the checked-in module byte for byte (the freshness test
//! relies on it), and `synth solve` renders from the same gains it writes.

use std::path::Path;

use codegen::{Controller, RenderError};

use crate::blueprint::bare;
pub use crate::blueprint::fixed_design;
use crate::gains::GainsFile;
use crate::spec::Spec;

pub mod arm;

/// The renderer's input for `spec` with the gains of `file`.
///
/// `spec_file`, `gains_file` and `command` are written into the header as given, so that
/// the output does not depend on the folder it was made in.
pub fn controller(
    spec: &Spec,
    spec_file: &str,
    file: &GainsFile,
    gains_file: &str,
    command: &str,
) -> Controller {
    let base = bare(spec);
    let (sigma, eps, margin) = match &file.certificate {
        Some(c) => ([c.sigma1, c.sigma2], [c.eps1, c.eps2], c.margin),
        None => (base.sigma, base.eps, f64::NAN),
    };
    Controller {
        spec_file: spec_file.to_string(),
        gains_file: gains_file.to_string(),
        command: command.to_string(),
        points: file.rule.iter().map(|r| r.point).collect(),
        f: file.f(),
        g: file.g(),
        l: file
            .l()
            .iter()
            .map(|l| [0, 1, 2].map(|r| (0..l.cols()).map(|c| l.at(r, c)).collect()))
            .collect(),
        sigma,
        eps,
        margin,
        rendered_check: rendered_check(file),
        integral: spec
            .synthesis
            .integral
            .then(|| codegen::Integral { k: file.k() }),
        contract: codegen::Contract {
            bound: command_bound(spec, file),
            ..base.contract
        },
        ..base
    }
}

/// The command bound a header may state: the one checked for the gains as the module holds
/// them (`certificate.rendered`), on the certificate's ellipsoid; none unless that check
/// certified the design.
fn command_bound(spec: &Spec, file: &GainsFile) -> Option<codegen::CommandBound> {
    let c = file.certificate.as_ref()?;
    let r = c.rendered.as_ref().filter(|r| r.certified)?;
    let speed = r.tendon_bound?;
    let initial_error = spec.synthesis.max_initial_error?;
    Some(codegen::CommandBound {
        speed,
        x: (0..c.x.rows())
            .map(|i| (0..c.x.cols()).map(|j| c.x.at(i, j)).collect())
            .collect(),
        level: initial_error * initial_error / crate::lmi::ENVELOPE_SCALE,
        initial_error,
        invariance: c.envelope_invariance.clone().unwrap_or_default(),
    })
}

/// The header's line on the independent check of the gains as the module holds them.
fn rendered_check(file: &GainsFile) -> String {
    let cert = file.certificate.as_ref();
    let mut text = match cert.and_then(|c| c.rendered.as_ref()) {
        Some(r) => r.sentence(),
        None => {
            "The gains as rendered were not checked again (the gains file records no such check)."
                .into()
        }
    };
    if let Some(b) = cert.and_then(|c| c.max_bandwidth) {
        text.push_str(&format!(
            " Every pole of the loop lies at a real part of at least -{} 1/s (the fuzzy model's rule pairs and the robust grid points).",
            crate::diag::Num(b)
        ));
    }
    if let Some(m) = cert.and_then(|c| c.mode.as_ref()) {
        text.push(' ');
        text.push_str(&m.sentence());
    }
    text
}

/// The rendered files of one controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// `<name>.rs`.
    pub module: String,
    /// `lib.rs`, declaring this module and every other generated module found beside it.
    pub lib: String,
}

/// Modules rendered by arcsynth in `dir` (files whose first line is [`codegen::HEADER`]),
/// without the `.rs`; `lib.rs` excluded.
pub fn generated_modules(dir: &Path) -> std::io::Result<Vec<String>> {
    let mut names = Vec::new();
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(names),
        Err(e) => return Err(e),
    };
    for entry in entries {
        let path = entry?.path();
        let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else {
            continue;
        };
        if path.extension().is_some_and(|e| e == "rs")
            && stem != "lib"
            && codegen::is_module_name(stem)
            && std::fs::read_to_string(&path).is_ok_and(|t| codegen::is_generated(&t))
        {
            names.push(stem.to_string());
        }
    }
    names.sort();
    Ok(names)
}

/// Renders `c` and the crate root of `code_dir` (its existing generated modules plus `c`).
pub fn render(c: &Controller, code_dir: &Path) -> Result<Rendered, String> {
    let module = codegen::render_module(c).map_err(|e: RenderError| e.to_string())?;
    Ok(Rendered {
        module,
        lib: lib_with(code_dir, &c.name)?,
    })
}

/// The crate root of `code_dir` declaring its existing generated modules and `name`.
pub fn lib_with(code_dir: &Path, name: &str) -> Result<String, String> {
    let mut names = generated_modules(code_dir)
        .map_err(|e| format!("cannot list {}: {e}", crate::diag::shown(code_dir)))?;
    names.push(name.to_string());
    codegen::render_lib(&names, crate::ARCSYNTH_VERSION).map_err(|e| e.to_string())
}
