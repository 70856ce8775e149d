//! The arm's own dynamics (docs/dynamics.md): a lightly damped first bending mode between
//! the constant-curvature pose the tendons command and the tip a tracker measures, and an
//! optional first-order lag between a commanded tendon speed and the tendon's.
//!
//! The kinematic model of the paper has neither: the tip is where the tendon lengths put it,
//! at once. Here the pose `eta_c` of the commanded lengths moves as the kinematic plant says
//! (`eta_c' = (J + dJ) v`), the tip `eta` follows it through
//!
//! ```text
//! eta'' = omega^2 (eta_c - eta) - 2 zeta omega eta'            (docs/dynamics.md, eq. D1)
//! ```
//!
//! and the tendon speeds `v` follow the command `c` through `tau v' = c - v` (eq. D2).

use crate::mat3::{Mat3, Vec3};
use crate::text::Num;

/// The first bending mode: natural frequency and damping ratio.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Mode {
    /// Natural frequency `f_n` (Hz): `omega = 2 pi f_n`.
    pub frequency_hz: f64,
    /// Damping ratio `zeta` (1 is critical damping).
    pub damping_ratio: f64,
}

impl Mode {
    /// `omega = 2 pi f_n` (rad/s).
    pub fn omega(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.frequency_hz
    }

    /// The tip's acceleration, eq. (D1): `omega^2 (eta_c - eta) - 2 zeta omega eta'`.
    pub fn acceleration(&self, commanded: &Vec3, tip: &Vec3, tip_rate: &Vec3) -> Vec3 {
        [0, 1, 2].map(|i| self.acceleration_of(commanded[i], tip[i], tip_rate[i]))
    }

    /// Eq. (D1) on one coordinate: `omega^2 (c - p) - 2 zeta omega p'` for the commanded
    /// `c`, the position `p` and its rate `p'` (any number of coordinates, one at a time).
    pub fn acceleration_of(&self, commanded: f64, position: f64, rate: f64) -> f64 {
        let w = self.omega();
        w * w * (commanded - position) - 2.0 * self.damping_ratio * w * rate
    }
}

/// The arm's dynamics of one run: a bending mode, an actuator lag, both or neither.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct ArmDynamics {
    /// The first bending mode; `None`: the tip is at the commanded pose (the paper's model).
    pub mode: Option<Mode>,
    /// Time constant `tau` of the tendon speed's first-order lag behind the command (s);
    /// 0: none.
    pub actuator_lag: f64,
}

/// Frequencies accepted (Hz): from one cycle in 1000 s to 10 kHz.
pub const FREQUENCY_HZ: (f64, f64) = (1e-3, 1e4);
/// Damping ratios accepted: above 0 (an undamped mode never settles) up to 10.
pub const DAMPING_RATIO: (f64, f64) = (1e-3, 10.0);
/// Actuator lags accepted (s).
pub const ACTUATOR_LAG: (f64, f64) = (0.0, 10.0);

impl ArmDynamics {
    /// None: the paper's kinematic plant.
    pub const NONE: ArmDynamics = ArmDynamics {
        mode: None,
        actuator_lag: 0.0,
    };

    /// Whether the plant is the kinematic one.
    pub fn is_none(&self) -> bool {
        *self == ArmDynamics::NONE
    }

    /// The tendon speeds' rate, eq. (D2): `(c - v) / tau` (zero without a lag, where the
    /// speed is the command).
    pub fn speed_rate(&self, command: &Vec3, speed: &Vec3) -> Vec3 {
        if self.actuator_lag > 0.0 {
            [0, 1, 2].map(|i| (command[i] - speed[i]) / self.actuator_lag)
        } else {
            [0.0; 3]
        }
    }

    /// What is wrong with these values, field by field (names under
    /// `manipulator.dynamics.`; the same checks serve the command-line flags).
    pub fn problems(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        let mut within = |field, v: f64, range: (f64, f64), what: &str| {
            if let Some(message) = crate::text::out_of_range(v, range, what) {
                out.push((field, message));
            }
        };
        if let Some(m) = &self.mode {
            within(
                "frequency_hz",
                m.frequency_hz,
                FREQUENCY_HZ,
                "a natural frequency (Hz)",
            );
            within(
                "damping_ratio",
                m.damping_ratio,
                DAMPING_RATIO,
                "a damping ratio",
            );
        }
        within(
            "actuator_lag",
            self.actuator_lag,
            ACTUATOR_LAG,
            "a time constant (s)",
        );
        out
    }

