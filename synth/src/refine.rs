//! Counterexample-guided synthesis (`robust = "proved"`, docs/certification.md): solve,
//! prove the design on the whole workspace (`synth::prove`), add every counterexample the
//! proof reports to the synthesis as a robust point (once per model-error vertex), and
//! solve again, until the proof covers the whole box or [`MAX_ROUNDS`] rounds have run.
//!
//! A design on the boundary of the feasible set cannot be proved with zero margin, so a
//! stated decay rate `alpha` is backed off: the LMIs are solved for `(1 +`
//! [`DECAY_BACKOFF`]`) alpha`, and the design claims (and is checked and proved for)
//! `alpha`, which leaves `4 DECAY_BACKOFF alpha X` of slack in Theorem 1's `e` block.

use serde::{Deserialize, Serialize};

use crate::lmi::{Problem, SolveSettings};
use crate::mat3::Vec3;
use crate::prove::{Proof, ProofError, ProofSettings};
use crate::spec::Spec;
use crate::synthesis::{self, Design, SynthesisError};

/// Most solve-and-prove rounds.
pub const MAX_ROUNDS: usize = 8;

/// The fraction by which a stated decay rate is raised for the synthesis.
pub const DECAY_BACKOFF: f64 = 0.1;

/// What the rounds did, recorded in the gains file (`[optimum.refinement]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Refinement {
    /// Solve-and-prove rounds run.
    pub rounds: usize,
    /// Counterexample points added to the synthesis (each once per vertex).
    pub points_added: usize,
    /// The decay rate the LMIs were solved for, over the one claimed (`1 + backoff`); 0
    /// without a decay rate.
    pub decay_backoff: f64,
}

/// Why no proved design came out.
#[derive(Debug)]
pub enum RefineError {
    /// A solve failed.
    Synthesis(SynthesisError),
    /// The prover cannot judge the design.
    Prover(ProofError),
    /// The proof never covered the whole box.
    NotProved {
        /// What the rounds did.
        refinement: Refinement,
        /// The last proof.
        proof: Box<Proof>,
        /// Which limit stopped the rounds.
        why: &'static str,
    },
}

/// Solves, proves and refines `spec` (see the module docs). Returns the proved design,
/// certified for the spec's own levels and decay rate, its proof (and the time the last
/// proof took) and the rounds' record.
pub fn synthesize_proved(
    spec: &Spec,
    settings: &SolveSettings,
    proof_settings: &ProofSettings,
) -> Result<(Design, (Proof, std::time::Duration), Refinement), RefineError> {
    let claimed = synthesis::judged_problem(spec, None);
    let backoff = if claimed.decay > 0.0 {
        DECAY_BACKOFF
    } else {
        0.0
    };
    let mut problem = Problem {
        decay: claimed.decay * (1.0 + backoff),
        ..claimed.clone()
    };
    let points: Vec<Vec3> = spec.model.local.iter().map(|m| m.point).collect();
    let mut refinement = Refinement {
        rounds: 0,
        points_added: 0,
        decay_backoff: backoff,
    };
    loop {
        refinement.rounds += 1;
        let mut design =
            synthesis::synthesize(&problem, &points, settings).map_err(RefineError::Synthesis)?;
        // The claim is the spec's rate: checked (it holds, the solve asked for more) and
        // recorded as such.
        design.certificate = crate::verify::verify(&claimed, &design.x, &design.f, &design.g);
        design.optimum.decay_rate = claimed.decay;
        let (proof, time) = synthesis::prove(
            spec,
            &claimed,
            &design.x,
            &design.f,
            &design.g,
            proof_settings,
        )
        .map_err(RefineError::Prover)?;
        if proof.proved_fraction == 1.0 && design.certificate.certified {
            return Ok((design, (proof, time), refinement));
        }
        let why = if proof.counterexamples.is_empty() {
            Some(
                "the proof left boxes unproved without a counterexample (box budget or smallest width)",
            )
        } else if refinement.rounds >= MAX_ROUNDS {
            Some("the round limit")
        } else {
            None
        };
        if let Some(why) = why {
            return Err(RefineError::NotProved {
                refinement,
                proof: Box::new(proof),
                why,
            });
        }
        let added = counterexample_points(&proof);
        refinement.points_added += added.len();
        problem
            .robust
            .extend(synthesis::robust_points_at(spec, added));
    }
}

/// The distinct counterexample points of `proof`.
fn counterexample_points(proof: &Proof) -> Vec<Vec3> {
    let mut points: Vec<Vec3> = Vec::new();
    for c in &proof.counterexamples {
        if !points.contains(&c.point) {
            points.push(c.point);
        }
    }
    points
}
