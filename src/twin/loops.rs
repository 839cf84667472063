//! Loop-closing joints: the sidecar `<name>.loops.toml` next to a URDF file.
//!
//! URDF describes a kinematic tree. Linkages such as a shield support's
//! lemniscate or its legs (barrel on the base, piston head in the canopy) close
//! loops; the joint that closes each loop is declared in the sidecar:
//!
//! ```toml
//! [[joint]]
//! name = "leg_left_canopy"
//! type = "revolute"            # "revolute" | "fixed" | "spherical"
//! parent = "leg_left_piston"
//! child = "canopy"
//! parent_origin = { xyz = [0, 0, 0], rpy = [0, 0, 0] }       # joint frame in the parent link, m / rad
//! child_origin = { xyz = [1.1, 0.425, 0.18], rpy = [0, 0.197396, 0] }  # same frame in the child link
//! axis = [0, 1, 0]             # in the joint frame, as URDF's <axis>
//! ```
//!
//! At the reference configuration (all URDF joints at zero) both placements of
//! the joint frame must coincide in the world; `load_model` checks this.

use std::path::Path;

use serde::Deserialize;

use super::error::TwinError;

/// The kinds of loop-closing joint the sidecar may declare.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopJointType {
    /// One rotational freedom about `axis`, no limits.
    Revolute,
    /// No freedom.
    Fixed,
    /// Three rotational freedoms about the joint frame's origin (a ball socket).
    Spherical,
}

/// A pose given the URDF way: translation in m, fixed-axis roll-pitch-yaw in rad.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Origin {
    /// Translation, m.
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw about the fixed x, y, z axes, rad.
    #[serde(default)]
    pub rpy: [f64; 3],
}

/// One loop-closing joint between two links of the URDF tree.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopJoint {
    /// Unique among the loop joints and the URDF joints.
    pub name: String,
    /// What the joint lets move.
    #[serde(rename = "type")]
    pub joint_type: LoopJointType,
    /// Name of the parent link.
    pub parent: String,
    /// Name of the child link.
    pub child: String,
    /// The joint frame in the parent link's frame.
    pub parent_origin: Origin,
    /// The joint frame in the child link's frame.
    pub child_origin: Origin,
    /// Rotation axis in the joint frame (unit length after normalisation; not zero).
    #[serde(default = "default_axis")]
    pub axis: [f64; 3],
}

fn default_axis() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LoopFile {
    #[serde(default)]
    joint: Vec<LoopJoint>,
}

/// Parses sidecar text; `path` only labels errors.
pub fn parse_loops(text: &str, path: &Path) -> Result<Vec<LoopJoint>, TwinError> {
    let file: LoopFile = toml::from_str(text).map_err(|e| TwinError::Parse {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_owned(),
    })?;
    Ok(file.joint)
}

/// Reads a sidecar file.
pub fn read_loops(path: &Path) -> Result<Vec<LoopJoint>, TwinError> {
    let text = std::fs::read_to_string(path).map_err(|source| TwinError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_loops(&text, path)
}
