//! Draws the GPU-morphed face inside egui, on egui's own wgpu device.
//!
//! Each frame a paint callback records, into egui's command encoder, the morph crate's blend for
//! this frame's target weights ([`GpuBlender::encode`]) and a lit render of the result into an
//! offscreen colour + depth target (egui's pass has no depth buffer), then draws that image into
//! egui's pass. The same path runs in the eframe window and in the kittest harness, because the
//! GPU state lives in egui-wgpu's callback resources.

use crate::control_mode::ControlFrame;
use egui_wgpu::wgpu;
use glam::{Mat4, Vec3};
use kuchipaku_morph::{Face, GpuBlender, GpuControl, GpuVertex};
use std::sync::{Arc, Mutex};
use wgpu::util::DeviceExt;

const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const COLOR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const BACKGROUND: wgpu::Color = wgpu::Color {
    r: 0.09,
    g: 0.1,
    b: 0.12,
    a: 1.0,
};

/// Orbit camera around the face's bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Radians around the vertical axis (0 = looking at the face's front, +Z).
    pub yaw: f32,
    pub pitch: f32,
    /// Distance as a multiple of the distance that frames the face.
    pub zoom: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            yaw: 0.0,
            pitch: 0.05,
            zoom: 1.0,
        }
    }
}

impl Camera {
    /// View-projection framing `face` for an image of `aspect` = width / height.
    pub fn view_proj(&self, face: &Face, aspect: f32) -> Mat4 {
        let b = face.bounds;
        let center = Vec3::from(b.center());
        let radius = (b.extent() * 0.5).max(1e-4);
        let fov = 30f32.to_radians();
        // Frame the face's height mostly (a head seen from the front), a bit tighter than its
        // bounding sphere: the interesting part is the mouth.
        let dist = radius / (fov * 0.5).sin() * 0.8 * self.zoom.clamp(0.1, 10.0);
        let pitch = self.pitch.clamp(-1.4, 1.4);
        let dir = Vec3::new(
            pitch.cos() * self.yaw.sin(),
            pitch.sin(),
            pitch.cos() * self.yaw.cos(),
        );
        let eye = center + dir * dist;
        let view = Mat4::look_at_rh(eye, center, Vec3::Y);
        let proj = Mat4::perspective_rh(fov, aspect.max(0.01), dist * 0.05, dist + radius * 4.0);
        proj * view
    }
}

/// What the callback reports back to the UI (errors, what was drawn).
#[derive(Debug, Default)]
pub struct RenderStatus {
    pub error: Option<String>,
    pub frames: u64,
}

pub type SharedStatus = Arc<Mutex<RenderStatus>>;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    view_proj: [f32; 16],
    model: [f32; 16],
    light: [f32; 4],
}

struct Mesh {
    generation: u64,
    blender: GpuBlender,
    /// Per primitive: material bind group, index range, base vertex.
    draws: Vec<(wgpu::BindGroup, std::ops::Range<u32>, i32)>,
    /// The control kernel for the rig of this generation.
    control: Option<(u64, GpuControl)>,
    /// Weights and offsets the control kernel last wrote into the vertex buffer: while set,
    /// the buffer holds offsets the plain blend does not know about.
    controlled: Option<(Vec<f32>, Vec<[f32; 3]>)>,
}

struct Target {
    size: [u32; 2],
    texture: wgpu::Texture,
    color: wgpu::TextureView,
    depth: wgpu::TextureView,
    blit: wgpu::BindGroup,
}

/// The GPU state, stored in egui-wgpu's callback resources.
pub struct FaceGpu {
    pipeline: wgpu::RenderPipeline,
    blit_pipeline: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    globals_bg: wgpu::BindGroup,
    material_layout: wgpu::BindGroupLayout,
    blit_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    mesh: Option<Mesh>,
    target: Option<Target>,
}

/// Installs the face renderer into an egui-wgpu render state (eframe's, or a test harness's).
pub fn install(render_state: &egui_wgpu::RenderState) {
    let gpu = FaceGpu::new(&render_state.device, render_state.target_format);
    render_state.renderer.write().callback_resources.insert(gpu);
}

