//! `facetwin bench render`: offscreen frame times of a scene source.
//!
//! A frame is what the window does each frame: step the source by 1/60 s,
//! upload its instances and lines, draw, and wait for the GPU to finish.

use std::time::Instant;

use super::camera::{CameraSpec, OrbitCamera};
use super::error::RenderError;
use super::offscreen::Offscreen;
use super::scene::SceneSource;

/// Frames drawn and thrown away before timing (pipeline compilation, first uploads).
const WARMUP_FRAMES: usize = 5;

/// Frame-time statistics, seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTimes {
    /// Adapter the frames ran on.
    pub adapter: String,
    /// Frames timed.
    pub frames: usize,
    /// Mean frame time.
    pub mean_s: f64,
    /// Median.
    pub p50_s: f64,
    /// 95th percentile.
    pub p95_s: f64,
    /// Draw calls per frame.
    pub draw_calls: usize,
    /// Instances per frame.
    pub instances: usize,
    /// MSAA samples.
    pub samples: u32,
}

impl FrameTimes {
    /// Frames per second at the mean frame time.
    pub fn fps(&self) -> f64 {
        1.0 / self.mean_s
    }

    fn from_samples(
        adapter: String,
        mut samples_s: Vec<f64>,
        draw_calls: usize,
        instances: usize,
        samples: u32,
    ) -> Self {
        samples_s.sort_by(f64::total_cmp);
        let n = samples_s.len().max(1);
        let at = |q: f64| {
            samples_s
                .get(((n - 1) as f64 * q).round() as usize)
                .copied()
                .unwrap_or(0.0)
        };
        Self {
            adapter,
            frames: samples_s.len(),
            mean_s: samples_s.iter().sum::<f64>() / n as f64,
            p50_s: at(0.5),
            p95_s: at(0.95),
            draw_calls,
            instances,
            samples,
        }
    }
}

impl std::fmt::Display for FrameTimes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} frames on {}, {}x MSAA: mean {:.2} ms, p50 {:.2} ms, p95 {:.2} ms, {:.1} fps ({} instances, {} draw calls)",
            self.frames,
            self.adapter,
            self.samples,
            self.mean_s * 1e3,
            self.p50_s * 1e3,
            self.p95_s * 1e3,
            self.fps(),
            self.instances,
            self.draw_calls
        )
    }
}

/// Times `frames` offscreen frames of `source` at `size` px seen by `camera`, with at
/// most `max_samples` MSAA samples (`None`: the renderer's 4).
pub fn bench_render(
    source: &mut dyn SceneSource,
    size: (u32, u32),
    frames: usize,
    camera: CameraSpec,
    max_samples: Option<u32>,
) -> Result<FrameTimes, RenderError> {
    let mut offscreen = Offscreen::with_samples(size, max_samples)?;
    let camera = OrbitCamera::from_spec(&camera);
    let mut samples = Vec::with_capacity(frames);
    for k in 0..WARMUP_FRAMES + frames {
        let start = Instant::now();
        source.step(1.0 / 60.0);
        offscreen.draw(source.scene(), &camera, &|_, c| c)?;
        if k >= WARMUP_FRAMES {
            samples.push(start.elapsed().as_secs_f64());
        }
    }
    let instances = source.scene().instances.len();
    Ok(FrameTimes::from_samples(
        offscreen.gpu.adapter_summary(),
        samples,
        offscreen.renderer.draw_call_count(),
        instances,
        offscreen.renderer.sample_count(),
    ))
}
