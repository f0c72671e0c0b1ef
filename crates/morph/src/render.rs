//! The face renderer: one lit pass (two lights that follow the camera, ambient, a touch of
//! specular; depth-tested, MSAA 4×) drawing deformed vertices into a caller's texture from a
//! caller's command encoder — a game's frame, the viewer's egui texture — or offscreen into an
//! image ([`Offscreen`], the CLI and the viewer's PNG export).
//!
//! ```no_run
//! # fn frame(device: &wgpu::Device, queue: &wgpu::Queue, texture: &wgpu::Texture,
//! #          face: &kuchipaku_morph::Face, weights: &[f32]) -> kuchipaku_morph::Result<()> {
//! use kuchipaku_morph::{Camera, GpuBlender, Renderer};
//! let mut blender = GpuBlender::new(device, queue, face)?;
//! let mut renderer = Renderer::new(device, queue, texture.format());
//! let camera = Camera::front(&face.bounds, 1.0);
//! let mut encoder = device.create_command_encoder(&Default::default());
//! blender.encode(&mut encoder, weights)?;
//! renderer.encode(&mut encoder, texture, blender.geometry(), &camera)?;
//! queue.submit([encoder.finish()]);
//! # Ok(()) }
//! ```

mod camera;
mod offscreen;
mod pose;

pub use camera::Camera;
pub use offscreen::{
    ControlFrames, FrameRenderer, Offscreen, RenderOptions, contact_sheet, render_frames,
    render_frames_controlled, render_frames_with,
};
pub use pose::GpuPose;

use crate::blend::{BlendedMesh, GpuVertex};
use crate::error::{Error, Result};
use crate::face::Face;
use crate::gpu::GpuBlender;
use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4, Vec3};
use wgpu::util::DeviceExt;

/// WGSL source of the renderer.
pub const RENDER_WGSL: &str = include_str!("render.wgsl");

const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// WebGPU guarantees 4× MSAA for these formats, so every adapter (lavapipe included) has it.
pub const SAMPLES: u32 = 4;
const MAX_MATERIALS: usize = 64;
/// The default background (linear RGB): a blue-grey the skin reads well against.
pub const BACKGROUND: [f64; 4] = [0.12, 0.13, 0.16, 1.0];

/// Lights in view space (x right, y up, z towards the viewer): they turn with the camera, so an
/// orbiting view stays lit. Seen from [`Camera::front`] view space is world space.
const KEY_DIR: [f32; 3] = [0.45, -0.35, -0.8];
const KEY_COLOR: [f32; 4] = [0.85, 0.82, 0.78, 0.0];
const FILL_DIR: [f32; 3] = [-0.6, 0.1, -0.5];
const FILL_COLOR: [f32; 4] = [0.3, 0.33, 0.4, 0.0];
const AMBIENT: [f32; 4] = [0.18, 0.18, 0.2, 0.0];

/// What to draw: one indexed draw per primitive, its base colour, and the model transform.
#[derive(Debug, Clone)]
pub struct DrawList {
    pub draws: Vec<Draw>,
    pub model: [f32; 16],
}

#[derive(Debug, Clone, Copy)]
pub struct Draw {
    pub first_index: u32,
    pub index_count: u32,
    pub base_vertex: i32,
    /// glTF base colour factor (linear RGB).
    pub color: [f32; 4],
}

impl DrawList {
    /// The draws for a face whose vertices and indices are laid out as [`GpuBlender`] does.
    pub fn from_face(face: &Face) -> Self {
        let mut first_index = 0u32;
        let draws = face
            .primitives
            .iter()
            .map(|p| {
                let d = Draw {
                    first_index,
                    index_count: p.indices.len() as u32,
                    base_vertex: p.first_vertex as i32,
                    color: p.base_color,
                };
                first_index += p.indices.len() as u32;
                d
            })
            .collect();
        Self {
            draws,
            model: face.transform,
        }
    }
}

