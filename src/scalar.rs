//! The one scalar trait of the numerics core.
//!
//! Every kernel of the pipeline (geometry, element, assembly, eigen refinement) is generic over
//! [`Real`], so the same code runs on `f64` for analysis and on `num-dual` dual numbers for
//! derivative checks.

use nalgebra::RealField;
use num_dual::{DualNum, DualStruct};

/// A real scalar: `f64`, or a `num-dual` number (`Dual64`, `DualSVec64<N>`, ...) over `f64`.
///
/// Only the methods of [`RealField`] are visible in generic code (so `x.sqrt()` is never
/// ambiguous between nalgebra and num-dual); [`Real::re`] gives the `f64` value part, used for
/// branch decisions and convergence tests, never inside the math.
pub trait Real: RealField + Copy {
    /// The value (non-derivative) part as `f64`.
    fn re(&self) -> f64;
    /// Lift an `f64` constant into the scalar type.
    fn c(value: f64) -> Self;
}

impl<T: RealField + DualNum<Primitive = f64> + Copy> Real for T {
    fn re(&self) -> f64 {
        DualStruct::re(self)
    }
    fn c(value: f64) -> Self {
        <T as From<f64>>::from(value)
    }
}
