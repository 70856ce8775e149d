//! Counterexample-guided synthesis (`robust = "proved"`, docs/certification.md): solve,
//! prove the design on the whole workspace (`synth::prove`), add every counterexample the
//! proof reports to the synthesis as a robust point (once per model-error vertex), and
//! solve again, until the proof covers the whole box or [`MAX_ROUNDS`] rounds have run.
//! A proof without counterexamples that leaves boxes unproved at the smallest width adds
//! their weakest centres instead ([`Proof::unproved_points`]): the condition holds there
//! with too little margin for the enclosures.
//!
//! A design on the boundary of the feasible set cannot be proved with zero margin, so a
//! stated decay rate `alpha` is backed off: the LMIs are solved for `(1 +`
//! [`DECAY_BACKOFF`]`) alpha`, and the design claims (and is checked and proved for)
//! `alpha`, which leaves `4 DECAY_BACKOFF alpha X` of slack in Theorem 1's `e` block. In
//! the same way a stated sample rate is solved for a period `(1 +` [`SAMPLE_BACKOFF`]`) T`
//! and claimed for `T`: where the discrete Lyapunov condition holds at `T' > T`,
//! `-He(A X) >= T' A X A'`, so at `T` it holds with the slack `T (T' - T) A X A'`,
//! positive definite wherever the closed loop `A` is nonsingular (docs/certification.md,
//! "The prover").

use crate::lmi::{Problem, RobustPoint, SolveSettings};
use crate::mat3::Vec3;
use crate::prove::{Proof, ProofError, ProofSettings};
use crate::spec::Spec;
use crate::synthesis::{self, Design, GainMatrix, SynthesisError};
pub use crate::synthesis::{MAX_ROUNDS, Refinement};
use crate::verify::Certificate;

/// The fraction by which a stated decay rate is raised for the synthesis.
pub const DECAY_BACKOFF: f64 = 0.1;

/// The fraction by which a stated sample period is lengthened for the synthesis.
pub const SAMPLE_BACKOFF: f64 = 0.1;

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
        /// The last proof, and the time it took.
        proof: Box<(Proof, std::time::Duration)>,
        /// Which limit stopped the rounds.
        why: &'static str,
    },
}

/// What the rounds need of a spec, whatever its arm: the problem it claims, its operating
/// points, the independent check and the proof of a design, and the robust points at the
/// places a proof reports.
pub trait Rounds {
    /// How a design holds its gains.
    type Gains: GainMatrix;
    /// How a design holds its operating points.
    type Point: Clone;
    /// The problem with the spec's own levels and rates, its robust grid included.
    fn claimed(&self) -> Problem;
    /// One operating point per rule.
    fn operating_points(&self) -> Vec<Self::Point>;
    /// The independent check of `design` against `claimed`, in the coordinates its gains
    /// are written in.
    fn check(&self, claimed: &Problem, design: &Design<Self::Gains, Self::Point>) -> Certificate;
    /// The whole-workspace proof of `design` against `claimed`, and the time it took.
    fn prove(
        &self,
        claimed: &Problem,
        design: &Design<Self::Gains, Self::Point>,
        settings: &ProofSettings,
    ) -> Result<(Proof, std::time::Duration), ProofError>;
    /// The robust points at the tip positions `points`, once per model-error vertex.
    fn robust_points_at(&self, points: Vec<Vec3>) -> Vec<RobustPoint>;
}

impl Rounds for Spec {
    type Gains = crate::mat3::Mat3;
    type Point = Vec3;

    fn claimed(&self) -> Problem {
        synthesis::judged_problem(self, None)
    }

    fn operating_points(&self) -> Vec<Vec3> {
        self.model.local.iter().map(|m| m.point).collect()
    }

    fn check(&self, claimed: &Problem, d: &Design) -> Certificate {
        crate::verify::verify(claimed, &d.x, &d.f, &d.k, &d.g)
    }

    fn prove(
        &self,
        claimed: &Problem,
        d: &Design,
        settings: &ProofSettings,
    ) -> Result<(Proof, std::time::Duration), ProofError> {
        synthesis::prove(self, claimed, &d.x, (&d.f, &d.k, &d.g), settings)
    }

    fn robust_points_at(&self, points: Vec<Vec3>) -> Vec<RobustPoint> {
        synthesis::robust_points_at(self, points)
    }
}

/// A proved design, its proof (and the time the last proof took) and the rounds' record.
pub type Proved<G, P> = (Design<G, P>, (Proof, std::time::Duration), Refinement);

/// Solves, proves and refines `spec` (see the module docs). Returns the proved design,
/// certified for the spec's own levels and decay rate, its proof (and the time the last
/// proof took) and the rounds' record.
pub fn synthesize_proved<S: Rounds>(
    spec: &S,
    settings: &SolveSettings,
    proof_settings: &ProofSettings,
) -> Result<Proved<S::Gains, S::Point>, RefineError> {
    synthesize_proved_observed(spec, settings, proof_settings, &mut |_| {})
}

/// What one round of [`synthesize_proved_observed`] did, for a caller that shows progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Round {
    /// The round, from 1.
    pub round: usize,
    /// The fraction of the workspace box its proof covered.
    pub proved_fraction: f64,
    /// Whether its design passed the independent check with the claimed levels.
    pub certified: bool,
    /// The counterexample points added so far.
    pub points_added: usize,
    /// The proof's time (s).
    pub proof_time_s: f64,
}

