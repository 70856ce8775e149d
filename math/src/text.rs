//! Numbers and ranges as messages print them: one wording for every message arcsynth
//! writes, from the mathematics up to the command line.

use std::fmt;

/// A number as messages print it: plain where that is short (`0.075`, `40`), in
/// exponent form from 1e9 up and below 1e-6 (`1e300`, not 301 digits; `1e-300`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if !self.0.is_finite() || a == 0.0 || (1e-6..1e9).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// `"expected WHAT from LO to HI, found V"` when `v` is outside `[lo, hi]` (or NaN): the one
/// wording of every range check on a spec field or a flag.
pub fn out_of_range(v: f64, (lo, hi): (f64, f64), what: &str) -> Option<String> {
    (!(v >= lo && v <= hi)).then(|| {
        format!(
            "expected {what} from {} to {}, found {}",
            Num(lo),
            Num(hi),
            Num(v)
        )
    })
}
