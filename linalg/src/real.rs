//! The two floating-point types the routines are written for.
//!
//! Only IEEE 754 operations that are correctly rounded appear here (`+ - * /`, `sqrt`,
//! comparisons): Rust never contracts `a * b + c` into a fused multiply-add, so each
//! routine gives the same bits wherever it runs.

use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// `f32` or `f64`.
pub trait Real:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + core::fmt::Debug
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// The machine epsilon.
    const EPSILON: Self;
    /// The square root, correctly rounded.
    fn sqrt(self) -> Self;
    /// `|self|`.
    fn abs(self) -> Self;
    /// Whether the value is neither infinite nor NaN.
    fn is_finite(self) -> bool;
    /// The nearest value to `v` (exact for the small integers the routines use).
    fn of(v: f64) -> Self;
}

macro_rules! real {
    ($t:ty) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const EPSILON: Self = <$t>::EPSILON;
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            fn is_finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[allow(clippy::cast_possible_truncation)]
            fn of(v: f64) -> Self {
                v as $t
            }
        }
    };
}

real!(f32);
real!(f64);

/// The Jacobi rotation `(c, s)` that zeroes the off-diagonal entry `apq` of the symmetric
/// 2 x 2 matrix `[[app, apq], [apq, aqq]]` (Golub and Van Loan, Algorithm 8.5.1: the smaller
/// of the two angles, `t = sgn(theta) / (|theta| + sqrt(1 + theta^2))`).
pub fn jacobi_rotation<T: Real>(app: T, aqq: T, apq: T) -> (T, T) {
    let theta = (aqq - app) / (apq + apq);
    let big = T::of(1e18);
    let t = if theta.abs() > big {
        // 1 + theta^2 would lose theta; t = 1 / (2 theta) to first order.
        T::ONE / (theta + theta)
    } else {
        let t = T::ONE / (theta.abs() + (T::ONE + theta * theta).sqrt());
        if theta < T::ZERO { -t } else { t }
    };
    let c = T::ONE / (T::ONE + t * t).sqrt();
    (c, t * c)
}
