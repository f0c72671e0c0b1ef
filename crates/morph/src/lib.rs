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
//! use kuchipaku_morph::{Character, CpuBlender, Face, Scene, compose};
//! # fn main() -> kuchipaku_morph::Result<()> {
//! let face = Face::load("assets/face/ict_face_arkit.glb".as_ref())?;
//! let character = Character::load("assets/face/ict_face_arkit.mapping.json".as_ref())?;
//! let shapes: Vec<String> = ["a", "i", "u", "e", "o", "m_b_p"].map(String::from).to_vec();
//! let alpha = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]; // this frame's mouth-shape weights
//! let weights = compose::frame_weights(&character, &face, &shapes, &alpha, &Scene::default(), 0.0);
//! let mut blender = CpuBlender::new(&face); // or GpuBlender on a game's own wgpu device
//! let mesh = blender.blend(&weights)?; // the deformed positions and normals
//! assert_eq!(mesh.positions.len(), face.vertex_count());
//! # Ok(()) }
//! ```
//!
//! A game that only needs the weights per frame (its engine blends the mesh) uses
//! `kuchipaku-runtime`, which builds on this crate without the GPU.
//!
//! ## Features
//!
//! - `gpu` (default): [`GpuBlender`], [`GpuControl`], the [`render`] module and [`Context`], on
//!   wgpu. Without it (`default-features = false`) the crate reads glTF, composes, blends on the
//!   CPU and exports, and wgpu is not built: an engine on another wgpu version can use it.
//! - `bench-helpers`: the procedural mesh and the dense kernel the benchmark uses (not API).

mod accessor;
mod base64;
pub mod blend;
pub mod character;
pub mod compose;
pub mod control;
pub mod cpu;
pub mod curve;
#[cfg(all(feature = "bench-helpers", feature = "gpu"))]
#[doc(hidden)]
pub mod dense;
mod document;
pub mod error;
pub mod export;
pub mod face;
#[cfg(feature = "gpu")]
pub mod gpu;
#[cfg(feature = "gpu")]
pub mod render;
pub mod scene;
#[cfg(feature = "bench-helpers")]
#[doc(hidden)]
pub mod synthetic;

pub use blend::{BlendedMesh, GpuVertex};
pub use character::Character;
#[cfg(feature = "gpu")]
pub use control::GpuControl;
pub use control::{ControlFrames, ControlPoint, ControlRig};
pub use cpu::CpuBlender;
pub use curve::{Curve, Interp, Key};
pub use error::{Error, Result};
pub use export::{write_animated_gltf, write_animated_gltf_controlled};
pub use face::{Bounds, Face, Override, Primitive, SparseDeltas, Target, VrmExpression};
#[cfg(feature = "gpu")]
pub use gpu::{Context, GpuBlender};
#[cfg(feature = "gpu")]
pub use render::{
    Camera, DrawList, FrameRenderer, Geometry, GpuPose, MeshBuffers, Offscreen, RenderOptions,
    Renderer, render_frames, render_frames_controlled,
};
pub use scene::Scene;
