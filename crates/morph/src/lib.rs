//! # kuchipaku-morph
//!
//! Turns per-frame weights into a deformed face: glTF morph targets and control points, blended
//! on the GPU with wgpu (WGSL compute) and by a CPU twin with the same arithmetic; a lit
//! renderer that draws into a caller's texture or offscreen to an image; glTF animation export.
//!
//! Per frame, the method's `ΔC(t) = γ(t)·ΔP(t) + ΔE(t) + ΔM(t)` is composed in target-weight
//! space ([`compose`]) and applied as `v = base + Σ_k w_k·Δ_k` ([`GpuBlender`], [`CpuBlender`]);
//! artist-moved control points add `Σ_j φ_vj·ΔM_j` ([`control`]).
//!
//! ```no_run
//! use kuchipaku_morph::{Character, Context, Face, GpuBlender, Scene, compose};
//! # fn main() -> kuchipaku_morph::Result<()> {
//! let face = Face::load("assets/face/ict_face_arkit.glb".as_ref())?;
//! let character = Character::load("assets/face/ict_face_arkit.mapping.json".as_ref())?;
//! let ctx = Context::headless()?; // a game passes its own device and queue instead
//! let mut blender = GpuBlender::new(&ctx.device, &ctx.queue, &face)?;
//! let shapes: Vec<String> = ["a", "i", "u", "e", "o", "m_b_p"].map(String::from).to_vec();
//! let alpha = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]; // this frame's mouth-shape weights
//! let weights = compose::frame_weights(&character, &face, &shapes, &alpha, &Scene::default(), 0.0);
//! blender.blend(&weights)?; // blender.vertex_buffer() now holds the deformed face
//! # Ok(()) }
//! ```

mod accessor;
mod base64;
pub mod blend;
pub mod character;
pub mod compose;
pub mod control;
pub mod cpu;
pub mod curve;
pub mod dense;
mod document;
pub mod error;
pub mod export;
pub mod face;
pub mod gpu;
pub mod render;
pub mod scene;
pub mod synthetic;

pub use blend::{BlendedMesh, GpuVertex};
pub use character::Character;
pub use control::{ControlPoint, ControlRig, GpuControl};
pub use cpu::CpuBlender;
pub use curve::{Curve, Interp, Key};
pub use error::{Error, Result};
pub use export::{write_animated_gltf, write_animated_gltf_controlled};
pub use face::{Bounds, Face, Override, Primitive, SparseDeltas, Target, VrmExpression};
pub use gpu::{Context, GpuBlender};
pub use render::{
    Camera, ControlFrames, DrawList, FrameRenderer, Geometry, GpuPose, MeshBuffers, Offscreen,
    RenderOptions, Renderer, render_frames, render_frames_controlled,
};
pub use scene::Scene;
