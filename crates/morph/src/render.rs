//! Offscreen rendering of a (deformed) face: lit, depth-tested, MSAA 4×, read back as an image.

use crate::blend::{BlendedMesh, GpuVertex};
use crate::control::GpuControl;
use crate::cpu::CpuBlender;
use crate::error::{Error, Result};
use crate::face::{Bounds, Face};
use crate::gpu::{Context, GpuBlender};
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};
use image::RgbaImage;
use wgpu::util::DeviceExt;

/// WGSL source of the renderer.
pub const RENDER_WGSL: &str = include_str!("render.wgsl");

const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// WebGPU guarantees 4× MSAA for these formats, so every adapter (lavapipe included) has it.
pub const SAMPLES: u32 = 4;
const MAX_MATERIALS: usize = 64;

/// A perspective camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub eye: [f32; 3],
    pub target: [f32; 3],
    pub up: [f32; 3],
    pub fov_y_degrees: f32,
    pub near: f32,
    pub far: f32,
}

impl Camera {
    /// Front view (looking down −Z, +Y up, the glTF convention for faces) framing `bounds`;
    /// `zoom` > 1 moves closer.
    pub fn front(bounds: &Bounds, zoom: f32) -> Self {
        Self::front_at(bounds, bounds.center(), zoom)
    }

    /// Front view of `bounds` centred on `focus` (e.g. the mouth) with `zoom`.
    pub fn front_at(bounds: &Bounds, focus: [f32; 3], zoom: f32) -> Self {
        let fov: f32 = 30.0;
        let s = bounds.size();
        let half = 0.5 * s[0].max(s[1]).max(1e-6) * 1.1;
        let zoom = if zoom.is_finite() && zoom > 0.0 {
            zoom
        } else {
            1.0
        };
        // Distance from the front of the bounds, so zooming in gets close to the surface
        // rather than to the middle of the head.
        let dist = half / (fov.to_radians() * 0.5).tan() / zoom;
        let eye = [focus[0], focus[1], bounds.max[2] + dist];
        let depth = dist + 2.0 * s[2].max(half);
        Self {
            eye,
            target: focus,
            up: [0.0, 1.0, 0.0],
            fov_y_degrees: fov,
            near: (depth * 1e-3).max(1e-5),
            far: depth * 4.0,
        }
    }

    fn view_proj(&self, aspect: f32) -> Mat4 {
        let view = Mat4::look_at_rh(
            Vec3::from(self.eye),
            Vec3::from(self.target),
            Vec3::from(self.up),
        );
        let proj =
            Mat4::perspective_rh(self.fov_y_degrees.to_radians(), aspect, self.near, self.far);
        proj * view
    }
}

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

/// Vertex and index buffers for drawing a CPU blend (the GPU blender has its own).
pub struct MeshBuffers {
    pub vertices: wgpu::Buffer,
    pub indices: wgpu::Buffer,
}

impl MeshBuffers {
    pub fn new(device: &wgpu::Device, face: &Face) -> Self {
        let verts: Vec<GpuVertex> = face
            .base_positions()
            .into_iter()
            .zip(face.base_normals())
            .map(|(p, n)| GpuVertex::new(p, n))
            .collect();
        let indices: Vec<u32> = face
            .primitives
            .iter()
            .flat_map(|p| p.indices.iter().copied())
            .chain(std::iter::once(0))
            .collect();
        Self {
            vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("kuchipaku cpu vertices"),
                contents: bytemuck::cast_slice(&verts),
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            }),
            indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("kuchipaku cpu indices"),
                contents: bytemuck::cast_slice(&indices),
                usage: wgpu::BufferUsages::INDEX,
            }),
        }
    }

    /// Uploads a blend result (it must come from the same face).
    pub fn upload(&self, queue: &wgpu::Queue, mesh: &BlendedMesh) -> Result<()> {
        let v = mesh.to_gpu_vertices();
        if (v.len() * std::mem::size_of::<GpuVertex>()) as u64 != self.vertices.size() {
            return Err(Error::Input(format!(
                "blended mesh has {} vertices, the buffers were made for {}",
                v.len(),
                self.vertices.size() / 32
            )));
        }
        queue.write_buffer(&self.vertices, 0, bytemuck::cast_slice(&v));
        Ok(())
    }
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

/// An offscreen renderer of a fixed size.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    width: u32,
    height: u32,
    pipeline: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    msaa: wgpu::TextureView,
    depth: wgpu::TextureView,
    resolve: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
    /// Background colour (linear RGB).
    pub background: [f64; 4],
}