impl FaceGpu {
    fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("kuchipaku face"),
            source: wgpu::ShaderSource::Wgsl(include_str!("face.wgsl").into()),
        });
        let uniform_layout = |label| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries: &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                }],
            })
        };
        let globals_layout = uniform_layout("face globals");
        let material_layout = uniform_layout("face material");
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("face"),
            bind_group_layouts: &[Some(&globals_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("face"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<GpuVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4],
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                // Faces from scans and games are not reliably wound: draw both sides.
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(COLOR.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let blit_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("face blit"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let blit_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("face blit"),
            bind_group_layouts: &[Some(&blit_layout)],
            immediate_size: 0,
        });
        let blit_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("face blit"),
            layout: Some(&blit_pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_blit"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_blit"),
                compilation_options: Default::default(),
                targets: &[Some(target_format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("face globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("face globals"),
            layout: &globals_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("face blit"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Self {
            pipeline,
            blit_pipeline,
            globals,
            globals_bg,
            material_layout,
            blit_layout,
            sampler,
            mesh: None,
            target: None,
        }
    }

    /// Records the blend and the offscreen render of one frame into `encoder`.
    #[allow(clippy::too_many_arguments)]
    fn draw(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        face: &Face,
        weights: &[f32],
        camera: Camera,
        size: [u32; 2],
        control: Option<&ControlFrame>,
    ) -> Result<(), String> {
        self.ensure_target(device, size);
        let aspect = size[0] as f32 / size[1] as f32;
        let globals = Globals {
            view_proj: camera.view_proj(face, aspect).to_cols_array(),
            model: face.transform,
            light: [0.35, 0.45, 1.0, 0.0],
        };
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let (Some(mesh), Some(target)) = (self.mesh.as_mut(), self.target.as_ref()) else {
            return Err("no mesh".into());
        };
        // Zero offsets take the plain blend, which only re-resolves what moved; the control
        // kernel needs a full resolve every time it runs.
        match control.filter(|c| c.offsets.iter().flatten().any(|v| *v != 0.0)) {
            Some(c) => {
                if mesh
                    .control
                    .as_ref()
                    .is_none_or(|(g, _)| *g != c.generation)
                {
                    let k = GpuControl::new(device, queue, &c.rig, &mesh.blender)
                        .map_err(|e| e.to_string())?;
                    mesh.control = Some((c.generation, k));
                    mesh.controlled = None;
                }
                let same = mesh
                    .controlled
                    .as_ref()
                    .is_some_and(|(w, o)| w.as_slice() == weights && *o == c.offsets);
                if let Some((_, k)) = mesh.control.as_mut()
                    && !same
                {
                    // Submits on its own, ahead of egui's encoder, which draws the result.
                    k.blend(&mut mesh.blender, weights, &c.offsets)
                        .map_err(|e| e.to_string())?;
                    mesh.controlled = Some((weights.to_vec(), c.offsets.clone()));
                }
            }
            None => {
                if mesh.controlled.take().is_some() {
                    mesh.blender.invalidate();
                }
                mesh.blender
                    .encode(encoder, weights)
                    .map_err(|e| e.to_string())?;
            }
        }
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("face offscreen"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target.color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(BACKGROUND),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &target.depth,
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
        pass.set_bind_group(0, &self.globals_bg, &[]);
        pass.set_vertex_buffer(0, mesh.blender.vertex_buffer().slice(..));
        pass.set_index_buffer(
            mesh.blender.index_buffer().slice(..),
            wgpu::IndexFormat::Uint32,
        );
        for (bg, range, base) in &mesh.draws {
            pass.set_bind_group(1, bg, &[]);
            pass.draw_indexed(range.clone(), *base, 0..1);
        }
        Ok(())
    }

    fn ensure_mesh(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        face: &Face,
        generation: u64,
    ) -> Result<(), String> {
        if self
            .mesh
            .as_ref()
            .is_some_and(|m| m.generation == generation)
        {
            return Ok(());
        }
        self.mesh = None;
        let blender = GpuBlender::new(device, queue, face).map_err(|e| e.to_string())?;
        let mut first_index = 0u32;
        let draws = face
            .primitives
            .iter()
            .map(|p| {
                let color = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("face material"),
                    contents: bytemuck::cast_slice(&skin_tone(p.base_color)),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("face material"),
                    layout: &self.material_layout,
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: color.as_entire_binding(),
                    }],
                });
                let n = p.indices.len() as u32;
                let range = first_index..first_index + n;
                first_index += n;
                (bg, range, p.first_vertex as i32)
            })
            .collect();
        self.mesh = Some(Mesh {
            generation,
            blender,
            draws,
            control: None,
            controlled: None,
        });
        Ok(())
    }

    fn ensure_target(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        if self.target.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let tex = |format, usage: wgpu::TextureUsages| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some("face offscreen"),
                size: wgpu::Extent3d {
                    width: size[0],
                    height: size[1],
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let texture = tex(
            COLOR,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let color = texture.create_view(&Default::default());
        let depth =
            tex(DEPTH, wgpu::TextureUsages::RENDER_ATTACHMENT).create_view(&Default::default());
        let blit = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("face blit"),
            layout: &self.blit_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&color),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&self.sampler),
                },
            ],
        });
        self.target = Some(Target {
            size,
            texture,
            color,
            depth,
            blit,
        });
    }
}

