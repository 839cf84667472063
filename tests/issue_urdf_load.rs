//! The shipped URDF descriptions load with their documented links, joints and mass; a shield support with its cylinders held stands on a floor without sagging; broken descriptions are rejected with errors that name the file and the element.

use std::path::{Path, PathBuf};

use facetwin::twin::{instantiate, load_model, self_excluding_groups, TwinError, UrdfModel};
use rapier3d::prelude::*;

fn urdf(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("urdf")
        .join(name)
}

fn shield() -> UrdfModel {
    load_model(&urdf("shield_support.urdf")).expect("shipped shield support loads")
}

/// Documented in urdf/README.md.
const SHIELD_MASS_KG: f64 = 12_000.0;
const LINE_PAN_MASS_KG: f64 = 1_500.0;
/// Solver iterations per 1/60 s step for a shield support (urdf/README.md).
const SUPPORT_SOLVER_ITERATIONS: usize = 64;

#[test]
fn shield_support_has_the_documented_links_and_joints() {
    let model = shield();
    let mut links: Vec<&str> = model.robot.links.iter().map(|l| l.name.as_str()).collect();
    links.sort_unstable();
    let mut expected = vec![
        "base",
        "canopy",
        "caving_shield",
        "front_link",
        "rear_link",
        "leg_left_barrel",
        "leg_left_piston",
        "leg_right_barrel",
        "leg_right_piston",
        "ram_barrel",
        "ram_rod",
        "push_bar",
        "balance_jack_barrel",
        "balance_jack_rod",
    ];
    expected.sort_unstable();
    assert_eq!(links, expected);
    assert_eq!(model.root_link(), "base");
    assert_eq!(model.robot.joints.len(), links.len() - 1, "a tree");
    assert_eq!(model.loops.len(), 4, "lemniscate, two legs, balance jack");
    for name in ["leg_left", "leg_right", "ram", "balance_jack"] {
        let j = model
            .robot
            .joints
            .iter()
            .find(|j| j.name == name)
            .expect(name);
        assert_eq!(j.joint_type, urdf_rs::JointType::Prismatic, "{name}");
        assert!(j.limit.lower < j.limit.upper, "{name}");
    }
    let ram = model
        .robot
        .joints
        .iter()
        .find(|j| j.name == "ram")
        .expect("ram");
    assert!(
        ram.limit.upper - ram.limit.lower >= 0.7,
        "ram stroke ≥ 0.7 m"
    );
    for link in &model.robot.links {
        assert!(
            !link.visual.is_empty() && !link.collision.is_empty(),
            "{}",
            link.name
        );
    }
}

#[test]
fn masses_match_the_documented_figures() {
    let shield = shield();
    assert!(
        (shield.total_mass_kg() - SHIELD_MASS_KG).abs() < 1.0,
        "{}",
        shield.total_mass_kg()
    );
    let heaviest = shield
        .robot
        .links
        .iter()
        .max_by(|a, b| a.inertial.mass.value.total_cmp(&b.inertial.mass.value))
        .expect("links");
    assert_eq!(heaviest.name, "base");
    let pan = load_model(&urdf("line_pan.urdf")).expect("shipped line pan loads");
    assert!(pan.loops.is_empty());
    assert!(
        (pan.total_mass_kg() - LINE_PAN_MASS_KG).abs() < 1.0,
        "{}",
        pan.total_mass_kg()
    );
}

struct Scene {
    world: PhysicsWorld,
    canopy: RigidBodyHandle,
    base: RigidBodyHandle,
}

fn support_on_floor(model: &UrdfModel, can_sleep: bool) -> Scene {
    let mut world = PhysicsWorld {
        gravity: Vector::new(0.0, 0.0, -9.81),
        ..PhysicsWorld::default()
    };
    // The four closed loops with 18–160 kg cylinder parts between 1.5–3.2 t
    // plates need more than rapier's default 4 iterations (urdf/README.md).
    world.integration_parameters.num_solver_iterations = SUPPORT_SOLVER_ITERATIONS;
    let floor = world
        .bodies
        .insert(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.5)));
    world.colliders.insert_with_parent(
        ColliderBuilder::cuboid(10.0, 10.0, 0.5).friction(0.6),
        floor,
        &mut world.bodies,
    );
    let inst = instantiate(
        model,
        Pose::IDENTITY,
        self_excluding_groups(Group::GROUP_2),
        &mut world.bodies,
        &mut world.colliders,
        &mut world.impulse_joints,
    )
    .expect("instantiates");
    assert_eq!(inst.links.len(), model.robot.links.len());
    assert_eq!(
        inst.joints.len(),
        model.robot.joints.len() + model.loops.len()
    );
    let body_mass_kg: f64 = inst
        .links
        .values()
        .map(|h| f64::from(world.bodies[*h].mass()))
        .sum();
    assert!(
        (body_mass_kg - model.total_mass_kg()).abs() < 1.0,
        "mass from <inertial>: {body_mass_kg}"
    );
    if !can_sleep {
        for h in inst.links.values() {
            *world.bodies[*h].activation_mut() = RigidBodyActivation::cannot_sleep();
        }
    }
    // Hold every cylinder: lock the prismatic axis, as closed valves would.
    for j in model
        .robot
        .joints
        .iter()
        .filter(|j| j.joint_type == urdf_rs::JointType::Prismatic)
    {
        let joint = world
            .impulse_joints
            .get_mut(inst.joints[&j.name], true)
            .expect("joint");
        joint.data.lock_axes(JointAxesMask::LIN_X);
    }
    Scene {
        canopy: inst.links["canopy"],
        base: inst.links["base"],
        world,
    }
}