impl Renderer {
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        width: u32,
        height: u32,
    ) -> Result<Self> {
        let max = device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(Error::Input(format!(
                "render size {width}×{height} is not within 1..={max}"
            )));
        }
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
                targets: &[Some(COLOR_FORMAT.into())],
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
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label, samples, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let msaa = texture("kuchipaku msaa", SAMPLES, COLOR_FORMAT, attach)
            .create_view(&Default::default());
        let depth = texture("kuchipaku depth", SAMPLES, DEPTH_FORMAT, attach)
            .create_view(&Default::default());
        let resolve = texture(
            "kuchipaku resolve",
            1,
            COLOR_FORMAT,
            attach | wgpu::TextureUsages::COPY_SRC,
        );
        let resolve_view = resolve.create_view(&Default::default());
        let padded_row = (width * 4).div_ceil(256) * 256;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("kuchipaku image readback"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Self {
            device: device.clone(),
            queue: queue.clone(),
            width,
            height,
            pipeline,
            globals,
            bind_group,
            msaa,
            depth,
            resolve,
            resolve_view,
            readback,
            padded_row,
            background: [0.12, 0.13, 0.16, 1.0],
        })
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Draws `draws` from the given buffers ([`GpuVertex`] layout, u32 indices) and reads the
    /// image back.
    pub fn render(
        &mut self,
        vertices: &wgpu::Buffer,
        indices: &wgpu::Buffer,
        draws: &DrawList,
        camera: &Camera,
    ) -> Result<RgbaImage> {
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("kuchipaku render"),
            });
        self.encode(&mut enc, vertices, indices, draws, camera);
        self.queue.submit([enc.finish()]);
        self.read_image()
    }

    /// Renders the current output of a GPU blender.
    pub fn render_blender(&mut self, blender: &GpuBlender, camera: &Camera) -> Result<RgbaImage> {
        let draws = DrawList::from_face(blender.face());
        self.render(
            blender.vertex_buffer(),
            blender.index_buffer(),
            &draws,
            camera,
        )
    }

    fn encode(
        &self,
        enc: &mut wgpu::CommandEncoder,
        vertices: &wgpu::Buffer,
        indices: &wgpu::Buffer,
        draws: &DrawList,
        camera: &Camera,
    ) {
        let model = Mat4::from_cols_array(&draws.model);
        let mut colors = [[1.0f32; 4]; MAX_MATERIALS];
        for (c, d) in colors.iter_mut().zip(&draws.draws) {
            *c = d.color;
        }
        let key = Vec3::new(0.45, -0.35, -0.8).normalize();
        let fill = Vec3::new(-0.6, 0.1, -0.5).normalize();
        let g = Globals {
            view_proj: camera
                .view_proj(self.width as f32 / self.height as f32)
                .to_cols_array(),
            model: model.to_cols_array(),
            normal_matrix: model.inverse().transpose().to_cols_array(),
            key_dir: key.extend(0.0).to_array(),
            key_color: [0.85, 0.82, 0.78, 0.0],
            fill_dir: fill.extend(0.0).to_array(),
            fill_color: [0.3, 0.33, 0.4, 0.0],
            ambient: [0.18, 0.18, 0.2, 0.0],
            eye: [camera.eye[0], camera.eye[1], camera.eye[2], 1.0],
            colors,
        };
        self.queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&g));
        {
            let [r, gg, b, a] = self.background;
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("kuchipaku face"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.msaa,
                    depth_slice: None,
                    resolve_target: Some(&self.resolve_view),
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r, g: gg, b, a }),
                        store: wgpu::StoreOp::Discard,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth,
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
            pass.set_vertex_buffer(0, vertices.slice(..));
            pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
            for (i, d) in draws.draws.iter().enumerate() {
                if d.index_count == 0 {
                    continue;
                }
                let inst = i.min(MAX_MATERIALS - 1) as u32;
                pass.draw_indexed(
                    d.first_index..d.first_index + d.index_count,
                    d.base_vertex,
                    inst..inst + 1,
                );
            }
        }
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.resolve,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
    }

    fn read_image(&self) -> Result<RgbaImage> {
        let slice = self.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        crate::gpu::wait(&self.device)?;
        rx.recv()
            .map_err(|_| Error::Gpu("readback callback never ran".into()))?
            .map_err(|e| Error::Gpu(format!("map: {e}")))?;
        let mut pixels = Vec::with_capacity((self.width * self.height * 4) as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("map: {e:?}")))?;
            for row in data
                .chunks(self.padded_row as usize)
                .take(self.height as usize)
            {
                pixels.extend_from_slice(&row[..(self.width * 4) as usize]);
            }
        }
        self.readback.unmap();
        RgbaImage::from_raw(self.width, self.height, pixels)
            .ok_or_else(|| Error::Gpu("image size mismatch".into()))
    }
}

