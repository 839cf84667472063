//! Rapier settings shared by the face scenes and the twin.

use rapier3d::prelude::IntegrationParameters;

/// The face's fixed physics step, s (1 kHz, like the reference engines).
pub const FACE_DT_S: f64 = 1e-3;

/// Integration parameters for a face of heavy boxes resting on, and sliding over, a flat floor.
///
/// Starting from rapier's defaults with `dt = dt_s`:
///
/// * `friction_in_bias_pass = true` — **the cause of resting drift.** Each rapier substep runs a
///   biased pass (contacts pushed out of their soft-contact penetration, here ~0.11 mm under a
///   15 t support) and then an unbiased relax pass; by default friction is solved only in the
///   relax pass. The penetration-recovery impulses are applied corner by corner in Gauss–Seidel
///   order, so they leave the box with a tiny rocking velocity whose contact-point component is
///   tangential; with no friction in that pass it slides the contact patch, positions integrate
///   it, and the relax pass can only stop it, not undo it. The error has the same sign every
///   substep (same solve order) and adds up: a resting 12 t base crept 0.16 mm/min at 4
///   substeps (0.08 at 2, 0.32 at 8: proportional to the number of biased passes). Solving
///   friction in both passes holds it to < 0.002 mm/min. The default exists for tall stacks,
///   which a single layer of supports on a floor is not.
/// * `num_solver_iterations = 1` (one substep per step, i.e. no sub-stepping, as the
///   description asks) with `num_internal_pgs_iterations = 3`: Gauss–Seidel sweeps are much
///   cheaper than substeps (no re-integration, no constraint refresh), and 3 sweeps converge the
///   chained pans well enough that static friction holds them under a sub-breakaway pull
///   (1 sweep let them creep ~0.5 mm/s, 2 sweeps ~0.25 mm/s; 4 substeps × 1 sweep also holds but
///   costs ~2× more).
/// * `max_ccd_substeps = 0`: no CCD. Nothing here moves faster than ~0.2 m/s, and rapier's
///   default automatic CCD otherwise re-derives every body's velocity from its pose each step.
///
/// f32 note: rapier's positions are f32, so a per-substep displacement below half an ulp of a
/// coordinate is rounded away (at x = 200 m an ulp is 15 µm). That hides slow creep rather than
/// causing it; scenes should still be built around the origin (the face scene centres itself).
pub fn face_integration_parameters(dt_s: f64) -> IntegrationParameters {
    IntegrationParameters {
        dt: dt_s as f32,
        friction_in_bias_pass: true,
        num_solver_iterations: 1,
        num_internal_pgs_iterations: 3,
        max_ccd_substeps: 0,
        ..IntegrationParameters::default()
    }
}
