//! A "game" that owns its window, wgpu device and vertex buffer, and uses kuchipaku on that
//! buffer every frame: the bundled face says the sample line (`assets/sample/spk1_s01`), in a
//! loop, silently (the clock stands in for the game's audio clock).
//!
//! `cargo run -p kuchipaku-example-embed --release [-- face.glb mapping.json track.json]`
//!
//! The integration: `Lipsync::new(face.target_names(), mapping).play(track)` and
//! `GpuBlender::with_output_buffer` once, then per frame `TrackPlayer::write(audio_clock, &mut
//! weights)` (no allocation) and `GpuBlender::encode` into the game's own command encoder,
//! before the game's render pass reads the buffer.

use kuchipaku_morph::{Camera, Character, Face, GpuBlender};
use kuchipaku_runtime::{Lipsync, TrackPlayer, load_track};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use wgpu::util::DeviceExt;
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

struct Gpu {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    config: wgpu::SurfaceConfiguration,
    pipeline: wgpu::RenderPipeline,
    camera: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    depth: wgpu::TextureView,
    /// The game's vertex buffer; kuchipaku writes the deformed face into it.
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    draws: Vec<(std::ops::Range<u32>, i32)>,
    blender: GpuBlender,
}

struct App {
    face: Face,
    /// The line being said, and the weights it writes each frame (sized once).
    line: TrackPlayer,
    weights: Vec<f32>,
    start: Instant,
    gpu: Option<Gpu>,
    error: Option<String>,
}

fn depth_view(device: &wgpu::Device, config: &wgpu::SurfaceConfiguration) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("game depth"),
            size: wgpu::Extent3d {
                width: config.width,
                height: config.height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&Default::default())
}

impl App {
    fn init(&self, event_loop: &ActiveEventLoop) -> Result<Gpu, String> {
        let window = Arc::new(
            event_loop
                .create_window(Window::default_attributes().with_title("kuchipaku embed example"))
                .map_err(|e| e.to_string())?,
        );
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends =
            wgpu::Backends::from_env().unwrap_or(wgpu::Backends::VULKAN | wgpu::Backends::GL);
        let instance = wgpu::Instance::new(desc);
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| e.to_string())?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: Some(&surface),
            apply_limit_buckets: false,
        }))
        .map_err(|e| format!("{e} (headless machines: apt-get install mesa-vulkan-drivers)"))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("game device"),
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| e.to_string())?;
        let size = window.inner_size();
        let config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .ok_or("surface not supported by the adapter")?;
        surface.configure(&device, &config);

        // The game's own vertex buffer, usable by both its render pass and kuchipaku's compute.
        let vertices = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("game face vertices"),
            size: (self.face.vertex_count() * std::mem::size_of::<kuchipaku_morph::GpuVertex>())
                as u64,
            usage: wgpu::BufferUsages::VERTEX
                | wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let blender = GpuBlender::with_output_buffer(&device, &queue, &self.face, vertices.clone())
            .map_err(|e| e.to_string())?;
        let mut all_indices = Vec::new();
        let mut draws = Vec::new();
        for p in &self.face.primitives {
            let first = all_indices.len() as u32;
            all_indices.extend_from_slice(&p.indices);
            draws.push((first..all_indices.len() as u32, p.first_vertex as i32));
        }
        all_indices.push(0);
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("game face indices"),
            contents: bytemuck::cast_slice(&all_indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        let camera = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("game camera"),
            size: 64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("game.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("game.wgsl").into()),
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("game face"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(GpuBlender::vertex_layout())],
            },
            primitive: Default::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(config.format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("game camera"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: camera.as_entire_binding(),
            }],
        });
        let depth = depth_view(&device, &config);
        Ok(Gpu {
            window,
            surface,
            device,
            queue,
            config,
            pipeline,
            camera,
            bind_group,
            depth,
            vertices,
            indices,
            draws,
            blender,
        })
    }

    fn frame(&mut self) -> Result<(), String> {
        let Some(gpu) = self.gpu.as_mut() else {
            return Ok(());
        };
        let audio_clock = self.start.elapsed().as_secs_f64() % self.line.duration().max(0.1);
        self.line
            .write(audio_clock, &mut self.weights)
            .map_err(|e| e.to_string())?;
        let weights = &self.weights;
        let frame = match gpu.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            other => return Err(format!("surface: {other:?}")),
        };
        let view = frame.texture.create_view(&Default::default());
        let aspect = gpu.config.width as f32 / gpu.config.height.max(1) as f32;
        let cam = Camera::front(&self.face.bounds, 1.0);
        let vp =
            glam::Mat4::perspective_rh(cam.fov_y_degrees.to_radians(), aspect, cam.near, cam.far)
                * glam::Mat4::look_at_rh(cam.eye.into(), cam.target.into(), cam.up.into())
                * glam::Mat4::from_cols_array(&self.face.transform);
        gpu.queue
            .write_buffer(&gpu.camera, 0, bytemuck::cast_slice(&vp.to_cols_array()));
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        // kuchipaku's compute pass goes into the game's encoder, before the game's render pass.
        gpu.blender
            .encode(&mut enc, weights)
            .map_err(|e| e.to_string())?;
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("game"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: 0.1,
                            g: 0.1,
                            b: 0.12,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &gpu.depth,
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
            pass.set_pipeline(&gpu.pipeline);
            pass.set_bind_group(0, &gpu.bind_group, &[]);
            pass.set_vertex_buffer(0, gpu.vertices.slice(..));
            pass.set_index_buffer(gpu.indices.slice(..), wgpu::IndexFormat::Uint32);
            for (range, base) in &gpu.draws {
                pass.draw_indexed(range.clone(), *base, 0..1);
            }
        }
        gpu.queue.submit([enc.finish()]);
        gpu.window.pre_present_notify();
        gpu.queue.present(frame);
        gpu.window.request_redraw();
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gpu.is_none() {
            match self.init(event_loop) {
                Ok(g) => self.gpu = Some(g),
                Err(e) => {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(g) = self.gpu.as_mut() {
                    g.config.width = size.width.max(1);
                    g.config.height = size.height.max(1);
                    g.surface.configure(&g.device, &g.config);
                    g.depth = depth_view(&g.device, &g.config);
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.frame() {
                    log::warn!("frame: {e}");
                }
            }
            _ => {}
        }
    }
}

fn main() {
    env_logger::init();
    let assets = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let mut args = std::env::args_os().skip(1).map(PathBuf::from);
    let mut arg = |default: &str| args.next().unwrap_or_else(|| assets.join(default));
    let (face_path, map_path) = (
        arg("face/ict_face_arkit.glb"),
        arg("face/ict_face_arkit.mapping.json"),
    );
    let track_path = arg("sample/spk1_s01.track.json");
    let loaded = (|| -> kuchipaku_runtime::Result<(Face, TrackPlayer)> {
        let face = Face::load(&face_path)?;
        let lipsync = Lipsync::new(face.target_names(), Character::load(&map_path)?);
        let line = lipsync.play(load_track(&track_path)?)?;
        Ok((face, line))
    })();
    let (face, line) = match loaded {
        Ok(x) => x,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let mut app = App {
        face,
        weights: vec![0.0; line.target_count()],
        line,
        start: Instant::now(),
        gpu: None,
        error: None,
    };
    let result = EventLoop::new()
        .map_err(|e| e.to_string())
        .and_then(|el| el.run_app(&mut app).map_err(|e| e.to_string()));
    if let Some(e) = app.error.take().or(result.err()) {
        eprintln!("kuchipaku embed example: {e}");
        std::process::exit(1);
    }
}