/// Buffers the lit pass draws: [`GpuVertex`] vertices, u32 indices and the draws over them
/// ([`GpuBlender::geometry`], [`MeshBuffers::geometry`], or a game's own).
#[derive(Clone, Copy)]
pub struct Geometry<'a> {
    pub vertices: &'a wgpu::Buffer,
    pub indices: &'a wgpu::Buffer,
    pub draws: &'a DrawList,
}

/// Vertex and index buffers for drawing a CPU blend (the GPU blender has its own).
pub struct MeshBuffers {
    pub vertices: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    pub draws: DrawList,
}

impl MeshBuffers {
    pub fn new(device: &wgpu::Device, face: &Face) -> Self {
        let verts: Vec<GpuVertex> = face
            .base_positions()
            .into_iter()
            .zip(face.base_normals())
            .map(|(p, n)| GpuVertex::new(p, n))
            .collect();
        Self {
            vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("kuchipaku cpu vertices"),
                contents: bytemuck::cast_slice(&verts),
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            }),
            indices: index_buffer(device, face, wgpu::BufferUsages::INDEX),
            draws: DrawList::from_face(face),
        }
    }

    /// Uploads a blend result (it must come from the same face).
    pub fn upload(&self, queue: &wgpu::Queue, mesh: &BlendedMesh) -> Result<()> {
        let v = mesh.to_gpu_vertices();
        let stride = std::mem::size_of::<GpuVertex>();
        if (v.len() * stride) as u64 != self.vertices.size() {
            return Err(Error::CountMismatch {
                what: "blended vertices",
                got: v.len(),
                per: "vertices the buffers were made for",
                expected: (self.vertices.size() / stride as u64) as usize,
            });
        }
        queue.write_buffer(&self.vertices, 0, bytemuck::cast_slice(&v));
        Ok(())
    }

    pub fn geometry(&self) -> Geometry<'_> {
        Geometry {
            vertices: &self.vertices,
            indices: &self.indices,
            draws: &self.draws,
        }
    }
}

/// All primitives' indices, concatenated (local to each primitive, see [`DrawList`]).
pub(crate) fn index_buffer(
    device: &wgpu::Device,
    face: &Face,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    let indices: Vec<u32> = face
        .primitives
        .iter()
        .flat_map(|p| p.indices.iter().copied())
        // wgpu rejects an empty buffer; a face without triangles still gets one.
        .chain(std::iter::once(0))
        .collect();
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("kuchipaku indices"),
        contents: bytemuck::cast_slice(&indices),
        usage,
    })
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Globals {
    view_proj: [f32; 16],
    model: [f32; 16],
    normal_matrix: [f32; 16],
    key_dir: [f32; 4],
    key_color: [f32; 4],
    fill_dir: [f32; 4],
    fill_color: [f32; 4],
    ambient: [f32; 4],
    eye: [f32; 4],
    colors: [[f32; 4]; MAX_MATERIALS],
}

impl Globals {
    fn new(draws: &DrawList, camera: &Camera, aspect: f32) -> Self {
        let model = Mat4::from_cols_array(&draws.model);
        let mut colors = [[1.0f32; 4]; MAX_MATERIALS];
        for (c, d) in colors.iter_mut().zip(&draws.draws) {
            *c = d.color;
        }
        // The view's rotation is orthonormal: its transpose takes view-space directions to
        // world space (exactly, for the front view, whose rotation is the identity).
        let to_world_rotation = Mat3::from_mat4(camera.view()).transpose();
        let to_world = |d: [f32; 3]| {
            (to_world_rotation * Vec3::from(d))
                .normalize()
                .extend(0.0)
                .to_array()
        };
        Self {
            view_proj: camera.view_proj(aspect).to_cols_array(),
            model: model.to_cols_array(),
            // Normals follow the inverse transpose, so non-uniform scale keeps them normal.
            normal_matrix: model.inverse().transpose().to_cols_array(),
            key_dir: to_world(KEY_DIR),
            key_color: KEY_COLOR,
            fill_dir: to_world(FILL_DIR),
            fill_color: FILL_COLOR,
            ambient: AMBIENT,
            eye: [camera.eye[0], camera.eye[1], camera.eye[2], 1.0],
            colors,
        }
    }
}

