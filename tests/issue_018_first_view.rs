//! The first view of a face (the camera the window and `snapshot` start with) shows the legs,
//! the rams and push bars, and the conveyor: rendered with a flat colour per part, each part
//! covers a share of the picture, and the pixels where the first supports' parts project are
//! that part's colour, not the background's or a canopy's. The coal face and the shearer are
//! drawn, the wall cut one step where the shearer has passed.

use facetwin::face::scene::{part_colour, COAL_RGBA, SHEARER_RGBA};
use facetwin::face::{coal, FaceScenario, FaceSim};
use facetwin::render::{advance_to, Instance, Offscreen, OrbitCamera, RenderError, RgbaImage};
use std::path::Path;

const SIZE: (u32, u32) = (960, 540);

/// The parts the test tells apart, each drawn in one saturated colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Part {
    Leg,
    Ram,
    Conveyor,
    Coal,
    Shearer,
    Other,
}

impl Part {
    fn of(rgba: [f32; 4]) -> Part {
        if rgba == part_colour("leg_left_barrel") {
            Part::Leg
        } else if rgba == part_colour("ram_rod") {
            Part::Ram
        } else if rgba == part_colour("pan/line_pan") {
            Part::Conveyor
        } else if rgba == COAL_RGBA {
            Part::Coal
        } else if rgba == SHEARER_RGBA {
            Part::Shearer
        } else {
            Part::Other
        }
    }

    fn flat(self) -> [f32; 4] {
        match self {
            Part::Leg => [1.0, 0.0, 0.0, 1.0],
            Part::Ram => [0.0, 0.0, 1.0, 1.0],
            Part::Conveyor => [0.0, 1.0, 0.0, 1.0],
            Part::Coal => [1.0, 1.0, 0.0, 1.0],
            Part::Shearer => [0.0, 1.0, 1.0, 1.0],
            Part::Other => [0.5, 0.5, 0.5, 1.0],
        }
    }

    /// Whether a lit pixel shows this part's flat colour (one or two channels dominant).
    fn shows(self, [r, g, b, _]: [u8; 4]) -> bool {
        let (r, g, b) = (i32::from(r), i32::from(g), i32::from(b));
        let one = |hi: i32, lo1: i32, lo2: i32| hi > 50 && hi > 2 * lo1 && hi > 2 * lo2;
        let two = |hi1: i32, hi2: i32, lo: i32| {
            hi1 > 50 && hi2 > 50 && hi1 > 2 * lo && hi2 > 2 * lo && (hi1 - hi2).abs() * 3 < hi1
        };
        match self {
            Part::Leg => one(r, g, b),
            Part::Ram => one(b, r, g),
            Part::Conveyor => one(g, r, b),
            Part::Coal => two(r, g, b),
            Part::Shearer => two(g, b, r),
            Part::Other => false,
        }
    }
}

fn face(supports: usize) -> FaceScenario {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/face-30.toml"),
    )
    .expect("shipped face")
    .replace("supports = 30", &format!("supports = {supports}"));
    FaceScenario::from_toml(&text, Path::new("first-view.toml")).expect("face scenario")
}

/// What was drawn: each instance with its part, the mesh prototypes, the camera.
struct FirstView {
    parts: Vec<(Part, Instance)>,
    shapes: Vec<facetwin::render::Shape>,
    camera: OrbitCamera,
}

/// The default view of an `n`-support face at `at_s`, each part in its flat colour, and what
/// was drawn; `None` where no adapter exists and CI is unset.
fn first_view(n: usize, at_s: f64) -> Option<(RgbaImage, FirstView)> {
    let view = facetwin::app::view::face_scene(face(n)).expect("face builds");
    let (mut source, spec) = (view.source, view.camera);
    advance_to(source.as_mut(), at_s);
    let scene = source.scene().clone();
    let parts: Vec<(Part, Instance)> = scene
        .instances
        .iter()
        .map(|i| (Part::of(scene.shapes[i.shape].rgba), *i))
        .collect();
    let style = |i: &Instance, _rgba: [f32; 4]| Part::of(scene.shapes[i.shape].rgba).flat();
    let camera = OrbitCamera::from_spec(&spec);
    let image = match Offscreen::new(SIZE).and_then(|mut o| o.capture(&scene, &camera, &style)) {
        Ok(img) => img,
        Err(RenderError::NoAdapter(why)) if std::env::var_os("CI").is_none() => {
            eprintln!("skipped: no graphics adapter ({why}); install mesa-vulkan-drivers");
            return None;
        }
        Err(e) => panic!("render failed: {e}"),
    };
    let shapes = scene.shapes.clone();
    Some((
        image,
        FirstView {
            parts,
            shapes,
            camera,
        },
    ))
}

fn pixel(img: &RgbaImage, x: i64, y: i64) -> Option<[u8; 4]> {
    let (w, h) = (i64::from(img.width), i64::from(img.height));
    ((0..w).contains(&x) && (0..h).contains(&y)).then(|| {
        let k = 4 * (y * w + x) as usize;
        [
            img.pixels[k],
            img.pixels[k + 1],
            img.pixels[k + 2],
            img.pixels[k + 3],
        ]
    })
}