/// Options of [`render_frames`].
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    /// Blend with the CPU twin instead of the GPU compute shader (the render is on the GPU).
    pub use_cpu: bool,
    /// Zoom of the default front camera (1 frames the whole face).
    pub zoom: f32,
    /// A camera to use instead of the default front view.
    pub camera: Option<Camera>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            width: 512,
            height: 512,
            use_cpu: false,
            zoom: 1.0,
            camera: None,
        }
    }
}

/// Renders one image per weight vector, blending on the GPU (or with the CPU twin when
/// `opts.use_cpu`), with a front camera framing the face. Opens its own headless device.
pub fn render_frames(
    face: &Face,
    weights_per_frame: &[Vec<f32>],
    opts: &RenderOptions,
) -> Result<Vec<RgbaImage>> {
    let ctx = Context::headless()?;
    render_frames_with(&ctx, face, weights_per_frame, opts)
}

/// [`render_frames`] on a given device.
pub fn render_frames_with(
    ctx: &Context,
    face: &Face,
    weights_per_frame: &[Vec<f32>],
    opts: &RenderOptions,
) -> Result<Vec<RgbaImage>> {
    render_frames_controlled(ctx, face, weights_per_frame, None, opts)
}

// Lives in `control` so that export has it without the GPU.
pub use crate::control::ControlFrames;

/// [`render_frames_with`] with the control points moved by their offsets each frame (GPU
/// kernel, or [`ControlRig::apply`](crate::ControlRig::apply) on the CPU path).
pub fn render_frames_controlled(
    ctx: &Context,
    face: &Face,
    weights_per_frame: &[Vec<f32>],
    control: Option<ControlFrames<'_>>,
    opts: &RenderOptions,
) -> Result<Vec<RgbaImage>> {
    for w in weights_per_frame {
        face.check_weights(w)?;
    }
    if let Some(c) = control
        && c.offsets.len() != weights_per_frame.len()
    {
        return Err(Error::Input(format!(
            "{} frames of control offsets for {} frames",
            c.offsets.len(),
            weights_per_frame.len()
        )));
    }
    let camera = opts
        .camera
        .unwrap_or_else(|| Camera::front(&face.bounds, opts.zoom));
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue, opts.width, opts.height)?;
    let draws = DrawList::from_face(face);
    let mut out = Vec::with_capacity(weights_per_frame.len());
    let moved = |f: usize| control.map(|c| (c.rig, &c.offsets[f]));
    if opts.use_cpu {
        let mut cpu = CpuBlender::new(face);
        let buffers = MeshBuffers::new(&ctx.device, face);
        for (f, w) in weights_per_frame.iter().enumerate() {
            let mesh = cpu.blend(w)?;
            match moved(f) {
                Some((rig, o)) if o.iter().flatten().any(|v| *v != 0.0) => {
                    let mut m = mesh.clone();
                    rig.apply(&mut m, o)?;
                    buffers.upload(&ctx.queue, &m)?;
                }
                _ => buffers.upload(&ctx.queue, mesh)?,
            }
            out.push(renderer.render(&buffers.vertices, &buffers.indices, &draws, &camera)?);
        }
    } else {
        let mut gpu = GpuBlender::new(&ctx.device, &ctx.queue, face)?;
        let mut kernel = match control {
            Some(c) => Some(GpuControl::new(&ctx.device, &ctx.queue, c.rig, &gpu)?),
            None => None,
        };
        for (f, w) in weights_per_frame.iter().enumerate() {
            match (kernel.as_mut(), moved(f)) {
                (Some(k), Some((_, o))) => k.blend(&mut gpu, w, o)?,
                _ => gpu.blend(w)?,
            }
            out.push(renderer.render(gpu.vertex_buffer(), gpu.index_buffer(), &draws, &camera)?);
        }
    }
    Ok(out)
}

/// Lays images out in a grid (`columns` wide) on the renderer's background.
pub fn contact_sheet(images: &[RgbaImage], columns: u32) -> RgbaImage {
    let columns = columns.max(1);
    let (w, h) = images.first().map_or((1, 1), |i| i.dimensions());
    let rows = (images.len() as u32).div_ceil(columns).max(1);
    let mut sheet = RgbaImage::from_pixel(
        w * columns.min(images.len().max(1) as u32),
        h * rows,
        image::Rgba([0, 0, 0, 255]),
    );
    for (i, img) in images.iter().enumerate() {
        let (x, y) = ((i as u32 % columns) * w, (i as u32 / columns) * h);
        image::imageops::overlay(&mut sheet, img, i64::from(x), i64::from(y));
    }
    sheet
}
