//! Rendering without a window: an `Rgba8Unorm` texture, copied to a buffer and read back.

use super::camera::OrbitCamera;
use super::error::RenderError;
use super::gpu::Gpu;
use super::renderer::{supported_sample_count, InstanceStyle, SceneRenderer};
use super::scene::RenderScene;

/// Format of offscreen pictures (display values, as written to PNG).
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// An RGBA8 picture, rows top to bottom, no padding.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbaImage {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub pixels: Vec<u8>,
}

impl RgbaImage {
    /// The RGBA of pixel (`x`, `y`).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [
            self.pixels[i],
            self.pixels[i + 1],
            self.pixels[i + 2],
            self.pixels[i + 3],
        ]
    }
}

/// A renderer drawing into its own texture, with the buffer to read it back.
pub struct Offscreen {
    /// The device.
    pub gpu: Gpu,
    /// The scene renderer.
    pub renderer: SceneRenderer,
    size_px: (u32, u32),
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row_bytes: u32,
}

impl Offscreen {
    /// Opens a headless device and targets of `size_px`, with 4× MSAA where supported.
    pub fn new(size_px: (u32, u32)) -> Result<Self, RenderError> {
        Self::with_samples(size_px, None)
    }

    /// As [`Offscreen::new`], with at most `max_samples` MSAA samples (`None`: 4).
    pub fn with_samples(
        size_px: (u32, u32),
        max_samples: Option<u32>,
    ) -> Result<Self, RenderError> {
        if size_px.0 == 0 || size_px.1 == 0 {
            return Err(RenderError::Invalid(format!(
                "image size {}x{} must be at least 1x1",
                size_px.0, size_px.1
            )));
        }
        let gpu = Gpu::headless()?;
        let samples = supported_sample_count(&gpu.adapter, OFFSCREEN_FORMAT)
            .min(max_samples.unwrap_or(u32::MAX).max(1));
        let renderer = SceneRenderer::init(&gpu.device, OFFSCREEN_FORMAT, samples, size_px);
        let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen colour"),
            size: wgpu::Extent3d {
                width: size_px.0,
                height: size_px.1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded_row_bytes = (size_px.0 * 4).div_ceil(align) * align;
        let readback = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("offscreen readback"),
            size: u64::from(padded_row_bytes) * u64::from(size_px.1),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Self {
            gpu,
            renderer,
            size_px,
            texture,
            view,
            readback,
            padded_row_bytes,
        })
    }

    /// Uploads and draws one frame, and waits for the GPU to finish it.
    pub fn draw(
        &mut self,
        scene: &RenderScene,
        camera: &OrbitCamera,
        style: InstanceStyle<'_>,
    ) -> Result<(), RenderError> {
        self.submit(scene, camera, style, false)
    }

    /// Draws one frame and returns it.
    pub fn capture(
        &mut self,
        scene: &RenderScene,
        camera: &OrbitCamera,
        style: InstanceStyle<'_>,
    ) -> Result<RgbaImage, RenderError> {
        self.submit(scene, camera, style, true)?;
        self.read_back()
    }

    fn submit(
        &mut self,
        scene: &RenderScene,
        camera: &OrbitCamera,
        style: InstanceStyle<'_>,
        copy_out: bool,
    ) -> Result<(), RenderError> {
        let Gpu { device, queue, .. } = &self.gpu;
        self.renderer.update(device, queue, scene, camera, style);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("offscreen frame"),
        });
        self.renderer.render(&mut encoder, &self.view);
        if copy_out {
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture: &self.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &self.readback,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(self.padded_row_bytes),
                        rows_per_image: Some(self.size_px.1),
                    },
                },
                wgpu::Extent3d {
                    width: self.size_px.0,
                    height: self.size_px.1,
                    depth_or_array_layers: 1,
                },
            );
        }
        queue.submit([encoder.finish()]);
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        Ok(())
    }

    fn read_back(&self) -> Result<RgbaImage, RenderError> {
        let slice = self.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            // The receiver waits below; a closed channel only means it gave up.
            let _ = tx.send(r);
        });
        self.gpu
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let (w, h) = self.size_px;
        let mut pixels = Vec::with_capacity((w * h * 4) as usize);
        {
            let mapped = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            for row in mapped.chunks(self.padded_row_bytes as usize) {
                pixels.extend_from_slice(&row[..(w * 4) as usize]);
            }
        }
        self.readback.unmap();
        Ok(RgbaImage {
            width: w,
            height: h,
            pixels,
        })
    }
}