/// The problem the rounds solve: `claimed` with its decay rate, sample period and
/// reference input raised by the back-offs, and the back-offs.
fn backed_off(claimed: &Problem) -> (Problem, f64, f64) {
    let backoff = if claimed.decay > 0.0 {
        DECAY_BACKOFF
    } else {
        0.0
    };
    let sample_backoff = if claimed.sample_period.is_some() {
        SAMPLE_BACKOFF
    } else {
        0.0
    };
    let mut problem = Problem {
        decay: claimed.decay * (1.0 + backoff),
        sample_period: claimed.sample_period.map(|t| t * (1.0 + sample_backoff)),
        ..claimed.clone()
    };
    // The ellipsoid's invariance asks X >= (r_max / alpha)^2 ...: with the raised rate, the
    // input is raised alike, so that the claimed rate's floor is imposed.
    if let Some(e) = problem.envelope.as_mut() {
        e.reference_input *= 1.0 + backoff;
    }
    (problem, backoff, sample_backoff)
}

/// [`synthesize_proved`], calling `observe` after each round's proof.
pub fn synthesize_proved_observed<S: Rounds>(
    spec: &S,
    settings: &SolveSettings,
    proof_settings: &ProofSettings,
    observe: &mut dyn FnMut(&Round),
) -> Result<Proved<S::Gains, S::Point>, RefineError> {
    let claimed = spec.claimed();
    let (mut problem, backoff, sample_backoff) = backed_off(&claimed);
    let points = spec.operating_points();
    let mut refinement = Refinement {
        rounds: 0,
        points_added: 0,
        decay_backoff: backoff,
        sample_backoff,
    };
    loop {
        refinement.rounds += 1;
        let mut design: Design<S::Gains, S::Point> =
            synthesis::synthesize_as(&problem, &points, settings)
                .map_err(|e| RefineError::Synthesis(described(e, &claimed, &problem)))?;
        // The claim is the spec's rate: checked (it holds, the solve asked for more) and
        // recorded as such.
        design.certificate = spec.check(&claimed, &design);
        design.optimum.decay_rate = claimed.decay;
        let (proof, time) = spec
            .prove(&claimed, &design, proof_settings)
            .map_err(RefineError::Prover)?;
        observe(&Round {
            round: refinement.rounds,
            proved_fraction: proof.proved_fraction,
            certified: design.certificate.certified,
            points_added: refinement.points_added,
            proof_time_s: time.as_secs_f64(),
        });
        if proof.proved_fraction == 1.0 && design.certificate.certified {
            return Ok((design, (proof, time), refinement));
        }
        // Points to add: the counterexamples, or else the weakest unproved places.
        let added = if proof.counterexamples.is_empty() {
            proof.unproved_points.clone()
        } else {
            counterexample_points(&proof)
        };
        let why = if added.is_empty() {
            Some("the proof left boxes unproved without a counterexample (the box budget)")
        } else if refinement.rounds >= MAX_ROUNDS {
            Some("the round limit")
        } else {
            None
        };
        if let Some(why) = why {
            return Err(RefineError::NotProved {
                refinement,
                proof: Box::new((proof, time)),
                why,
            });
        }
        refinement.points_added += added.len();
        problem.robust.extend(spec.robust_points_at(added));
    }
}

/// An infeasible solve described with the spec's claims (not the backed-off rates it was
/// solved for, which it names in a note) and the robust points it had.
fn described(e: SynthesisError, claimed: &Problem, solved: &Problem) -> SynthesisError {
    let SynthesisError::Infeasible { solver, .. } = e else {
        return e;
    };
    let mut levels = synthesis::Levels::of(&Problem {
        robust: solved.robust.clone(),
        ..claimed.clone()
    });
    let mut raised = Vec::new();
    if solved.decay != claimed.decay {
        raised.push(format!("the decay rate {} times", 1.0 + DECAY_BACKOFF));
    }
    if solved.sample_period != claimed.sample_period {
        raised.push(format!("the sample period {} times", 1.0 + SAMPLE_BACKOFF));
    }
    if !raised.is_empty() {
        levels.added.push(format!(
            "with robust = \"proved\", solved for {} the claimed (synthesis.robust)",
            raised.join(" and ")
        ));
    }
    SynthesisError::Infeasible {
        solver,
        problem: levels,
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

impl Rounds for crate::spec::ArmSpec {
    type Gains = crate::dense::Dense;
    type Point = Vec<f64>;

    fn claimed(&self) -> Problem {
        synthesis::arm::problem_of(self)
    }

    fn operating_points(&self) -> Vec<Vec<f64>> {
        self.model.local.iter().map(|l| l.point.clone()).collect()
    }

    /// In tendon space, the gains as a gains file writes them.
    fn check(&self, _: &Problem, d: &synthesis::arm::ArmDesign) -> Certificate {
        let gains = synthesis::arm::tendon_gains(self, d);
        synthesis::arm::check_in_tendons(self, &d.x, &gains)
    }

    /// For the law the module computes from the gains (`synthesis::arm::effective_gains`).
    fn prove(
        &self,
        claimed: &Problem,
        d: &synthesis::arm::ArmDesign,
        settings: &ProofSettings,
    ) -> Result<(Proof, std::time::Duration), ProofError> {
        let gains = synthesis::arm::tendon_gains(self, d);
        let effective = synthesis::arm::effective_gains(self, &gains);
        synthesis::arm::proof::prove(self, claimed, &d.x, &effective, settings)
    }

    fn robust_points_at(&self, points: Vec<Vec3>) -> Vec<RobustPoint> {
        synthesis::arm::proof::robust_points_at(self, points)
    }
}
