//! `facetwin snapshot`: one offscreen frame of a scene at a given time, saved as PNG.

use std::path::Path;

use super::camera::{CameraSpec, OrbitCamera};
use super::error::RenderError;
use super::offscreen::{Offscreen, RgbaImage};
use super::scene::SceneSource;

/// Largest simulation step taken while advancing a source to the snapshot time, s.
pub const MAX_STEP_S: f64 = 1.0 / 60.0;

/// Steps `source` forward (in steps of at most [`MAX_STEP_S`]) until its time reaches `at_s`.
pub fn advance_to(source: &mut dyn SceneSource, at_s: f64) {
    while source.sim_time_s() + 1e-9 < at_s {
        let dt = (at_s - source.sim_time_s()).min(MAX_STEP_S);
        source.step(dt);
    }
}

/// Renders `source` at simulated time `at_s` as seen by `camera` into an image of `size` px.
pub fn render_image(
    source: &mut dyn SceneSource,
    at_s: f64,
    size: (u32, u32),
    camera: CameraSpec,
) -> Result<RgbaImage, RenderError> {
    let mut offscreen = Offscreen::new(size)?;
    advance_to(source, at_s);
    offscreen.capture(source.scene(), &OrbitCamera::from_spec(&camera), &|_, c| c)
}

/// Writes `image` to `out` as an 8-bit RGBA PNG.
pub fn write_png(image: &RgbaImage, out: &Path) -> Result<(), RenderError> {
    let io = |source| RenderError::Io {
        path: out.to_path_buf(),
        source,
    };
    let png_err = |e: png::EncodingError| RenderError::Png {
        path: out.to_path_buf(),
        message: e.to_string(),
    };
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let file = std::fs::File::create(out).map_err(io)?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), image.width, image.height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(png_err)?;
    writer.write_image_data(&image.pixels).map_err(png_err)?;
    writer.finish().map_err(png_err)
}

/// Renders `source` at `at_s` and saves the picture to `out` (PNG); works on a
/// software adapter (lavapipe) without a display.
pub fn snapshot(
    source: &mut dyn SceneSource,
    at_s: f64,
    size: (u32, u32),
    camera: CameraSpec,
    out: &Path,
) -> Result<(), RenderError> {
    let image = render_image(source, at_s, size, camera)?;
    write_png(&image, out)
}