#[test]
fn held_support_stands_on_the_floor() {
    canopy_stays_put(true);
}

/// Sleeping would freeze a slow sag; the invariant must hold while awake too.
#[test]
fn held_support_stands_on_the_floor_while_awake() {
    canopy_stays_put(false);
}

fn canopy_stays_put(can_sleep: bool) {
    let model = shield();
    let mut scene = support_on_floor(&model, can_sleep);
    // Canopy tip (front top edge) and canopy frame, both in the canopy frame.
    let points = [Vector::new(3.05, 0.0, 0.28), Vector::new(0.0, 0.0, 0.0)];
    let at_start: Vec<Vector> = points
        .iter()
        .map(|p| scene.world.bodies[scene.canopy].position() * *p)
        .collect();
    let base_at_start = scene.world.bodies[scene.base].translation();
    let steps = (2.0 / scene.world.integration_parameters.dt).round() as usize;
    let mut worst_mm = 0.0f32;
    let mut base_drift_mm = 0.0f32;
    for _ in 0..steps {
        scene.world.step();
        base_drift_mm = base_drift_mm
            .max((scene.world.bodies[scene.base].translation() - base_at_start).length() * 1e3);
        let pose = *scene.world.bodies[scene.canopy].position();
        for (p, p0) in points.iter().zip(&at_start) {
            worst_mm = worst_mm.max(((pose * *p).z - p0.z).abs() * 1e3);
        }
    }
    let v = scene.world.bodies[scene.canopy].linvel().length();
    println!("canopy height excursion over 2 s: {worst_mm:.3} mm, base drift {base_drift_mm:.3} mm, final canopy speed {v:.2e} m/s");
    assert!(worst_mm < 2.0, "canopy moved {worst_mm} mm");
    assert!(base_drift_mm < 1.0, "base moved {base_drift_mm} mm");
    assert!(v < 1e-2, "canopy still moving at {v} m/s");
}

fn write_pair(dir: &Path, urdf_text: &str, loops_text: Option<&str>) -> PathBuf {
    let path = dir.join("broken.urdf");
    std::fs::write(&path, urdf_text).expect("write urdf");
    if let Some(text) = loops_text {
        std::fs::write(dir.join("broken.loops.toml"), text).expect("write sidecar");
    }
    path
}

fn shipped_text(name: &str) -> String {
    std::fs::read_to_string(urdf(name)).expect("read shipped file")
}

fn load_err(urdf_text: &str, loops_text: Option<&str>) -> (TwinError, String) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write_pair(dir.path(), urdf_text, loops_text);
    let err = load_model(&path).expect_err("must be rejected");
    let msg = err.to_string();
    println!("{msg}");
    (err, msg)
}

#[test]
fn malformed_xml_names_the_file_and_the_parser_message() {
    let text = shipped_text("shield_support.urdf").replacen("</link>", "</lnk>", 1);
    let (err, msg) = load_err(&text, None);
    assert!(matches!(err, TwinError::Parse { .. }), "{err:?}");
    assert!(msg.contains("broken.urdf: malformed URDF"), "{msg}");
}

#[test]
fn joint_naming_a_missing_link_names_file_joint_and_link() {
    let text = shipped_text("shield_support.urdf")
        .replace(r#"<child link="ram_rod"/>"#, r#"<child link="ram_rodd"/>"#);
    let (err, msg) = load_err(&text, None);
    assert!(matches!(err, TwinError::Invalid { .. }), "{err:?}");
    assert!(
        msg.contains("broken.urdf: joint 'ram': child link 'ram_rodd' does not exist"),
        "{msg}"
    );
}

#[test]
fn non_positive_mass_names_the_link() {
    let text = shipped_text("line_pan.urdf").replacen(
        r#"<mass value="1455"/>"#,
        r#"<mass value="-1455"/>"#,
        1,
    );
    let (_, msg) = load_err(&text, None);
    assert!(
        msg.contains("broken.urdf: link 'line_pan': inertial mass must be positive"),
        "{msg}"
    );
}

#[test]
fn broken_sidecar_names_the_sidecar_and_the_loop_joint() {
    let urdf_text = shipped_text("shield_support.urdf");
    let loops = shipped_text("shield_support.loops.toml");

    let missing = loops.replacen(r#"child = "canopy""#, r#"child = "canopyy""#, 1);
    let (_, msg) = load_err(&urdf_text, Some(&missing));
    assert!(
        msg.contains(
            "broken.loops.toml: loop joint 'leg_left_canopy': child link 'canopyy' does not exist"
        ),
        "{msg}"
    );

    let syntax = loops.replacen("axis = [0, 1, 0]", "axis = [0, 1, 0", 1);
    let (err, msg) = load_err(&urdf_text, Some(&syntax));
    assert!(matches!(err, TwinError::Parse { .. }), "{err:?}");
    assert!(
        msg.contains("broken.loops.toml:") && msg.contains("line"),
        "{msg}"
    );

    let misplaced = loops.replacen("xyz = [1.1, 0.425, 0.18]", "xyz = [1.1, 0.425, 0.23]", 1);
    let (_, msg) = load_err(&urdf_text, Some(&misplaced));
    assert!(
        msg.contains(
            "loop joint 'leg_left_canopy': parent_origin and child_origin disagree by 50.0 mm"
        ),
        "{msg}"
    );

    let unknown_type = loops.replacen(r#"type = "revolute""#, r#"type = "hinge""#, 1);
    let (_, msg) = load_err(&urdf_text, Some(&unknown_type));
    assert!(
        msg.contains("broken.loops.toml:") && msg.contains("hinge"),
        "{msg}"
    );
}
