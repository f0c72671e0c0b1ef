//! # kuchipaku-morph
//!
//! Turns per-frame weights into a deformed face: glTF morph targets and control points, blended
//! on the GPU with wgpu (a WGSL compute shader) and by a CPU twin with the same arithmetic.

pub mod curve;
pub mod scene;

pub use curve::{Curve, Interp, Key};
pub use scene::Scene;
