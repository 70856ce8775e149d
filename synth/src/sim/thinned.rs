//! A bounded record of a long run: every sample is offered, every `stride`-th is kept, and
//! when the record is full every other kept sample is dropped and the stride doubles. The
//! record stays evenly spaced and never holds more than its capacity, however long the run
//! (the plots of `synth simulate` and `synth compare`; `--csv` streams every sample
//! instead).

/// An evenly thinned record of at most `capacity` samples.
#[derive(Debug, Clone)]
pub struct Thinned<T> {
    kept: Vec<T>,
    capacity: usize,
    /// Every `stride`-th sample offered is kept; `seen` counts them.
    stride: usize,
    seen: usize,
}

impl<T> Thinned<T> {
    /// An empty record of at most `capacity` samples (at least 2).
    pub fn new(capacity: usize) -> Self {
        Thinned {
            kept: Vec::new(),
            capacity: capacity.max(2),
            stride: 1,
            seen: 0,
        }
    }

    /// Offers the next sample: kept when it falls on the stride; at the capacity every
    /// other kept sample is dropped (the first stays) and the stride doubles.
    pub fn offer(&mut self, sample: T) {
        if self.seen.is_multiple_of(self.stride) {
            self.kept.push(sample);
        }
        self.seen += 1;
        if self.kept.len() >= self.capacity {
            let mut k = 0;
            self.kept.retain(|_| {
                k += 1;
                k % 2 == 1
            });
            self.stride *= 2;
        }
    }

    /// The samples kept, in the order offered.
    pub fn into_vec(self) -> Vec<T> {
        self.kept
    }
}

#[cfg(test)]
mod tests {
    use super::Thinned;

    #[test]
    fn the_record_stays_bounded_and_evenly_spaced() {
        let mut t = Thinned::new(16);
        for k in 0..1000usize {
            t.offer(k);
        }
        let kept = t.into_vec();
        assert!(kept.len() < 16, "{}", kept.len());
        assert_eq!(kept[0], 0);
        let step = kept[1] - kept[0];
        assert!(kept.windows(2).all(|w| w[1] - w[0] == step), "{kept:?}");
        assert!(1000 - kept[kept.len() - 1] <= step, "{kept:?}");
    }

    #[test]
    fn a_short_run_is_kept_whole() {
        let mut t = Thinned::new(16);
        (0..10).for_each(|k| t.offer(k));
        assert_eq!(t.into_vec(), (0..10).collect::<Vec<_>>());
    }
}
