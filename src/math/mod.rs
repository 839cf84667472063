//! Numerical kernels shared by the physics and the controllers.

pub mod exp;
pub mod trig;

pub use exp::{exp, exp_lanes};
pub use trig::sin_cos;

/// 1.5·2⁵²: adding it to a value below 2⁵¹ in magnitude rounds that value to an integer held
/// in the low mantissa bits (the argument reduction of [`exp`] and [`sin_cos`]).
const ROUND_TO_INTEGER: f64 = 6_755_399_441_055_744.0;
