//! Loading and checking a URDF robot description plus its loop sidecar.
//!
//! This is the twin's entry for geometry and mass: `load_model` reads
//! `<name>.urdf` and, if present, `<name>.loops.toml` (see [`super::loops`]),
//! and rejects anything `instantiate` could not turn into rapier bodies and
//! joints faithfully. Nothing here panics on file content.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use glam::{DMat3, DVec3};
use urdf_rs::{Geometry, JointType, Robot};

use super::error::TwinError;
use super::frame::Frame;
use super::loops::{read_loops, LoopJoint};

/// Loop joint frames may disagree by this much at the reference configuration, m.
pub const LOOP_CLOSURE_TOLERANCE_M: f64 = 1e-4;
/// Loop joint frames may disagree by this much at the reference configuration, rad.
pub const LOOP_CLOSURE_TOLERANCE_RAD: f64 = 1e-4;

/// A parsed and checked robot description: the URDF tree and its loop joints.
#[derive(Debug, Clone)]
pub struct UrdfModel {
    /// The URDF file it was read from (labels errors).
    pub urdf_path: PathBuf,
    /// The sidecar it was read from, if any.
    pub loops_path: Option<PathBuf>,
    /// The URDF content.
    pub robot: Robot,
    /// Joints closing kinematic loops, from the sidecar.
    pub loops: Vec<LoopJoint>,
    root: String,
}

impl UrdfModel {
    /// Checks already parsed content. `urdf_path` and `loops_path` label errors.
    pub fn new(
        robot: Robot,
        urdf_path: &Path,
        loops: Vec<LoopJoint>,
        loops_path: Option<&Path>,
    ) -> Result<Self, TwinError> {
        let root = check_tree(&robot, urdf_path)?;
        for link in &robot.links {
            check_link(link, urdf_path)?;
        }
        for joint in &robot.joints {
            check_joint(joint, urdf_path)?;
        }
        let model = Self {
            urdf_path: urdf_path.to_path_buf(),
            loops_path: loops_path.map(Path::to_path_buf),
            robot,
            loops,
            root,
        };
        model.check_loops()?;
        Ok(model)
    }

    /// The link that is no joint's child.
    pub fn root_link(&self) -> &str {
        &self.root
    }

    /// Sum of the links' `<inertial><mass>`, kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.robot.links.iter().map(|l| l.inertial.mass.value).sum()
    }

    /// `root_from_link` of every link with all URDF joints at zero.
    pub fn reference_frames(&self) -> HashMap<String, Frame> {
        let mut frames = HashMap::new();
        frames.insert(self.root.clone(), Frame::IDENTITY);
        // `check_tree` guarantees a tree, so this terminates after ≤ joints passes.
        let mut pending: Vec<&urdf_rs::Joint> = self.robot.joints.iter().collect();
        while !pending.is_empty() {
            let before = pending.len();
            pending.retain(|j| {
                let Some(parent) = frames.get(&j.parent.link).copied() else {
                    return true;
                };
                let origin = Frame::from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0);
                frames.insert(j.child.link.clone(), parent.then(&origin));
                false
            });
            if pending.len() == before {
                break;
            }
        }
        frames
    }

    fn loops_file(&self) -> &Path {
        self.loops_path.as_deref().unwrap_or(&self.urdf_path)
    }

    fn check_loops(&self) -> Result<(), TwinError> {
        let path = self.loops_file();
        let links: HashSet<&str> = self.robot.links.iter().map(|l| l.name.as_str()).collect();
        let mut names: HashSet<&str> = self.robot.joints.iter().map(|j| j.name.as_str()).collect();
        let frames = self.reference_frames();
        for lj in &self.loops {
            let element = format!("loop joint '{}'", lj.name);
            if !names.insert(lj.name.as_str()) {
                return Err(TwinError::invalid(
                    path,
                    element,
                    "name is already used by another joint",
                ));
            }
            for (role, link) in [("parent", &lj.parent), ("child", &lj.child)] {
                if !links.contains(link.as_str()) {
                    let msg = format!("{role} link '{link}' does not exist");
                    return Err(TwinError::invalid(path, element, msg));
                }
            }
            if lj.parent == lj.child {
                return Err(TwinError::invalid(
                    path,
                    element,
                    "parent and child are the same link",
                ));
            }
            check_finite_axis(lj.axis, path, &element)?;
            let all = [
                lj.parent_origin.xyz,
                lj.parent_origin.rpy,
                lj.child_origin.xyz,
                lj.child_origin.rpy,
            ];
            if all.iter().flatten().any(|v| !v.is_finite()) {
                return Err(TwinError::invalid(
                    path,
                    element,
                    "origin values must be finite",
                ));
            }
            let (Some(p), Some(c)) = (frames.get(&lj.parent), frames.get(&lj.child)) else {
                return Err(TwinError::invalid(
                    path,
                    element,
                    "link is not reachable from the root",
                ));
            };
            let via_parent = p.then(&Frame::from_xyz_rpy(
                lj.parent_origin.xyz,
                lj.parent_origin.rpy,
            ));
            let via_child = c.then(&Frame::from_xyz_rpy(
                lj.child_origin.xyz,
                lj.child_origin.rpy,
            ));
            let gap_m = via_parent.translation_m.distance(via_child.translation_m);
            let gap_rad = via_parent.rotation.angle_between(via_child.rotation);
            if gap_m > LOOP_CLOSURE_TOLERANCE_M || gap_rad > LOOP_CLOSURE_TOLERANCE_RAD {
                let msg = format!(
                    "parent_origin and child_origin disagree by {:.1} mm and {:.4} rad at the \
                     reference configuration (all joints 0)",
                    gap_m * 1e3,
                    gap_rad
                );
                return Err(TwinError::invalid(path, element, msg));
            }
        }
        Ok(())
    }
}

