//! The real loop's imperfections, for sampled-data runs (docs/simulation.md, "The real
//! loop"): Gaussian measurement noise on `eta`, a measurement latency, a tendon backlash (a
//! play operator per tendon), tendon-speed saturation and a start-up delay before the first
//! command. A seeded generator makes every run reproducible; with every imperfection at
//! zero the run is exactly the plain sampled one.

pub use crate::imperfections::Imperfections;

/// SplitMix64 with Box-Muller: a fixed, seeded sequence of standard normal numbers.
#[derive(Debug, Clone)]
pub struct Gaussian {
    state: u64,
    spare: Option<f64>,
}

impl Gaussian {
    /// The sequence of `seed`.
    pub fn new(seed: u64) -> Self {
        Gaussian {
            state: seed,
            spare: None,
        }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in `(0, 1]`.
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }

    /// The next standard normal number.
    pub fn sample(&mut self) -> f64 {
        if let Some(v) = self.spare.take() {
            return v;
        }
        let (r, theta) = (
            (-2.0 * self.uniform().ln()).sqrt(),
            std::f64::consts::TAU * self.uniform(),
        );
        self.spare = Some(r * theta.sin());
        r * theta.cos()
    }
}

/// One play operator per tendon (any number of them): the gap `g = m - u` between motor and
/// tendon stays in `[-b/2, b/2]`; the tendon moves with the motor only while the gap is at
/// the side the motor pushes towards. It starts centred (`g = 0`).
#[derive(Debug, Clone, PartialEq)]
pub struct Play {
    /// Width `b` (m).
    pub width: f64,
    /// The gap per tendon (m).
    pub gap: Vec<f64>,
}

impl Play {
    /// A centred play of width `b` on each of `tendons` tendons.
    pub fn new(width: f64, tendons: usize) -> Self {
        Play {
            width,
            gap: vec![0.0; tendons],
        }
    }

    /// The pieces of a tick of length `dt` with motor speeds `c` held (one per tendon):
    /// `(start, end, tendon speeds)` relative to the tick's start, in order, covering `[0,
    /// dt]`. Tendon `i` stands still until its motor has taken up the play, `(b/2 - g_i) /
    /// c_i` for a positive speed, then moves at `c_i`.
    pub fn pieces(&self, c: &[f64], dt: f64) -> Vec<(f64, f64, Vec<f64>)> {
        let half = 0.5 * self.width;
        let takeup: Vec<f64> = c
            .iter()
            .zip(&self.gap)
            .map(|(&ci, &g)| {
                let room = if ci > 0.0 { half - g } else { half + g };
                if ci == 0.0 {
                    f64::INFINITY
                } else {
                    room.max(0.0) / ci.abs()
                }
            })
            .collect();
        let mut cuts: Vec<f64> = takeup
            .iter()
            .copied()
            .filter(|t| *t > 0.0 && *t < dt)
            .collect();
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        let mut pieces = Vec::with_capacity(cuts.len() + 1);
        let mut start = 0.0;
        for end in cuts.into_iter().chain(std::iter::once(dt)) {
            let speeds = c
                .iter()
                .zip(&takeup)
                .map(|(ci, t)| if *t <= start { *ci } else { 0.0 })
                .collect();
            pieces.push((start, end, speeds));
            start = end;
        }
        pieces
    }

    /// The gaps after a tick of length `dt` with motor speeds `c`.
    pub fn advance(&mut self, c: &[f64], dt: f64) {
        let half = 0.5 * self.width;
        for (g, c) in self.gap.iter_mut().zip(c) {
            *g = (*g + c * dt).clamp(-half, half);
        }
    }
}

/// The measured positions at the ticks so far (any number of coordinates), for the
/// latency: `eta(t - L)`, interpolated linearly between ticks when `L` is not a whole number
/// of ticks (exact when it is), and `eta(0)` before the start (the first tick kept stands
/// for every earlier time).
#[derive(Debug, Clone, Default)]
pub struct History {
    ticks: std::collections::VecDeque<(f64, Vec<f64>)>,
}