fn share(img: &RgbaImage, part: Part) -> f64 {
    let n = img
        .pixels
        .chunks(4)
        .filter(|p| part.shows([p[0], p[1], p[2], p[3]]))
        .count();
    n as f64 / f64::from(img.width * img.height)
}

/// Points of an instance: a 5 × 5 grid on each face of its bounding box, pulled in by 10 %.
fn probe_points(scene_shapes: &[facetwin::render::Shape], i: &Instance) -> Vec<glam::Vec3> {
    let h = glam::Vec3::from(scene_shapes[i.shape].kind.half_extents_m()) * 0.9;
    let grid = [-0.8, -0.4, 0.0, 0.4, 0.8];
    let mut points = Vec::new();
    for k in 0..3 {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        for sign in [-1.0, 1.0] {
            for u in grid {
                for v in grid {
                    let mut p = glam::Vec3::ZERO;
                    p[k] = sign * h[k];
                    p[a] = u * h[a];
                    p[b] = v * h[b];
                    points.push(i.world_from_shape.transform_point3(p));
                }
            }
        }
    }
    points
}

/// Whether some piece of `part` of support `support` is seen where it projects: one of its
/// probe points lands on a pixel of that part's colour (within 2 px).
fn seen_where_it_projects(img: &RgbaImage, view: &FirstView, part: Part, support: u32) -> bool {
    let pieces: Vec<&Instance> = view
        .parts
        .iter()
        .filter(|(p, i)| *p == part && i.pick_id == support)
        .map(|(_, i)| i)
        .collect();
    assert!(!pieces.is_empty(), "support {support} has no {part:?}");
    pieces.iter().any(|i| {
        probe_points(&view.shapes, i).into_iter().any(|p| {
            let Some([x, y]) = view.camera.project(p, SIZE.0 as f32, SIZE.1 as f32) else {
                return false;
            };
            let (x, y) = (x.round() as i64, y.round() as i64);
            (-2..=2).any(|dx| {
                (-2..=2).any(|dy| pixel(img, x + dx, y + dy).is_some_and(|c| part.shows(c)))
            })
        })
    })
}

#[test]
fn the_first_view_shows_legs_rams_and_conveyor() {
    // mid-pass: the shearer is 6 supports along, the first groups advanced
    let Some((img, view)) = first_view(12, 20.0) else {
        return;
    };
    for (part, least) in [
        (Part::Leg, 0.01),
        (Part::Ram, 0.002),
        (Part::Conveyor, 0.01),
        (Part::Coal, 0.005),
        (Part::Shearer, 0.0005),
    ] {
        let s = share(&img, part);
        assert!(
            s >= least,
            "{part:?} covers {:.3}% of the first view",
            100.0 * s
        );
    }
    for support in 0..3 {
        for part in [Part::Leg, Part::Ram, Part::Conveyor] {
            assert!(
                seen_where_it_projects(&img, &view, part, support),
                "support {support}: its {part:?} is not seen where it projects"
            );
        }
    }
}

#[test]
fn the_first_view_fits_any_number_of_supports() {
    // once the shearer has moved off the first pans (it starts at the first support)
    for n in [5, 40] {
        let Some((img, view)) = first_view(n, 12.0) else {
            return;
        };
        for part in [Part::Leg, Part::Ram, Part::Conveyor] {
            assert!(share(&img, part) > 0.002, "{n} supports: no {part:?} seen");
            assert!(
                seen_where_it_projects(&img, &view, part, 0),
                "{n} supports: support 0's {part:?} is not seen where it projects"
            );
        }
    }
}

#[test]
fn the_shearer_cuts_the_wall_as_it_passes() {
    let mut sim = FaceSim::new(face(12)).expect("face builds");
    let wall0 = coal::initial_wall_x_m(&sim.cfg);
    let step = sim.cfg.advance.step_m;
    assert!((0..12).all(|i| (coal::wall_x_m(&sim, i) - wall0).abs() < 1e-12));
    let y_start = coal::shearer_y_m(&sim);
    while sim.time_s() < 12.0 {
        sim.step();
    }
    // 0.5 m/s for 11 s past the 1 s settle: 5.5 m, 3.7 supports along
    let at = coal::shearer_index(&sim);
    assert!((at - 11.0 * 0.5 / 1.5).abs() < 0.01, "shearer at {at}");
    assert!(coal::shearer_y_m(&sim) > y_start + 5.0);
    for i in 0..12 {
        let want = if (i as f64) <= at {
            wall0 + step
        } else {
            wall0
        };
        assert!(
            (coal::wall_x_m(&sim, i) - want).abs() < 1e-12,
            "support {i}: wall at {}, want {want}",
            coal::wall_x_m(&sim, i)
        );
    }
    let pan_x = sim
        .sample(coal::shearer_index(&sim).round() as usize)
        .pan_x_m;
    assert!((coal::shearer_x_m(&sim) - pan_x).abs() < 1e-6);
}