/// Reads `urdf_path` and, if it exists, the sidecar `<stem>.loops.toml` beside it.
pub fn load_model(urdf_path: &Path) -> Result<UrdfModel, TwinError> {
    let text = std::fs::read_to_string(urdf_path).map_err(|source| TwinError::Io {
        path: urdf_path.to_path_buf(),
        source,
    })?;
    let robot = parse_urdf(&text, urdf_path)?;
    let loops_path = sidecar_path(urdf_path);
    let (loops, loops_path) = if loops_path.is_file() {
        (read_loops(&loops_path)?, Some(loops_path))
    } else {
        (Vec::new(), None)
    };
    UrdfModel::new(robot, urdf_path, loops, loops_path.as_deref())
}

/// `dir/name.urdf` → `dir/name.loops.toml`.
pub fn sidecar_path(urdf_path: &Path) -> PathBuf {
    urdf_path.with_extension("loops.toml")
}

/// Parses URDF text; `path` only labels errors.
pub fn parse_urdf(text: &str, path: &Path) -> Result<Robot, TwinError> {
    urdf_rs::read_from_string(text).map_err(|e| TwinError::Parse {
        path: path.to_path_buf(),
        message: format!("malformed URDF: {e}"),
    })
}

/// Checks names and the tree shape; returns the root link's name.
fn check_tree(robot: &Robot, path: &Path) -> Result<String, TwinError> {
    let mut links = HashSet::new();
    for link in &robot.links {
        if !links.insert(link.name.as_str()) {
            return Err(TwinError::invalid(
                path,
                format!("link '{}'", link.name),
                "name is used twice",
            ));
        }
    }
    let mut joints = HashSet::new();
    let mut parent_of: HashMap<&str, &str> = HashMap::new();
    for j in &robot.joints {
        let element = format!("joint '{}'", j.name);
        if !joints.insert(j.name.as_str()) {
            return Err(TwinError::invalid(path, element, "name is used twice"));
        }
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains(link.as_str()) {
                return Err(TwinError::invalid(
                    path,
                    element,
                    format!("{role} link '{link}' does not exist"),
                ));
            }
        }
        if parent_of
            .insert(j.child.link.as_str(), j.parent.link.as_str())
            .is_some()
        {
            let msg = format!(
                "link '{}' is already the child of another joint",
                j.child.link
            );
            return Err(TwinError::invalid(path, element, msg));
        }
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !parent_of.contains_key(n))
        .collect();
    let [root] = roots.as_slice() else {
        let msg = format!(
            "expected exactly one root link, found {}: {roots:?}",
            roots.len()
        );
        return Err(TwinError::invalid(
            path,
            format!("robot '{}'", robot.name),
            msg,
        ));
    };
    // With one root and one parent per link, a link not reaching the root lies on a cycle.
    for link in &robot.links {
        let mut at = link.name.as_str();
        for _ in 0..=robot.links.len() {
            match parent_of.get(at) {
                Some(p) => at = p,
                None => break,
            }
        }
        if at != *root {
            let msg = "lies on a cycle of joints; close loops in the .loops.toml sidecar";
            return Err(TwinError::invalid(
                path,
                format!("link '{}'", link.name),
                msg,
            ));
        }
    }
    Ok((*root).to_owned())
}

