//! Rendering to images: the lit pass into a texture of our own, read back (the CLI, the
//! viewer's PNG export, tests), and the per-frame loop that blends and renders a track.

use super::{Camera, Geometry, GpuPose, MeshBuffers, Renderer};
use crate::control::ControlRig;
use crate::cpu::CpuBlender;
use crate::error::{Error, Result};
use crate::face::Face;
use crate::gpu::Context;
use image::RgbaImage;

/// The colour format of offscreen renders: 8-bit sRGB, as PNGs store it.
const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// The renderer with a texture of its own, read back as an image.
pub struct Offscreen {
    renderer: Renderer,
    texture: wgpu::Texture,
    readback: wgpu::Buffer,
    padded_row: u32,
}

impl Offscreen {
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        width: u32,
        height: u32,
    ) -> Result<Self> {
        let max = device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(Error::RenderSize { width, height, max });
        }
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("kuchipaku offscreen"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let padded_row = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("kuchipaku image readback"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Self {
            renderer: Renderer::new(device, queue, FORMAT),
            texture,
            readback,
            padded_row,
        })
    }

    pub fn size(&self) -> (u32, u32) {
        (self.texture.width(), self.texture.height())
    }

    /// The lit pass (to change its background).
    pub fn renderer_mut(&mut self) -> &mut Renderer {
        &mut self.renderer
    }

    /// Draws `geometry` and reads the image back (blocks until the GPU is done).
    pub fn render(&mut self, geometry: Geometry<'_>, camera: &Camera) -> Result<RgbaImage> {
        let device = self.renderer.device.clone();
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("kuchipaku render"),
        });
        self.renderer
            .encode(&mut enc, &self.texture, geometry, camera)?;
        self.encode_readback(&mut enc);
        self.renderer.queue.submit([enc.finish()]);
        self.read_image()
    }

    fn encode_readback(&self, enc: &mut wgpu::CommandEncoder) {
        let (width, height) = self.size();
        enc.copy_texture_to_buffer(
            self.texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
    }

    fn read_image(&self) -> Result<RgbaImage> {
        let (width, height) = self.size();
        let slice = self.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        crate::gpu::wait(&self.renderer.device)?;
        rx.recv().map_err(|_| Error::ReadbackLost)??;
        let mut pixels = Vec::with_capacity((width * height * 4) as usize);
        {
            let data = slice.get_mapped_range()?;
            for row in data.chunks(self.padded_row as usize).take(height as usize) {
                pixels.extend_from_slice(&row[..(width * 4) as usize]);
            }
        }
        self.readback.unmap();
        let bytes = pixels.len();
        RgbaImage::from_raw(width, height, pixels).ok_or(Error::ReadbackSize {
            what: "image rows",
            bytes,
        })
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

// Lives in `control` so that export has it without the GPU.
pub use crate::control::ControlFrames;

/// One frame renderer holds one of these, so the size difference costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
enum Blend {
    Gpu(GpuPose),
    Cpu {
        blender: CpuBlender,
        buffers: MeshBuffers,
        rig: Option<ControlRig>,
    },
}

/// Blends and renders frame after frame: GPU blend (or the CPU twin), the control points when
/// they moved, the lit pass, the image.
pub struct FrameRenderer {
    offscreen: Offscreen,
    camera: Camera,
    blend: Blend,
}

impl FrameRenderer {
    /// For `face` with `opts` (the camera defaults to [`Camera::front`] at `opts.zoom`), and the
    /// rig that control offsets move, if any.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        face: &Face,
        rig: Option<&ControlRig>,
        opts: &RenderOptions,
    ) -> Result<Self> {
        let offscreen = Offscreen::new(device, queue, opts.width, opts.height)?;
        let blend = if opts.use_cpu {
            Blend::Cpu {
                blender: CpuBlender::new(face),
                buffers: MeshBuffers::new(device, face),
                rig: rig.cloned(),
            }
        } else {
            Blend::Gpu(GpuPose::new(device, queue, face, rig)?)
        };
        Ok(Self {
            offscreen,
            camera: opts
                .camera
                .unwrap_or_else(|| Camera::front(&face.bounds, opts.zoom)),
            blend,
        })
    }

    /// One frame: target `weights` and control `offsets` (one per rig point, or empty).
    pub fn render(&mut self, weights: &[f32], offsets: &[[f32; 3]]) -> Result<RgbaImage> {
        let moved = offsets.iter().flatten().any(|v| *v != 0.0);
        match &mut self.blend {
            Blend::Gpu(pose) => {
                let device = self.offscreen.renderer.device.clone();
                let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("kuchipaku blend"),
                });
                pose.encode(&mut enc, weights, offsets)?;
                self.offscreen.renderer.queue.submit([enc.finish()]);
                self.offscreen.render(pose.geometry(), &self.camera)
            }
            Blend::Cpu {
                blender,
                buffers,
                rig,
            } => {
                let mesh = blender.blend(weights)?;
                match rig.as_ref().filter(|_| moved) {
                    Some(rig) => {
                        let mut m = mesh.clone();
                        rig.apply(&mut m, offsets)?;
                        buffers.upload(&self.offscreen.renderer.queue, &m)?;
                    }
                    None => buffers.upload(&self.offscreen.renderer.queue, mesh)?,
                }
                self.offscreen.render(buffers.geometry(), &self.camera)
            }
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

/// [`render_frames_with`] with the control points moved by their offsets each frame (GPU
/// kernel, or [`ControlRig::apply`] on the CPU path).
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
        return Err(Error::CountMismatch {
            what: "frames of control offsets",
            got: c.offsets.len(),
            per: "frames of weights",
            expected: weights_per_frame.len(),
        });
    }
    let mut frames =
        FrameRenderer::new(&ctx.device, &ctx.queue, face, control.map(|c| c.rig), opts)?;
    weights_per_frame
        .iter()
        .enumerate()
        .map(|(f, w)| {
            let offsets = control.map_or(&[][..], |c| c.offsets[f].as_slice());
            frames.render(w, offsets)
        })
        .collect()
}

/// Lays images out in a grid (`columns` wide) on black.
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