    /// A one-line description for reports: `7 Hz mode (damping ratio 0.27), lag 0.01 s`.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let Some(m) = &self.mode {
            parts.push(format!(
                "a {} Hz bending mode (damping ratio {})",
                Num(m.frequency_hz),
                Num(m.damping_ratio)
            ));
        }
        if self.actuator_lag > 0.0 {
            parts.push(format!("an actuator lag of {} s", Num(self.actuator_lag)));
        }
        if parts.is_empty() {
            "no dynamics (the kinematic plant)".into()
        } else {
            parts.join(" and ")
        }
    }
}

/// The spectral abscissa of the loop frozen at one point with the mode (docs/dynamics.md,
/// eq. D4), continuous control: with `p = eta_c - eta_r`, `q = eta - eta_r`, `r = eta'` and,
/// for integral action, `z` (`z' = q`),
///
/// ```text
/// p' = J F q + J K z,   q' = r,   r' = omega^2 (p - q) - 2 zeta omega r
/// ```
///
/// `jf = J F`, `jk = J K` (`None` for a P design). Negative: the frozen loop is stable;
/// `None` where the eigenvalues cannot be computed (a non-finite entry).
pub fn frozen_abscissa(jf: &Mat3, jk: Option<&Mat3>, mode: &Mode) -> Option<f64> {
    let n = if jk.is_some() { 12 } else { 9 };
    let (w, z) = (mode.omega(), mode.damping_ratio);
    let mut a = vec![0.0; n * n];
    let mut set = |r: usize, c: usize, v: f64| a[r * n + c] = v;
    for i in 0..3 {
        for k in 0..3 {
            set(i, 3 + k, jf[i][k]);
            if let Some(jk) = jk {
                set(i, 9 + k, jk[i][k]);
            }
        }
        set(3 + i, 6 + i, 1.0);
        set(6 + i, i, w * w);
        set(6 + i, 3 + i, -w * w);
        set(6 + i, 6 + i, -2.0 * z * w);
        if jk.is_some() {
            set(9 + i, 3 + i, 1.0);
        }
    }
    linalg::hqr::spectral_abscissa(&a, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frozen_loop_agrees_with_the_routh_bound() {
        // J F = -lambda I: stable iff lambda < 2 zeta omega (eq. D3).
        let mode = Mode {
            frequency_hz: 7.0,
            damping_ratio: 0.27,
        };
        let bound = 2.0 * mode.damping_ratio * mode.omega();
        for (lambda, stable) in [(0.9 * bound, true), (1.1 * bound, false), (1.0, true)] {
            let jf = [
                [-lambda, 0.0, 0.0],
                [0.0, -lambda, 0.0],
                [0.0, 0.0, -lambda],
            ];
            let a = frozen_abscissa(&jf, None, &mode).unwrap();
            assert_eq!(a < 0.0, stable, "lambda {lambda}: abscissa {a}");
        }
        // A stiff mode leaves the kinematic loop's poles: the slowest, -1, dominates.
        let stiff = Mode {
            frequency_hz: 1e3,
            damping_ratio: 0.7,
        };
        let jf = [[-1.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, -3.0]];
        let a = frozen_abscissa(&jf, None, &stiff).unwrap();
        assert!((a + 1.0).abs() < 1e-3, "{a}");
        // With an integrator, z' = q: J F = -3 I, J K = -2 I gives s^2 + 3 s + 2, poles at
        // -1 and -2 on the kinematic plant.
        let jk = [[-2.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, -2.0]];
        let jf2 = [[-3.0, 0.0, 0.0], [0.0, -3.0, 0.0], [0.0, 0.0, -3.0]];
        let a = frozen_abscissa(&jf2, Some(&jk), &stiff).unwrap();
        assert!((a + 1.0).abs() < 1e-2, "{a}");
    }

    #[test]
    fn the_mode_rests_at_the_commanded_pose_and_rings_at_its_frequency() {
        let m = Mode {
            frequency_hz: 7.0,
            damping_ratio: 0.27,
        };
        let p = [0.03, -0.04, 0.12];
        assert_eq!(m.acceleration(&p, &p, &[0.0; 3]), [0.0; 3]);
        // A unit offset accelerates at omega^2 towards the pose.
        let a = m.acceleration(&[1.0, 0.0, 0.0], &[0.0; 3], &[0.0; 3]);
        assert!((a[0] - m.omega().powi(2)).abs() < 1e-9);
    }

    #[test]
    fn values_out_of_range_are_named() {
        let d = ArmDynamics {
            mode: Some(Mode {
                frequency_hz: 0.0,
                damping_ratio: f64::NAN,
            }),
            actuator_lag: -1.0,
        };
        let fields: Vec<_> = d.problems().into_iter().map(|(f, _)| f).collect();
        assert_eq!(fields, ["frequency_hz", "damping_ratio", "actuator_lag"]);
        assert!(ArmDynamics::NONE.problems().is_empty());
    }
}
