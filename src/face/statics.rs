//! The static load on a support's legs before it is set, from its URDF (the face's start:
//! the legs' chambers begin holding this force, so nothing jumps when the support is first
//! simulated).
//!
//! While the legs extend towards the roof they carry the canopy and their own pistons. The
//! canopy hangs on its hinge to the caving shield and on the legs' pins; the balance jack
//! between shield and canopy is a free slider (no force element), so the hinge's moment
//! balance about its own axis â gives the legs' axial force f, shared equally by the legs:
//!
//!   Σ_k ((p_k − h) × f·a_k)·â + ((c − h) × m_c·g)·â = 0
//!
//! h: the hinge [m]; p_k: leg k's pin on the canopy [m]; a_k: leg k's unit axis (its stroke
//! direction); c, m_c: the canopy's centre of mass [m] and mass [kg]; g = (0, 0, −9.81) m/s².
//! Each leg's piston adds its own weight's component along its axis, m_p·g·(a_k·ẑ). All in
//! the reference configuration (every URDF joint at zero), in N.

use glam::DVec3;

use crate::twin::{TwinError, UrdfModel};

/// Gravitational acceleration [m/s²].
pub const GRAVITY_M_S2: f64 = 9.81;

/// The compressive load [N] on each of the legs named `legs` (their prismatic URDF joints)
/// of `model`, at rest with the canopy free of the roof (see the module doc).
pub fn leg_static_loads_n<const N: usize>(
    model: &UrdfModel,
    legs: [&str; N],
) -> Result<[f64; N], TwinError> {
    if N == 0 {
        return Ok([0.0; N]);
    }
    let frames = model.reference_frames();
    let link_named = |name: &str| model.robot.links.iter().find(|l| l.name == name);
    let err = |what: String, why: &str| TwinError::invalid(&model.urdf_path, what, why);
    let frame_of = |link: &str| {
        frames.get(link).copied().ok_or_else(|| {
            err(
                format!("link '{link}'"),
                "is missing (the legs' load needs it)",
            )
        })
    };
    let mut pistons = Vec::with_capacity(N);
    for name in legs {
        let joint = model
            .robot
            .joints
            .iter()
            .find(|j| j.name == name)
            .ok_or_else(|| err(format!("joint '{name}'"), "is missing (the face drives it)"))?;
        let piston = frame_of(&joint.child.link)?;
        let axis = (piston.rotation * DVec3::from_array(joint.axis.xyz.0)).normalize();
        let pin = model
            .loops
            .iter()
            .find(|l| l.parent == joint.child.link)
            .ok_or_else(|| {
                err(
                    format!("link '{}'", joint.child.link),
                    "closes no loop joint to the canopy (the leg must carry it)",
                )
            })?;
        let mass_kg = link_named(&joint.child.link).map_or(0.0, |l| l.inertial.mass.value);
        pistons.push((joint.child.link.clone(), axis, pin, mass_kg));
    }
    let canopy = pistons[0].2.child.clone();
    if let Some((link, ..)) = pistons.iter().find(|p| p.2.child != canopy) {
        return Err(err(
            format!("link '{link}'"),
            "pins a different link than the other legs (they must carry one canopy)",
        ));
    }
    let hinge = model
        .robot
        .joints
        .iter()
        .find(|j| j.child.link == canopy)
        .ok_or_else(|| err(format!("link '{canopy}'"), "hangs on no URDF joint"))?;
    let canopy_frame = frame_of(&canopy)?;
    let h = canopy_frame.transform_point(DVec3::ZERO);
    let hinge_axis = (canopy_frame.rotation * DVec3::from_array(hinge.axis.xyz.0)).normalize();
    let canopy_link =
        link_named(&canopy).ok_or_else(|| err(format!("link '{canopy}'"), "is missing"))?;
    let c = canopy_frame.transform_point(DVec3::from_array(canopy_link.inertial.origin.xyz.0));
    let weight = DVec3::new(0.0, 0.0, -canopy_link.inertial.mass.value * GRAVITY_M_S2);
    let weight_moment = (c - h).cross(weight).dot(hinge_axis);
    // moment of a unit axial force in every leg
    let leg_moment: f64 = pistons
        .iter()
        .map(|(_, axis, pin, _)| {
            let p = canopy_frame.transform_point(DVec3::from_array(pin.child_origin.xyz));
            (p - h).cross(*axis).dot(hinge_axis)
        })
        .sum();
    if leg_moment.abs() < 1e-9 {
        return Err(err(
            format!("joint '{}'", hinge.name),
            "lies on the legs' line of action (they cannot hold the canopy)",
        ));
    }
    let f_n = -weight_moment / leg_moment;
    let mut loads = [0.0; N];
    for (load, (_, axis, _, m_p)) in loads.iter_mut().zip(&pistons) {
        *load = f_n + m_p * GRAVITY_M_S2 * axis.z;
    }
    Ok(loads)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::twin::load_model;

    /// The shipped support, by hand: canopy axes aligned with the world, centre of mass
    /// 1.5 m ahead of and 0.155 m above the hinge, leg pins at 1.1 m / 0.18 m, legs tilted
    /// 0.197396 rad forward. Per leg f = 1.5·m_c·g / (2·(1.1·cos θ − 0.18·sin θ)), plus the
    /// 160 kg piston's 160·g·cos θ.
    #[test]
    fn the_shipped_support_carries_its_canopy_by_the_hinge_moment() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/shield_support.urdf");
        let model = load_model(&path).unwrap();
        let loads = leg_static_loads_n(&model, ["leg_left", "leg_right"]).unwrap();
        let th = 0.197_396_f64;
        let g = 9.81;
        let f = 1.5 * 3200.0 * g / (2.0 * (1.1 * th.cos() - 0.18 * th.sin()));
        let expect = f + 160.0 * g * th.cos();
        for load in loads {
            assert!((load - expect).abs() < 1e-6 * expect, "{load} vs {expect}");
        }
        // more than half the canopy's weight: its centre lies ahead of the pins
        assert!(loads[0] > 0.5 * 3200.0 * g);
    }

    #[test]
    fn a_leg_that_does_not_exist_is_named() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/shield_support.urdf");
        let model = load_model(&path).unwrap();
        let e = leg_static_loads_n(&model, ["leg_middle"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("leg_middle") && e.contains("shield_support.urdf"),
            "{e}"
        );
    }
}
