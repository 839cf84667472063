//! A snapshot of the demo face shows the supports where the camera projects them,
//! in their own colours, on a lit, non-blank picture (offscreen, software adapter OK).

use facetwin::render::{
    render_image, snapshot, CameraSpec, DemoFace, OrbitCamera, RenderError, RgbaImage,
};
use glam::Vec3;

const SIZE: (u32, u32) = (640, 400);

/// Renders, or returns `None` where no adapter exists and CI is unset (a developer's
/// machine without Vulkan/GL); under CI a missing adapter fails the test.
fn render_or_skip(n: usize, at_s: f64, camera: CameraSpec) -> Option<RgbaImage> {
    match render_image(&mut DemoFace::new(n), at_s, SIZE, camera) {
        Ok(img) => Some(img),
        Err(RenderError::NoAdapter(why)) if std::env::var_os("CI").is_none() => {
            eprintln!("skipped: no graphics adapter ({why}); install mesa-vulkan-drivers");
            None
        }
        Err(e) => panic!("render failed: {e}"),
    }
}

fn is_canopy_yellow([r, g, b, _]: [u8; 4]) -> bool {
    r > 150 && g > 95 && b < 90 && i32::from(r) - i32::from(b) > 90 && r >= g
}

fn side_camera(n: usize) -> CameraSpec {
    let mid_y = DemoFace::support_y_m(n - 1) / 2.0;
    CameraSpec {
        eye_m: [-9.0, mid_y, 9.0],
        target_m: [0.5, mid_y, 0.5],
        fov_y_deg: 60.0,
    }
}

#[test]
fn demo_face_snapshot_shows_supports_in_place_and_colour() {
    let n = 8;
    let camera = side_camera(n);
    let Some(img) = render_or_skip(n, 1.0, camera) else {
        return;
    };
    assert_eq!((img.width, img.height), SIZE);

    // Not blank: many distinct colours, and more than the background.
    let mut colours: Vec<[u8; 4]> = img
        .pixels
        .chunks(4)
        .map(|p| [p[0], p[1], p[2], p[3]])
        .collect();
    let yellow = colours.iter().filter(|&&p| is_canopy_yellow(p)).count();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 200,
        "only {} distinct colours",
        colours.len()
    );
    let share = yellow as f64 / (SIZE.0 * SIZE.1) as f64;
    assert!(
        share > 0.05,
        "canopy yellow covers only {:.1}% of the picture",
        share * 100.0
    );

    // Each support's canopy is where the camera projects it; beyond the face's ends it is not.
    let orbit = OrbitCamera::from_spec(&camera);
    let probe = |y_m: f32| {
        let p = orbit
            .project(Vec3::new(0.2, y_m, 1.5), SIZE.0 as f32, SIZE.1 as f32)
            .expect("in front of the camera");
        img.pixel(p[0].round() as u32, p[1].round() as u32)
    };
    for i in 0..n {
        let px = probe(DemoFace::support_y_m(i));
        assert!(
            is_canopy_yellow(px),
            "support {i}: pixel {px:?} is not canopy yellow"
        );
    }
    let beyond = probe(DemoFace::support_y_m(n - 1) + 3.0);
    assert!(
        !is_canopy_yellow(beyond),
        "canopy colour past the last support: {beyond:?}"
    );

    // The grey ground (lit, with its grid) fills what the supports leave.
    let grey = img
        .pixels
        .chunks(4)
        .filter(|p| {
            let (r, g, b) = (i32::from(p[0]), i32::from(p[1]), i32::from(p[2]));
            (40..200).contains(&r) && (r - g).abs() < 12 && (g - b).abs() < 15
        })
        .count();
    assert!(
        grey > (SIZE.0 * SIZE.1 / 20) as usize,
        "little grey ground ({grey} px)"
    );
}

#[test]
fn snapshot_writes_a_png_of_the_requested_size() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("frames/face.png");
    let camera = CameraSpec::overview(20, 1.5);
    match snapshot(&mut DemoFace::new(20), 0.5, SIZE, camera, &out) {
        Ok(()) => {}
        Err(RenderError::NoAdapter(_)) if std::env::var_os("CI").is_none() => return,
        Err(e) => panic!("snapshot failed: {e}"),
    }
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&out).expect("png exists"),
    ));
    let reader = decoder.read_info().expect("valid png");
    let info = reader.info();
    assert_eq!((info.width, info.height), SIZE);
    assert_eq!(info.color_type, png::ColorType::Rgba);
}

#[test]
fn twin_face_snapshot_shows_its_canopies_and_bases() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/face-30.toml"),
    )
    .expect("shipped face")
    .replace("supports = 30", "supports = 6");
    let cfg = facetwin::face::FaceScenario::from_toml(&text, std::path::Path::new("f6.toml"))
        .expect("face scenario");
    let sim = facetwin::face::FaceSim::new(cfg).expect("face builds");
    let mut source = facetwin::face::scene::FaceScene::new(sim);
    let image = match render_image(
        &mut source,
        0.2,
        SIZE,
        facetwin::face::scene::overview_camera(6),
    ) {
        Ok(img) => img,
        Err(RenderError::NoAdapter(why)) if std::env::var_os("CI").is_none() => {
            eprintln!("skipped: no GPU adapter ({why})");
            return;
        }
        Err(e) => panic!("{e}"),
    };
    let pixels: Vec<[u8; 4]> = image
        .pixels
        .chunks(4)
        .map(|p| [p[0], p[1], p[2], p[3]])
        .collect();
    let yellow = pixels.iter().filter(|&&p| is_canopy_yellow(p)).count();
    let share = yellow as f64 / pixels.len() as f64;
    assert!(
        share > 0.02,
        "canopy yellow covers only {:.2}% of the picture",
        share * 100.0
    );
    // the face is centred: the middle column band holds canopy pixels, the far left and right do not
    let (w, h) = (SIZE.0 as usize, SIZE.1 as usize);
    let column_has_yellow = |x: usize| (0..h).any(|y| is_canopy_yellow(pixels[y * w + x]));
    assert!(
        column_has_yellow(w / 2),
        "no canopy in the middle of the picture"
    );
    assert!(
        !column_has_yellow(2) && !column_has_yellow(w - 3),
        "canopies at the picture's edges"
    );
}
