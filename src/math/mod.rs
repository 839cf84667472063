//! Numerical kernels shared by the physics and the controllers.

pub mod exp;

pub use exp::{exp, exp_lanes};
