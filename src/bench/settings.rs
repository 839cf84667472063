//! Rapier settings shared by the face scenes and the twin.

use rapier3d::prelude::IntegrationParameters;

/// The face's fixed physics step, s (1 kHz, like the reference engines).
pub const FACE_DT_S: f64 = 1e-3;

/// Integration parameters for a face of heavy boxes resting on a flat floor.
pub fn face_integration_parameters(dt_s: f64) -> IntegrationParameters {
    IntegrationParameters {
        dt: dt_s as f32,
        ..IntegrationParameters::default()
    }
}