/// Multisampled colour and depth the pass draws into before resolving into the caller's texture.
struct Attachments {
    size: [u32; 2],
    msaa: wgpu::TextureView,
    depth: wgpu::TextureView,
}

/// The lit pass, for one colour format. It owns its multisampled colour and depth buffers
/// (resized to follow the target) and resolves into the caller's single-sample texture.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    format: wgpu::TextureFormat,
    pipeline: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    attachments: Option<Attachments>,
    /// Background the target is cleared to (linear RGB).
    pub background: [f64; 4],
}

impl Renderer {
    /// A renderer drawing into textures of `format`. The shader writes linear colour: give an
    /// sRGB format (or an sRGB view format, see [`Renderer::encode`]) for correct output.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("kuchipaku render.wgsl"),
            source: wgpu::ShaderSource::Wgsl(RENDER_WGSL.into()),
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("kuchipaku face"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(GpuBlender::vertex_layout())],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                // Faces from scans and games are not reliably wound: draw both sides.
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: SAMPLES,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("kuchipaku render globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("kuchipaku render"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        Self {
            device: device.clone(),
            queue: queue.clone(),
            format,
            pipeline,
            globals,
            bind_group,
            attachments: None,
            background: BACKGROUND,
        }
    }

    /// The colour format this renderer draws.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Records the pass into `encoder`: clears `target` to the background and draws `geometry`
    /// seen by `camera`. `target` is a single-sample 2D texture with `RENDER_ATTACHMENT` usage,
    /// of [`Renderer::format`] or the same format with or without the sRGB suffix (then it must
    /// list this renderer's format in its `view_formats`). One call per submission: the camera
    /// goes into a uniform written when the queue next submits.
    pub fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::Texture,
        geometry: Geometry<'_>,
        camera: &Camera,
    ) -> Result<()> {
        if target.format().remove_srgb_suffix() != self.format.remove_srgb_suffix()
            || target.sample_count() != 1
            || target.dimension() != wgpu::TextureDimension::D2
            || !target
                .usage()
                .contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
        {
            return Err(Error::RenderTarget {
                found: format!(
                    "{:?} ×{} {:?} {:?}",
                    target.format(),
                    target.sample_count(),
                    target.dimension(),
                    target.usage()
                ),
                want: format!("{:?}", self.format),
            });
        }
        let size = [target.width(), target.height()];
        let view = target.create_view(&wgpu::TextureViewDescriptor {
            format: Some(self.format),
            ..Default::default()
        });
        let aspect = size[0] as f32 / size[1].max(1) as f32;
        let globals = Globals::new(geometry.draws, camera, aspect);
        self.queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let att = match self.attachments.take() {
            Some(a) if a.size == size => a,
            _ => Attachments::new(&self.device, self.format, size),
        };
        let att = self.attachments.insert(att);
        let [r, g, b, a] = self.background;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("kuchipaku face"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &att.msaa,
                depth_slice: None,
                resolve_target: Some(&view),
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
                    store: wgpu::StoreOp::Discard,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &att.depth,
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
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.set_vertex_buffer(0, geometry.vertices.slice(..));
        pass.set_index_buffer(geometry.indices.slice(..), wgpu::IndexFormat::Uint32);
        for (i, d) in geometry.draws.draws.iter().enumerate() {
            if d.index_count == 0 {
                continue;
            }
            // The instance index picks the material colour.
            let inst = i.min(MAX_MATERIALS - 1) as u32;
            pass.draw_indexed(
                d.first_index..d.first_index + d.index_count,
                d.base_vertex,
                inst..inst + 1,
            );
        }
        Ok(())
    }
}

impl Attachments {
    fn new(device: &wgpu::Device, format: wgpu::TextureFormat, size: [u32; 2]) -> Self {
        let texture = |label, format| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d {
                        width: size[0],
                        height: size[1],
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: SAMPLES,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                    view_formats: &[],
                })
                .create_view(&Default::default())
        };
        Self {
            size,
            msaa: texture("kuchipaku msaa", format),
            depth: texture("kuchipaku depth", DEPTH_FORMAT),
        }
    }
}
