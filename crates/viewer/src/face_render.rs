//! Glue between morph's face renderer and egui: the face is drawn into a texture that egui
//! shows as an image, from an egui-wgpu paint callback that records the blend and the lit pass
//! into egui's command encoder, on egui's own device. The same path runs in the eframe window
//! and in the kittest harness, because the GPU state lives in egui-wgpu's callback resources.

use crate::control_mode::ControlFrame;
use egui_wgpu::wgpu;
use kuchipaku_morph::{Camera, Face, GpuPose, Renderer};
use std::sync::{Arc, Mutex};

/// egui samples user textures as gamma-encoded `Rgba8Unorm`; the renderer writes through an
/// sRGB view of the same bytes, so egui shows exactly the pixels the PNG export saves.
const TEXTURE: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const RENDER: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// What the callback reports back to the UI (errors, what was drawn).
#[derive(Debug, Default)]
pub struct RenderStatus {
    pub error: Option<String>,
    pub frames: u64,
}

pub type SharedStatus = Arc<Mutex<RenderStatus>>;

/// The GPU state, stored in egui-wgpu's callback resources.
struct FaceGpu {
    renderer: Renderer,
    /// The posed face, for a face generation and a control-rig generation.
    pose: Option<(u64, Option<u64>, GpuPose)>,
    texture: Option<(wgpu::Texture, egui::TextureId)>,
}

/// Installs the face renderer into an egui-wgpu render state (eframe's, or a test harness's).
pub fn install(render_state: &egui_wgpu::RenderState) {
    let gpu = FaceGpu {
        renderer: Renderer::new(&render_state.device, &render_state.queue, RENDER),
        pose: None,
        texture: None,
    };
    render_state.renderer.write().callback_resources.insert(gpu);
}

/// The egui texture the face is drawn into, sized `size` pixels (made or remade as needed);
/// `None` when [`install`] was not called.
pub fn texture(render_state: &egui_wgpu::RenderState, size: [u32; 2]) -> Option<egui::TextureId> {
    let mut renderer = render_state.renderer.write();
    let old = match &renderer.callback_resources.get::<FaceGpu>()?.texture {
        Some((t, id)) if [t.width(), t.height()] == size => return Some(*id),
        other => other.as_ref().map(|(_, id)| *id),
    };
    let device = &render_state.device;
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("kuchipaku face view"),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: TEXTURE,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[RENDER],
    });
    let view = texture.create_view(&Default::default());
    let filter = wgpu::FilterMode::Linear;
    let id = match old {
        Some(id) => {
            renderer.update_egui_texture_from_wgpu_texture(device, &view, filter, id);
            id
        }
        None => renderer.register_native_texture(device, &view, filter),
    };
    renderer.callback_resources.get_mut::<FaceGpu>()?.texture = Some((texture, id));
    Some(id)
}

/// One frame of the face view, drawn into the [`texture`].
pub struct FaceCallback {
    pub face: Arc<Face>,
    /// Changes whenever `face` is replaced, so the GPU mesh is rebuilt.
    pub generation: u64,
    pub weights: Vec<f32>,
    pub camera: Camera,
    pub status: SharedStatus,
    /// Control-point offsets to apply after the blend.
    pub control: Option<ControlFrame>,
}

impl FaceCallback {
    fn draw(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        gpu: &mut FaceGpu,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Result<(), DrawError> {
        let rig = self.control.as_ref().map(|c| (c.generation, &*c.rig));
        let rig_generation = rig.map(|(g, _)| g);
        let pose = match gpu.pose.take() {
            Some((g, r, mut pose)) if g == self.generation => {
                if r != rig_generation {
                    pose.set_rig(rig.map(|(_, r)| r))?;
                }
                pose
            }
            _ => GpuPose::new(device, queue, &self.face, rig.map(|(_, r)| r))?,
        };
        let (_, _, pose) = gpu.pose.insert((self.generation, rig_generation, pose));
        let offsets = self.control.as_ref().map_or(&[][..], |c| &c.offsets[..]);
        pose.encode(encoder, &self.weights, offsets)?;
        let (texture, _) = gpu.texture.as_ref().ok_or(DrawError::NoTexture)?;
        gpu.renderer
            .encode(encoder, texture, pose.geometry(), &self.camera)?;
        Ok(())
    }
}

/// Why a frame of the face could not be drawn (shown in the face panel).
#[derive(Debug, thiserror::Error)]
enum DrawError {
    #[error(transparent)]
    Morph(#[from] kuchipaku_morph::Error),
    #[error("no face texture")]
    NoTexture,
    #[error("the face renderer is not installed")]
    NotInstalled,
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
        let result = match resources.get_mut::<FaceGpu>() {
            Some(gpu) => self.draw(device, queue, gpu, encoder),
            None => Err(DrawError::NotInstalled),
        };
        if let Ok(mut s) = self.status.lock() {
            match result {
                Ok(()) => {
                    s.error = None;
                    s.frames += 1;
                }
                Err(e) => s.error = Some(e.to_string()),
            }
        }
        Vec::new()
    }

    /// The face is an image egui draws; the callback only prepares it.
    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        _render_pass: &mut wgpu::RenderPass<'static>,
        _resources: &egui_wgpu::CallbackResources,
    ) {
    }
}
