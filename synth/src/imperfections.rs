//! The real loop's imperfections as plain data: what `[simulation]` asks for and the
//! simulator applies (`crate::sim`, docs/simulation.md). A leaf module, so that the spec that
//! reads them and the simulator that runs them do not depend on each other.

use crate::mat3::Vec3;

/// The imperfections of one run (all zero: none).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Imperfections {
    /// Standard deviation of the measurement noise on `eta`, per axis (m).
    pub noise: Vec3,
    /// Measurement latency `L` (s): the controller sees `eta(t - L)`.
    pub latency: f64,
    /// Width `b` of each tendon's play (m): a tendon moves only once its motor has taken
    /// up the play.
    pub backlash: f64,
    /// Largest tendon speed a motor delivers, per tendon (m/s); commands are clamped to it.
    pub max_speed: Option<Vec3>,
    /// Commands are zero before this time (s).
    pub start_delay: f64,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl Imperfections {
    /// No imperfection.
    pub const NONE: Imperfections = Imperfections {
        noise: [0.0; 3],
        latency: 0.0,
        backlash: 0.0,
        max_speed: None,
        start_delay: 0.0,
        seed: 0,
    };

    /// Whether every imperfection is zero (the seed aside).
    pub fn is_none(&self) -> bool {
        Imperfections { seed: 0, ..*self } == Imperfections::NONE
    }
}

impl Default for Imperfections {
    fn default() -> Self {
        Imperfections::NONE
    }
}

/// The imperfections of one run of an arm (any number of sections and tendons): the same
/// as [`Imperfections`], sized for the arm.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct ArmImperfections {
    /// Standard deviation of the measurement noise on each coordinate of `eta` (m; `3 S`
    /// entries, or none for no noise).
    pub noise: Vec<f64>,
    /// Measurement latency `L` (s): the controller sees `eta(t - L)`.
    pub latency: f64,
    /// Width `b` of every tendon's play (m).
    pub backlash: f64,
    /// Largest tendon speed a motor delivers, one per tendon (m/s); each command is
    /// clamped to its own, tendon by tendon.
    pub max_speed: Option<Vec<f64>>,
    /// Commands are zero before this time (s).
    pub start_delay: f64,
    /// Seed of the noise generator.
    pub seed: u64,
}

impl From<&Imperfections> for ArmImperfections {
    /// One section's imperfections as an arm's (three coordinates, three tendons).
    fn from(i: &Imperfections) -> Self {
        ArmImperfections {
            noise: i.noise.to_vec(),
            latency: i.latency,
            backlash: i.backlash,
            max_speed: i.max_speed.map(|m| m.to_vec()),
            start_delay: i.start_delay,
            seed: i.seed,
        }
    }
}
