//! Procedural faces for benchmarks and tests: a grid "face" with disc-shaped sparse targets,
//! the way a viseme moves a patch of a real face.

use crate::error::Result;
use crate::face::{Face, Primitive, SparseDeltas, Target, smooth_normals};
use std::path::PathBuf;

/// A `side × side` grid (≈ `vertices`), with `targets` targets each moving a disc holding about
/// `moved_fraction` of the vertices. Deterministic for a given `seed`.
pub fn grid_face(vertices: usize, targets: usize, moved_fraction: f32, seed: u64) -> Result<Face> {
    let side = (vertices as f64).sqrt().ceil().max(2.0) as usize;
    let n = side * side;
    let mut positions = Vec::with_capacity(n);
    for y in 0..side {
        for x in 0..side {
            let (u, v) = (x as f32 / (side - 1) as f32, y as f32 / (side - 1) as f32);
            let bump = 0.1 * (1.0 - ((u - 0.5).powi(2) + (v - 0.5).powi(2)) * 2.0);
            positions.push([u - 0.5, v - 0.5, bump]);
        }
    }
    let mut indices = Vec::with_capacity((side - 1) * (side - 1) * 6);
    for y in 0..side - 1 {
        for x in 0..side - 1 {
            let i = (y * side + x) as u32;
            let s = side as u32;
            indices.extend([i, i + 1, i + s, i + 1, i + s + 1, i + s]);
        }
    }
    let normals = smooth_normals(&positions, &indices);
    let mut state = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut rnd = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let radius = (moved_fraction.clamp(0.0, 1.0) / std::f32::consts::PI).sqrt();
    let mut out = Vec::with_capacity(targets);
    for k in 0..targets {
        let (cx, cy) = (rnd() - 0.5, rnd() - 0.5);
        let (dx, dy, dz) = (
            rnd() * 0.02 - 0.01,
            rnd() * 0.02 - 0.01,
            rnd() * 0.04 - 0.02,
        );
        let mut d = SparseDeltas::default();
        for (i, p) in positions.iter().enumerate() {
            let r2 = ((p[0] - cx).powi(2) + (p[1] - cy).powi(2)) / (radius * radius);
            if r2 < 1.0 {
                let f = (1.0 - r2).powi(2);
                d.vertices.push(i as u32);
                d.positions.push([dx * f, dy * f, dz * f]);
                d.normals.push([dx * f * 2.0, dy * f * 2.0, 0.0]);
            }
        }
        let max_abs = |v: &[[f32; 3]]| v.iter().flatten().fold(0.0f32, |m, c| m.max(c.abs()));
        out.push(Target {
            name: format!("target_{k}"),
            max_abs_position: max_abs(&d.positions),
            max_abs_normal: max_abs(&d.normals),
            deltas: d,
        });
    }
    Face::from_parts(
        PathBuf::from(format!("synthetic:{n}v{targets}t")),
        vec![Primitive {
            first_vertex: 0,
            positions,
            normals,
            indices,
            base_color: [0.8, 0.7, 0.6, 1.0],
            material_name: None,
        }],
        out,
    )
}
