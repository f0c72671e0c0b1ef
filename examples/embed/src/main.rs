//! A "game" that owns its window, wgpu device and render loop, and draws a kuchipaku face in it
//! every frame: the mouth cycles through あ い う え お ん.
//!
//! `cargo run -p kuchipaku-example-embed --release [-- path/to/face.glb path/to/mapping.json]`
//!
//! The kuchipaku part is `Gpu::new` and `App::frame`: a `GpuBlender` and a `Renderer` made once
//! on the game's device, then per frame `compose::target_weights`, `GpuBlender::encode` and
//! `Renderer::encode` into the game's own command encoder and swapchain texture.

use kuchipaku_morph::{Camera, Character, Face, GpuBlender, Renderer, compose};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

const SHAPES: [&str; 6] = ["a", "i", "u", "e", "o", "m_b_p"];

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
    character: Character,
    start: Instant,
    gpu: Option<Gpu>,
    error: Option<String>,
}

impl App {
    /// α for the current time: each mouth shape in turn, cross-fading.
    fn alpha(&self) -> Vec<f32> {
        let t = self.start.elapsed().as_secs_f32() * 2.0;
        let i = t.floor() as usize % SHAPES.len();
        let mut a = vec![0.0; SHAPES.len()];
        a[i] = 1.0 - t.fract();
        a[(i + 1) % SHAPES.len()] = t.fract();
        a
    }

    fn frame(&mut self) -> Result<(), Box<dyn std::error::Error>> {
        let shapes: Vec<String> = SHAPES.map(String::from).to_vec();
        let alpha = self.alpha();
        let Some(gpu) = self.gpu.as_mut() else {
            return Ok(());
        };
        let names = self.face.target_names();
        let weights = compose::target_weights(
            &self.character,
            names,
            &shapes,
            &alpha,
            1.0,
            &[],
            &BTreeMap::new(),
        );
        let frame = match gpu.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            other => return Err(format!("surface: {other:?}").into()),
        };
        let camera = Camera::front(&self.face.bounds, 1.0);
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        // kuchipaku's blend and lit pass go into the game's encoder and frame.
        gpu.blender.encode(&mut encoder, &weights)?;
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
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/face");
    let mut args = std::env::args_os().skip(1);
    let face_path = args
        .next()
        .map_or_else(|| root.join("ict_face_arkit.glb"), PathBuf::from);
    let map_path = args
        .next()
        .map_or_else(|| root.join("ict_face_arkit.mapping.json"), PathBuf::from);
    let loaded = Face::load(&face_path).and_then(|f| Ok((f, Character::load(&map_path)?)));
    let (face, character) = match loaded {
        Ok(x) => x,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let mut app = App {
        face,
        character,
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