fn check_link(link: &urdf_rs::Link, path: &Path) -> Result<(), TwinError> {
    let element = format!("link '{}'", link.name);
    let mass_kg = link.inertial.mass.value;
    if !(mass_kg.is_finite() && mass_kg > 0.0) {
        let msg = format!("inertial mass must be positive and finite, got {mass_kg}");
        return Err(TwinError::invalid(path, element, msg));
    }
    let eig = symmetric_eigenvalues(&inertia_matrix(&link.inertial.inertia));
    let [a, b, c] = eig;
    let tol = 1e-9 * (a.abs() + b.abs() + c.abs());
    if !(eig.iter().all(|e| e.is_finite() && *e > 0.0)
        && a + b + tol >= c
        && a + c + tol >= b
        && b + c + tol >= a)
    {
        let msg = format!(
            "inertia must be positive definite with principal moments satisfying the triangle \
             inequality, got principal moments {a:.6e}, {b:.6e}, {c:.6e} kg·m²"
        );
        return Err(TwinError::invalid(path, element, msg));
    }
    for (i, c) in link.collision.iter().enumerate() {
        check_geometry(&c.geometry, path, &format!("{element}: collision {i}"))?;
    }
    Ok(())
}

fn check_geometry(geometry: &Geometry, path: &Path, element: &str) -> Result<(), TwinError> {
    let dims: Vec<f64> = match geometry {
        Geometry::Box { size } => size.0.to_vec(),
        Geometry::Cylinder { radius, length } | Geometry::Capsule { radius, length } => {
            vec![*radius, *length]
        }
        Geometry::Sphere { radius } => vec![*radius],
        Geometry::Mesh { filename, .. } => {
            let msg =
                format!("mesh geometry ('{filename}') is not supported; use boxes and cylinders");
            return Err(TwinError::invalid(path, element, msg));
        }
    };
    if dims.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
        return Err(TwinError::invalid(
            path,
            element,
            format!("dimensions must be positive, got {dims:?}"),
        ));
    }
    Ok(())
}

fn check_joint(joint: &urdf_rs::Joint, path: &Path) -> Result<(), TwinError> {
    let element = format!("joint '{}'", joint.name);
    match joint.joint_type {
        JointType::Revolute | JointType::Prismatic => {
            let (lo, hi) = (joint.limit.lower, joint.limit.upper);
            if lo.is_nan() || hi.is_nan() || lo > hi {
                let msg = format!("limit lower ({lo}) must not exceed upper ({hi})");
                return Err(TwinError::invalid(path, element, msg));
            }
            check_finite_axis(joint.axis.xyz.0, path, &element)
        }
        JointType::Continuous => check_finite_axis(joint.axis.xyz.0, path, &element),
        JointType::Fixed => Ok(()),
        ref other => {
            let msg =
                format!("type {other:?} is not supported (revolute, continuous, prismatic, fixed)");
            Err(TwinError::invalid(path, element, msg))
        }
    }
}

fn check_finite_axis(axis: [f64; 3], path: &Path, element: &str) -> Result<(), TwinError> {
    let v = DVec3::from_array(axis);
    if !v.is_finite() || v.length() < 1e-9 {
        return Err(TwinError::invalid(
            path,
            element,
            format!("axis {axis:?} must be finite and non-zero"),
        ));
    }
    Ok(())
}

/// The symmetric inertia tensor of `<inertia>`, kg·m², in the `<inertial><origin>` frame.
pub(crate) fn inertia_matrix(i: &urdf_rs::Inertia) -> DMat3 {
    DMat3::from_cols_array(&[
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    ])
}

/// Eigenvalues of a symmetric 3×3 matrix, ascending (closed form; Smith 1961).
fn symmetric_eigenvalues(mat: &DMat3) -> [f64; 3] {
    let m = mat.to_cols_array_2d();
    let p1 = m[0][1].powi(2) + m[0][2].powi(2) + m[1][2].powi(2);
    let tr = m[0][0] + m[1][1] + m[2][2];
    if p1 == 0.0 {
        let mut d = [m[0][0], m[1][1], m[2][2]];
        d.sort_by(f64::total_cmp);
        return d;
    }
    let q = tr / 3.0;
    let p2 = (m[0][0] - q).powi(2) + (m[1][1] - q).powi(2) + (m[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = (*mat - DMat3::from_diagonal(DVec3::splat(q))) * (1.0 / p);
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let largest = q + 2.0 * p * phi.cos();
    let smallest = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    [smallest, tr - largest - smallest, largest]
}
