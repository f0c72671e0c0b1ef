//! The blend arithmetic shared by the GPU kernels and their CPU twin.
//!
//! `v = base + Σ_k w_k·Δ_k` is accumulated in fixed point: each delta contributes
//! `round_ties_even(w_k·Δ·S)` to an `i32` per vertex component, and the sum is converted back as
//! `base + f32(acc)·(1/S)`. Integer addition is order-independent, so GPU threads and the CPU
//! loop get bit-identical sums. `S` is a power of two chosen per frame from the active weights
//! so the worst-case sum stays below 2^30 (no overflow for any weights) while keeping the most
//! resolution; powers of two make `w·Δ·S` and `acc·(1/S)` exact scalings.

use crate::face::Face;

/// Weights with |w| at or below this are skipped (they move a vertex by < 1e-6 of a delta).
pub const WEIGHT_EPSILON: f32 = 1e-6;

/// Deformed vertices of a face: all primitives concatenated in order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BlendedMesh {
    pub positions: Vec<[f32; 3]>,
    /// Unit normals (renormalised after blending).
    pub normals: Vec<[f32; 3]>,
}

/// The vertex layout the GPU writes and the renderer reads: position, 1, normal, 0 (32 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuVertex {
    pub position: [f32; 3],
    pub one: f32,
    pub normal: [f32; 3],
    pub zero: f32,
}

impl GpuVertex {
    pub fn new(position: [f32; 3], normal: [f32; 3]) -> Self {
        Self {
            position,
            one: 1.0,
            normal,
            zero: 0.0,
        }
    }
}

impl BlendedMesh {
    /// The mesh in the GPU vertex layout (to upload a CPU blend for rendering).
    pub fn to_gpu_vertices(&self) -> Vec<GpuVertex> {
        self.positions
            .iter()
            .zip(&self.normals)
            .map(|(p, n)| GpuVertex::new(*p, *n))
            .collect()
    }

    #[cfg(feature = "gpu")]
    pub(crate) fn from_gpu_vertices(v: &[GpuVertex]) -> Self {
        Self {
            positions: v.iter().map(|v| v.position).collect(),
            normals: v.iter().map(|v| v.normal).collect(),
        }
    }
}

/// Targets with a weight worth blending, in target order.
pub(crate) fn active_targets(weights: &[f32]) -> Vec<(usize, f32)> {
    weights
        .iter()
        .enumerate()
        .filter(|(_, w)| w.abs() > WEIGHT_EPSILON)
        .map(|(k, &w)| (k, w))
        .collect()
}

/// Fixed-point scales (position, normal) for these active targets.
pub(crate) fn fixed_scales(face: &Face, active: &[(usize, f32)]) -> (f32, f32) {
    let mut bp = 0.0f64;
    let mut bn = 0.0f64;
    for &(k, w) in active {
        let t = &face.targets[k];
        bp += f64::from(w.abs()) * f64::from(t.max_abs_position);
        bn += f64::from(w.abs()) * f64::from(t.max_abs_normal);
    }
    (scale_for(bp), scale_for(bn))
}

/// The largest power of two `S` with `bound·S ≤ 2^30`, within f32's comfortable range.
pub(crate) fn scale_for(bound: f64) -> f32 {
    if bound <= 0.0 || !bound.is_finite() {
        return 1.0;
    }
    let e = ((f64::from(1u32 << 30) / bound).log2().floor()).clamp(-60.0, 60.0) as i32;
    2f32.powi(e)
}

/// One delta's fixed-point contribution: exactly what the WGSL `accumulate` kernel computes.
#[inline]
pub(crate) fn quantize(w: f32, d: f32, scale: f32) -> i32 {
    // `as` saturates like WGSL's i32(f32).
    (w * d * scale).round_ties_even() as i32
}

/// `base + acc/S` then, for normals, renormalisation: the WGSL `resolve` kernel's arithmetic.
#[inline]
pub(crate) fn resolve(base: [f32; 3], acc: [i32; 3], inv_scale: f32) -> [f32; 3] {
    std::array::from_fn(|c| base[c] + acc[c] as f32 * inv_scale)
}

#[inline]
pub(crate) fn renormalize(n: [f32; 3], fallback: [f32; 3]) -> [f32; 3] {
    let l2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    if l2 > 1e-30 {
        let l = l2.sqrt();
        [n[0] / l, n[1] / l, n[2] / l]
    } else {
        fallback
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_keeps_sums_in_range() {
        for bound in [1e-9, 1e-3, 0.02, 1.0, 3.0, 1e3, 1e7] {
            let s = scale_for(bound);
            assert!(bound * f64::from(s) <= f64::from(1u32 << 30), "{bound}");
            assert!(bound * f64::from(s) > f64::from(1u32 << 28), "{bound}");
        }
        assert_eq!(scale_for(0.0), 1.0);
    }
}