/// Renders `face` with each row of `frames` (target weights) to RGBA8 images of `size`, on the
/// render state's device (export of PNG frames). Calls `sink` with each image in order.
pub fn render_frames(
    render_state: &egui_wgpu::RenderState,
    face: &Face,
    generation: u64,
    frames: impl Iterator<Item = (Vec<f32>, Option<ControlFrame>)>,
    camera: Camera,
    size: [u32; 2],
    mut sink: impl FnMut(usize, Vec<u8>) -> Result<(), String>,
) -> Result<usize, String> {
    let device = &render_state.device;
    let queue = &render_state.queue;
    // A renderer of its own, so the export never disturbs the one drawing the window.
    let mut gpu = FaceGpu::new(device, render_state.target_format);
    gpu.ensure_mesh(device, queue, face, generation)?;
    let row = size[0] * 4;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("face export"),
        size: u64::from(padded) * u64::from(size[1]),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut n = 0;
    for (weights, control) in frames {
        let mut enc = device.create_command_encoder(&Default::default());
        gpu.draw(
            device,
            queue,
            &mut enc,
            face,
            &weights,
            camera,
            size,
            control.as_ref(),
        )?;
        let Some(target) = gpu.target.as_ref() else {
            return Err("no render target".into());
        };
        enc.copy_texture_to_buffer(
            target.texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &staging,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(size[1]),
                },
            },
            wgpu::Extent3d {
                width: size[0],
                height: size[1],
                depth_or_array_layers: 1,
            },
        );
        queue.submit([enc.finish()]);
        let slice = staging.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| format!("poll: {e}"))?;
        rx.recv()
            .map_err(|_| "readback never finished".to_string())?
            .map_err(|e| format!("map: {e}"))?;
        let mut rgba = Vec::with_capacity((row * size[1]) as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| format!("map: {e:?}"))?;
            for y in 0..size[1] as usize {
                let start = y * padded as usize;
                rgba.extend_from_slice(&data[start..start + row as usize]);
            }
        }
        staging.unmap();
        sink(n, rgba)?;
        n += 1;
    }
    Ok(n)
}

/// glTF base colours of scanned heads are often plain white: give such a material a neutral
/// skin tone so the shading reads as a face.
fn skin_tone(c: [f32; 4]) -> [f32; 4] {
    if c[0] > 0.95 && c[1] > 0.95 && c[2] > 0.95 {
        [0.78, 0.62, 0.54, 1.0]
    } else {
        c
    }
}

/// One frame of the face view.
pub struct FaceCallback {
    pub face: Arc<Face>,
    /// Changes whenever `face` is replaced, so the GPU mesh is rebuilt.
    pub generation: u64,
    pub weights: Vec<f32>,
    pub camera: Camera,
    /// Size of the view in physical pixels.
    pub size_px: [u32; 2],
    pub status: SharedStatus,
    /// Control-point offsets to apply after the blend.
    pub control: Option<ControlFrame>,
}

impl egui_wgpu::CallbackTrait for FaceCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let report = |e: String| {
            if let Ok(mut s) = self.status.lock() {
                s.error = Some(e);
            }
        };
        let Some(gpu) = resources.get_mut::<FaceGpu>() else {
            report("the face renderer is not installed".into());
            return Vec::new();
        };
        if let Err(e) = gpu.ensure_mesh(device, queue, &self.face, self.generation) {
            report(e);
            return Vec::new();
        }
        let size = [
            self.size_px[0].clamp(1, 4096),
            self.size_px[1].clamp(1, 4096),
        ];
        if let Err(e) = gpu.draw(
            device,
            queue,
            encoder,
            &self.face,
            &self.weights,
            self.camera,
            size,
            self.control.as_ref(),
        ) {
            report(e);
            return Vec::new();
        }
        if let Ok(mut s) = self.status.lock() {
            s.error = None;
            s.frames += 1;
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        render_pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        let Some(gpu) = resources.get::<FaceGpu>() else {
            return;
        };
        let Some(target) = gpu.target.as_ref() else {
            return;
        };
        render_pass.set_pipeline(&gpu.blit_pipeline);
        render_pass.set_bind_group(0, &target.blit, &[]);
        render_pass.draw(0..3, 0..1);
    }
}
