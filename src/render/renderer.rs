//! Draws a [`RenderScene`] into a colour target: ground, instanced solids, lines.
//!
//! `init` builds pipelines and targets, `resize` rebuilds the size-dependent
//! targets (MSAA colour, depth), `update` uploads one frame's instances, lines
//! and camera, `render` records the pass. Instances are bucketed by shape, so a
//! frame is one draw call per prototype plus one for the ground and one for all
//! lines, whatever the number of supports.

use std::num::NonZeroU64;

use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

use super::camera::OrbitCamera;
use super::mesh::{Mesh, Vertex};
use super::scene::{Instance, RenderScene, ShapeKind};

/// Depth buffer format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Preferred MSAA sample count (falls back to 1 where the format does not support it).
pub const MSAA_SAMPLES: u32 = 4;
/// Background, also the fog colour (display values).
const CLEAR_RGB: [f32; 3] = [0.12, 0.13, 0.15];
const GROUND_RGBA: [f32; 4] = [0.2, 0.21, 0.22, 1.0];
const GRID_RGBA: [f32; 4] = [0.32, 0.34, 0.36, 1.0];
/// Grid lines sit this far above the ground plane to win the depth test, m.
const GRID_LIFT_M: f32 = 0.004;

/// The uniform block shared by both shaders (see `shaders/mesh.wgsl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    clip_from_world: [[f32; 4]; 4],
    eye_m: [f32; 4],
    to_light: [f32; 4],
    params: [f32; 4],
}

/// One row of the instance buffer.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct InstanceRaw {
    world_from_shape: [[f32; 4]; 4],
    rgba: [f32; 4],
}

/// One line-list vertex.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct LineVertex {
    position_m: [f32; 3],
    rgba: [f32; 4],
}

/// Where one prototype's triangles lie in the shared mesh buffers.
#[derive(Debug, Clone, Copy)]
struct MeshRange {
    base_vertex: i32,
    first_index: u32,
    index_count: u32,
}

/// One instanced draw: a prototype and its rows in the instance buffer.
#[derive(Debug, Clone)]
struct Draw {
    mesh: MeshRange,
    instances: std::ops::Range<u32>,
}

/// Colours an instance: given the instance and its resolved colour (tint or shape
/// colour), returns the colour to draw. Lets the window highlight a selection
/// without the scene knowing.
pub type InstanceStyle<'a> = &'a dyn Fn(&Instance, [f32; 4]) -> [f32; 4];

/// A growable GPU buffer with a label and fixed usage.
struct GrowBuffer {
    label: &'static str,
    usage: wgpu::BufferUsages,
    buffer: wgpu::Buffer,
    capacity_bytes: u64,
}

impl GrowBuffer {
    fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages) -> Self {
        let capacity_bytes = 4096;
        Self {
            label,
            usage,
            buffer: Self::create(device, label, usage, capacity_bytes),
            capacity_bytes,
        }
    }

    fn create(
        device: &wgpu::Device,
        label: &str,
        usage: wgpu::BufferUsages,
        size: u64,
    ) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) {
        let needed = bytes.len() as u64;
        if needed > self.capacity_bytes {
            self.capacity_bytes = needed.next_power_of_two();
            self.buffer = Self::create(device, self.label, self.usage, self.capacity_bytes);
        }
        if !bytes.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytes);
        }
    }
}

/// Size-dependent render targets.
struct Targets {
    size_px: (u32, u32),
    msaa_color: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
}

/// The scene renderer; see the module doc for its phases.
pub struct SceneRenderer {
    color_format: wgpu::TextureFormat,
    sample_count: u32,
    globals_buffer: wgpu::Buffer,
    globals_bind_group: wgpu::BindGroup,
    mesh_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    mesh_shapes: Vec<ShapeKind>,
    mesh_ranges: Vec<MeshRange>,
    ground_range: MeshRange,
    mesh_vertices: wgpu::Buffer,
    mesh_indices: wgpu::Buffer,
    instances: GrowBuffer,
    lines: GrowBuffer,
    draws: Vec<Draw>,
    ground_instance: u32,
    line_vertex_count: u32,
    targets: Targets,
}

/// Where a scene pipeline draws: its layout, colour format and MSAA count.
#[derive(Clone, Copy)]
struct PipelineTarget<'a> {
    layout: &'a wgpu::PipelineLayout,
    format: wgpu::TextureFormat,
    sample_count: u32,
}

/// The largest MSAA count up to [`MSAA_SAMPLES`] that `format` and the depth format support.
pub fn supported_sample_count(adapter: &wgpu::Adapter, format: wgpu::TextureFormat) -> u32 {
    let color = adapter.get_texture_format_features(format).flags;
    let depth = adapter.get_texture_format_features(DEPTH_FORMAT).flags;
    [MSAA_SAMPLES, 2]
        .into_iter()
        .find(|&n| color.sample_count_supported(n) && depth.sample_count_supported(n))
        .unwrap_or(1)
}

