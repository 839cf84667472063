//! Numerical kernels shared by the physics and the controllers.

pub mod exp;
pub mod trig;

pub use exp::{exp, exp_lanes};
pub use trig::sin_cos;
