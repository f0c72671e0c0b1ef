//! A "game" that owns its window, wgpu device and render loop, and draws a kuchipaku face in it
//! every frame: the bundled face says the sample line (`assets/sample/spk1_s01`), in a loop,
//! silently (the clock stands in for the game's audio clock).
//!
//! `cargo run -p kuchipaku-example-embed --release [-- face.glb mapping.json track.json]`
//!
//! The kuchipaku part is `Gpu::new` and `App::frame`: `Lipsync::new(..).play(track)`, a
//! `GpuBlender` and a `Renderer` made once on the game's device, then per frame
//! `TrackPlayer::write(audio_clock, &mut weights)` (no allocation), `GpuBlender::encode` and
//! `Renderer::encode` into the game's own command encoder and swapchain texture.

use kuchipaku_morph::{Camera, Character, Face, GpuBlender, Renderer};
use kuchipaku_runtime::{Lipsync, TrackPlayer, load_track};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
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
    blender: GpuBlender,
    renderer: Renderer,
}

impl Gpu {
    fn new(event_loop: &ActiveEventLoop, face: &Face) -> Result<Self, Box<dyn std::error::Error>> {
        let window = Arc::new(event_loop.create_window(Window::default_attributes())?);
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends =
            wgpu::Backends::from_env().unwrap_or(wgpu::Backends::VULKAN | wgpu::Backends::GL);
        let instance = wgpu::Instance::new(desc);
        let surface = instance.create_surface(window.clone())?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: Some(&surface),
            ..Default::default()
        }))?;
        let (device, queue) =
            pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
                required_limits: adapter.limits(),
                ..Default::default()
            }))?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .ok_or("surface not supported by the adapter")?;
        // The renderer writes linear colour: draw through an sRGB view of the swapchain.
        let format = config.format.add_srgb_suffix();
        config.view_formats.push(format);
        surface.configure(&device, &config);
        let blender = GpuBlender::new(&device, &queue, face)?;
        let renderer = Renderer::new(&device, &queue, format);
        Ok(Self {
            window,
            surface,
            device,
            queue,
            config,
            blender,
            renderer,
        })
    }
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

impl App {
    fn frame(&mut self) -> Result<(), Box<dyn std::error::Error>> {
        let Some(gpu) = self.gpu.as_mut() else {
            return Ok(());
        };
        let audio_clock = self.start.elapsed().as_secs_f64() % self.line.duration().max(0.1);
        self.line.write(audio_clock, &mut self.weights)?;
        let frame = match gpu.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            other => return Err(format!("surface: {other:?}").into()),
        };
        let camera = Camera::front(&self.face.bounds, 1.0);
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        // kuchipaku's blend and lit pass go into the game's encoder and frame.
        gpu.blender.encode(&mut encoder, &self.weights)?;
        gpu.renderer.encode(
            &mut encoder,
            &frame.texture,
            gpu.blender.geometry(),
            &camera,
        )?;
        gpu.queue.submit([encoder.finish()]);
        gpu.window.pre_present_notify();
        gpu.queue.present(frame);
        gpu.window.request_redraw();
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gpu.is_none() {
            match Gpu::new(event_loop, &self.face) {
                Ok(g) => self.gpu = Some(g),
                Err(e) => {
                    self.error = Some(format!(
                        "{e} (headless machines: apt-get install mesa-vulkan-drivers)"
                    ));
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
