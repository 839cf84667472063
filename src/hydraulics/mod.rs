//! The hydraulic actuator: valve, orifice flows, chamber pressures and — for the standalone
//! plant — the rod's load dynamics. Sits at the "actuate → integrate" end of the loop.

pub mod chambers;
pub mod cylinder;
pub mod force_element;
pub mod friction;
pub mod imperfections;
pub mod orifice;
pub mod params;
pub mod supply;
pub mod valve_imperfections;

pub use chambers::{ChamberLimits, ChamberPressures, Valve, YieldValve};
pub use cylinder::{CylinderPlant, CylinderState};
pub use force_element::CylinderForceElement;
pub use imperfections::RigImperfections;
pub use params::CylinderParams;