fn srgb_to_linear(c: f32) -> f32 {
    c.powf(2.2)
}

impl SceneRenderer {
    /// Builds pipelines for targets of `color_format` with `sample_count` samples, and
    /// targets of `size_px`.
    pub fn init(
        device: &wgpu::Device,
        color_format: wgpu::TextureFormat,
        sample_count: u32,
        size_px: (u32, u32),
    ) -> Self {
        let globals_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scene globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene globals layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: NonZeroU64::new(std::mem::size_of::<Globals>() as u64),
                },
                count: None,
            }],
        });
        let globals_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene globals bind group"),
            layout: &globals_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals_buffer.as_entire_binding(),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene pipeline layout"),
            bind_group_layouts: &[Some(&globals_layout)],
            immediate_size: 0,
        });
        let mesh_pipeline = Self::mesh_pipeline(device, &layout, color_format, sample_count);
        let line_pipeline = Self::line_pipeline(device, &layout, color_format, sample_count);
        let empty = |label: &str, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 16,
                usage,
                mapped_at_creation: false,
            })
        };
        let instances = GrowBuffer::new(device, "scene instances", wgpu::BufferUsages::VERTEX);
        let lines = GrowBuffer::new(device, "scene lines", wgpu::BufferUsages::VERTEX);
        Self {
            color_format,
            sample_count,
            globals_buffer,
            globals_bind_group,
            mesh_pipeline,
            line_pipeline,
            mesh_shapes: Vec::new(),
            mesh_ranges: Vec::new(),
            ground_range: MeshRange {
                base_vertex: 0,
                first_index: 0,
                index_count: 0,
            },
            mesh_vertices: empty("scene mesh vertices", wgpu::BufferUsages::VERTEX),
            mesh_indices: empty("scene mesh indices", wgpu::BufferUsages::INDEX),
            instances,
            lines,
            draws: Vec::new(),
            ground_instance: 0,
            line_vertex_count: 0,
            targets: Self::targets(device, color_format, sample_count, size_px),
        }
    }

    /// Colour format of the target this renderer draws into.
    pub fn color_format(&self) -> wgpu::TextureFormat {
        self.color_format
    }

    /// MSAA sample count in use.
    pub fn sample_count(&self) -> u32 {
        self.sample_count
    }

    /// Draw calls the last `update` prepared (instanced solids + ground + lines).
    pub fn draw_call_count(&self) -> usize {
        self.draws.len() + 1 + usize::from(self.line_vertex_count > 0)
    }

    fn mesh_pipeline(
        device: &wgpu::Device,
        layout: &wgpu::PipelineLayout,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> wgpu::RenderPipeline {
        let shader = device.create_shader_module(wgpu::include_wgsl!("../../shaders/mesh.wgsl"));
        let vertex_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let instance_attributes = wgpu::vertex_attr_array![
            2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4
        ];
        let buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &vertex_attributes,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<InstanceRaw>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &instance_attributes,
            }),
        ];
        let primitive = wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        };
        let target = PipelineTarget {
            layout,
            format,
            sample_count,
        };
        Self::scene_pipeline(
            device,
            "scene mesh pipeline",
            &shader,
            &buffers,
            primitive,
            target,
        )
    }

    fn line_pipeline(
        device: &wgpu::Device,
        layout: &wgpu::PipelineLayout,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> wgpu::RenderPipeline {
        let shader = device.create_shader_module(wgpu::include_wgsl!("../../shaders/line.wgsl"));
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
        let buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<LineVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attributes,
        })];
        let primitive = wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::LineList,
            ..Default::default()
        };
        let target = PipelineTarget {
            layout,
            format,
            sample_count,
        };
        Self::scene_pipeline(
            device,
            "scene line pipeline",
            &shader,
            &buffers,
            primitive,
            target,
        )
    }

    /// A pipeline of the scene pass: `vs_main` / `fs_main` of `shader`, depth-tested and
    /// written, drawn into `target`'s format at its MSAA count.
    fn scene_pipeline(
        device: &wgpu::Device,
        label: &str,
        shader: &wgpu::ShaderModule,
        buffers: &[Option<wgpu::VertexBufferLayout>],
        primitive: wgpu::PrimitiveState,
        target: PipelineTarget,
    ) -> wgpu::RenderPipeline {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(target.layout),
            vertex: wgpu::VertexState {
                module: shader,
                entry_point: Some("vs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                buffers,
            },
            primitive,
            depth_stencil: Some(Self::depth_state(true)),
            multisample: wgpu::MultisampleState {
                count: target.sample_count,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: shader,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                targets: &[Some(target.format.into())],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    fn depth_state(write: bool) -> wgpu::DepthStencilState {
        wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(write),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        }
    }

    fn targets(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        sample_count: u32,
        size_px: (u32, u32),
    ) -> Targets {
        let size = wgpu::Extent3d {
            width: size_px.0.max(1),
            height: size_px.1.max(1),
            depth_or_array_layers: 1,
        };
        let texture = |label: &str, format| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size,
                    mip_level_count: 1,
                    sample_count,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                    view_formats: &[],
                })
                .create_view(&wgpu::TextureViewDescriptor::default())
        };
        Targets {
            size_px,
            msaa_color: (sample_count > 1).then(|| texture("scene msaa colour", format)),
            depth: texture("scene depth", DEPTH_FORMAT),
        }
    }

    /// Rebuilds the size-dependent targets.
    pub fn resize(&mut self, device: &wgpu::Device, size_px: (u32, u32)) {
        if size_px != self.targets.size_px {
            self.targets = Self::targets(device, self.color_format, self.sample_count, size_px);
        }
    }

    /// Uploads the meshes (when the prototypes changed), this frame's instances,
    /// lines, ground and camera.
    pub fn update(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &RenderScene,
        camera: &OrbitCamera,
        style: InstanceStyle<'_>,
    ) {
        let kinds: Vec<ShapeKind> = scene.shapes.iter().map(|s| s.kind).collect();
        if kinds != self.mesh_shapes {
            self.upload_meshes(device, kinds);
        }
        self.upload_instances(device, queue, scene, style);
        self.upload_lines(device, queue, scene);
        let (w, h) = self.targets.size_px;
        let eye = camera.eye_m();
        let srgb = self.color_format.is_srgb();
        let globals = Globals {
            clip_from_world: camera
                .clip_from_world(w.max(1) as f32 / h.max(1) as f32)
                .to_cols_array_2d(),
            eye_m: eye.extend(1.0).to_array(),
            to_light: Vec3::new(0.45, -0.35, 0.82)
                .normalize()
                .extend(0.0)
                .to_array(),
            params: [
                if srgb { 1.0 } else { 0.0 },
                camera.distance_m * 4.0 + 60.0,
                0.0,
                0.0,
            ],
        };
        queue.write_buffer(&self.globals_buffer, 0, bytemuck::bytes_of(&globals));
    }

    fn upload_meshes(&mut self, device: &wgpu::Device, kinds: Vec<ShapeKind>) {
        let mut vertices: Vec<Vertex> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut append = |mesh: Mesh| {
            let range = MeshRange {
                base_vertex: vertices.len() as i32,
                first_index: indices.len() as u32,
                index_count: mesh.indices.len() as u32,
            };
            vertices.extend(mesh.vertices);
            indices.extend(mesh.indices);
            range
        };
        self.mesh_ranges = kinds.iter().map(|k| append(Mesh::of(k))).collect();
        // The ground: a unit square in z = 0, scaled per frame by its instance.
        self.ground_range = append(Mesh {
            vertices: [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
                .map(|[x, y]| Vertex {
                    position_m: [x, y, 0.0],
                    normal: [0.0, 0.0, 1.0],
                })
                .to_vec(),
            indices: vec![0, 1, 2, 0, 2, 3],
        });
        self.mesh_vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene mesh vertices"),
            contents: bytemuck::cast_slice(&vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        self.mesh_indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene mesh indices"),
            contents: bytemuck::cast_slice(&indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        self.mesh_shapes = kinds;
    }

    /// Ground rectangle `(centre, half size)` in the xy plane, m.
    fn ground_rect(scene: &RenderScene) -> (glam::Vec2, glam::Vec2) {
        let (lo, hi) = scene
            .instance_bounds_m()
            .unwrap_or((Vec3::splat(-1.0), Vec3::splat(1.0)));
        let margin = scene.ground_extent_m.max(1.0);
        let centre = (lo.truncate() + hi.truncate()) / 2.0;
        let half = (hi.truncate() - lo.truncate()) / 2.0 + glam::Vec2::splat(margin);
        (centre, half)
    }

    fn upload_instances(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &RenderScene,
        style: InstanceStyle<'_>,
    ) {
        let n_shapes = self.mesh_ranges.len();
        let mut counts = vec![0u32; n_shapes];
        for inst in &scene.instances {
            if let Some(c) = counts.get_mut(inst.shape) {
                *c += 1;
            }
        }
        let mut starts = Vec::with_capacity(n_shapes);
        let mut total = 0u32;
        for &c in &counts {
            starts.push(total);
            total += c;
        }
        let zero = InstanceRaw {
            world_from_shape: [[0.0; 4]; 4],
            rgba: [0.0; 4],
        };
        let mut raw = vec![zero; total as usize + 1];
        let mut next = starts.clone();
        for inst in &scene.instances {
            let (Some(shape), Some(slot)) =
                (scene.shapes.get(inst.shape), next.get_mut(inst.shape))
            else {
                continue;
            };
            raw[*slot as usize] = InstanceRaw {
                world_from_shape: inst.world_from_shape.to_cols_array_2d(),
                rgba: style(inst, inst.tint.unwrap_or(shape.rgba)),
            };
            *slot += 1;
        }
        let (centre, half) = Self::ground_rect(scene);
        raw[total as usize] = InstanceRaw {
            world_from_shape: (Mat4::from_translation(centre.extend(0.0))
                * Mat4::from_scale(half.extend(1.0)))
            .to_cols_array_2d(),
            rgba: GROUND_RGBA,
        };
        self.ground_instance = total;
        self.draws = (0..n_shapes)
            .filter(|&s| counts[s] > 0)
            .map(|s| Draw {
                mesh: self.mesh_ranges[s],
                instances: starts[s]..starts[s] + counts[s],
            })
            .collect();
        self.instances
            .write(device, queue, bytemuck::cast_slice(&raw));
    }

    /// A round grid spacing giving at most ~120 lines along the longer side.
    fn grid_step_m(half: glam::Vec2) -> f32 {
        let longest = 2.0 * half.max_element();
        [1.0, 1.5, 3.0, 7.5, 15.0, 30.0, 75.0, 150.0]
            .into_iter()
            .find(|&s| longest / s <= 120.0)
            .unwrap_or(300.0)
    }

    fn upload_lines(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &RenderScene) {
        let mut verts = Vec::new();
        let (centre, half) = Self::ground_rect(scene);
        let step = Self::grid_step_m(half);
        let (lo, hi) = (centre - half, centre + half);
        let vertex = |x: f32, y: f32, z: f32, rgba| LineVertex {
            position_m: [x, y, z],
            rgba,
        };
        let mut x = (lo.x / step).ceil() * step;
        while x <= hi.x {
            verts.push(vertex(x, lo.y, GRID_LIFT_M, GRID_RGBA));
            verts.push(vertex(x, hi.y, GRID_LIFT_M, GRID_RGBA));
            x += step;
        }
        let mut y = (lo.y / step).ceil() * step;
        while y <= hi.y {
            verts.push(vertex(lo.x, y, GRID_LIFT_M, GRID_RGBA));
            verts.push(vertex(hi.x, y, GRID_LIFT_M, GRID_RGBA));
            y += step;
        }
        for line in &scene.lines {
            for pair in line.points_m.windows(2) {
                verts.push(vertex(pair[0][0], pair[0][1], pair[0][2], line.rgba));
                verts.push(vertex(pair[1][0], pair[1][1], pair[1][2], line.rgba));
            }
        }
        self.line_vertex_count = verts.len() as u32;
        self.lines
            .write(device, queue, bytemuck::cast_slice(&verts));
    }

    /// Records the scene pass into `encoder`, drawing into `target` (a view of a
    /// `color_format` texture of the size last given to `init`/`resize`).
    pub fn render(&self, encoder: &mut wgpu::CommandEncoder, target: &wgpu::TextureView) {
        let srgb = self.color_format.is_srgb();
        let clear = CLEAR_RGB.map(|c| f64::from(if srgb { srgb_to_linear(c) } else { c }));
        // With MSAA only the resolved picture is kept: the samples need not be stored.
        let (view, resolve_target, store) = match &self.targets.msaa_color {
            Some(msaa) => (msaa, Some(target), wgpu::StoreOp::Discard),
            None => (target, None, wgpu::StoreOp::Store),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: clear[0],
                        g: clear[1],
                        b: clear[2],
                        a: 1.0,
                    }),
                    store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.targets.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.globals_bind_group, &[]);
        pass.set_pipeline(&self.mesh_pipeline);
        pass.set_vertex_buffer(0, self.mesh_vertices.slice(..));
        pass.set_vertex_buffer(1, self.instances.buffer.slice(..));
        pass.set_index_buffer(self.mesh_indices.slice(..), wgpu::IndexFormat::Uint32);
        let g = self.ground_range;
        pass.draw_indexed(
            g.first_index..g.first_index + g.index_count,
            g.base_vertex,
            self.ground_instance..self.ground_instance + 1,
        );
        for d in &self.draws {
            let m = d.mesh;
            pass.draw_indexed(
                m.first_index..m.first_index + m.index_count,
                m.base_vertex,
                d.instances.clone(),
            );
        }
        if self.line_vertex_count > 0 {
            pass.set_pipeline(&self.line_pipeline);
            pass.set_vertex_buffer(0, self.lines.buffer.slice(..));
            pass.draw(0..self.line_vertex_count, 0..1);
        }
    }
}