impl History {
    /// Records `eta` at tick time `t` (times increasing).
    pub fn push(&mut self, t: f64, eta: &[f64]) {
        self.ticks.push_back((t, eta.to_vec()));
    }

    /// Drops the ticks no query at `t` or later needs (all but the last at or before `t`),
    /// so that a long run keeps only its latency's worth.
    pub fn forget_before(&mut self, t: f64) {
        while self.ticks.get(1).is_some_and(|(t1, _)| *t1 <= t) {
            self.ticks.pop_front();
        }
    }

    /// `eta(t)` from the recorded ticks (empty before any).
    pub fn at(&self, t: f64) -> Vec<f64> {
        let Some((t0, first)) = self.ticks.front() else {
            return Vec::new();
        };
        if t <= *t0 {
            return first.clone();
        }
        // The last tick at or before t; a time within rounding of a tick is that tick (so
        // that a latency of whole ticks reads them exactly: k/rate - L/rate need not be
        // (k - L)/rate in floating point).
        let k = self.ticks.partition_point(|(tk, _)| *tk <= t) - 1;
        let near = |tk: f64| (t - tk).abs() <= 1e-9 * tk.abs().max(1.0);
        if let Some((_, b)) = self.ticks.get(k + 1).filter(|(tb, _)| near(*tb)) {
            return b.clone();
        }
        let (ta, a) = &self.ticks[k];
        match self.ticks.get(k + 1) {
            Some((tb, b)) if !near(*ta) => {
                let s = (t - ta) / (tb - ta);
                a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect()
            }
            _ => a.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reversal_waits_for_the_play() {
        // b = 0.2 mm: after a push that takes up the play, reversing at 1 mm/s leaves the
        // tendon still for b / c = 0.2 s.
        let mut p = Play::new(2e-4, 3);
        let push = [1e-3, 0.0, -1e-3];
        let first = p.pieces(&push, 0.25);
        assert_eq!(first.len(), 2);
        assert!((first[0].1 - 0.1).abs() < 1e-15, "{first:?}");
        assert_eq!(first[0].2, [0.0; 3]);
        assert_eq!(first[1].2, push);
        p.advance(&push, 0.25);
        assert_eq!(p.gap, [1e-4, 0.0, -1e-4]);
        let back = [-1e-3, 0.0, 1e-3];
        let second = p.pieces(&back, 0.25);
        assert!((second[0].1 - 0.2).abs() < 1e-15, "{second:?}");
        assert_eq!(second[0].2, [0.0; 3]);
        assert_eq!(second[1].2, back);
        // The same direction again moves at once.
        p.advance(&back, 0.25);
        assert_eq!(p.pieces(&back, 0.25), vec![(0.0, 0.25, back.to_vec())]);
    }

    #[test]
    fn no_play_is_no_delay() {
        let p = Play::new(0.0, 3);
        let c = [1e-3, -2e-3, 0.0];
        assert_eq!(p.pieces(&c, 0.1), vec![(0.0, 0.1, c.to_vec())]);
    }

    #[test]
    fn latency_reads_the_past() {
        let mut h = History::default();
        for k in 0..5 {
            h.push(0.1 * f64::from(k), &[f64::from(k), 0.0, 0.0]);
        }
        assert_eq!(h.at(0.3), [3.0, 0.0, 0.0]);
        assert_eq!(h.at(-0.1), [0.0, 0.0, 0.0]);
        assert!((h.at(0.25)[0] - 2.5).abs() < 1e-12);
        // Forgetting keeps what later queries read.
        h.forget_before(0.25);
        assert_eq!(h.ticks.len(), 3);
        assert!((h.at(0.25)[0] - 2.5).abs() < 1e-12);
        assert_eq!(h.at(0.4), [4.0, 0.0, 0.0]);
    }

    #[test]
    fn the_noise_is_standard_normal_and_seeded() {
        let mut g = Gaussian::new(7);
        let v: Vec<f64> = (0..20_000).map(|_| g.sample()).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
        let mut again = Gaussian::new(7);
        assert_eq!(again.sample(), v[0]);
        assert_ne!(Gaussian::new(8).sample(), v[0]);
    }
}
