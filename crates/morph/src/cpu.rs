//! The CPU twin of the GPU blend: same sparse data, same fixed-point arithmetic.

use crate::blend::{self, BlendedMesh};
use crate::error::Result;
use crate::face::Face;

/// Blends a face's morph targets on the CPU. Results match [`crate::GpuBlender`] bit for bit in
/// positions and to float rounding in normals (the GPU's `sqrt`/division may differ by an ulp).
pub struct CpuBlender {
    face: Face,
    base_positions: Vec<[f32; 3]>,
    base_normals: Vec<[f32; 3]>,
    acc: Vec<[i32; 6]>,
    out: BlendedMesh,
    last_weights: Option<Vec<f32>>,
}

impl CpuBlender {
    pub fn new(face: &Face) -> Self {
        let base_positions = face.base_positions();
        let base_normals = face.base_normals();
        Self {
            face: face.clone(),
            acc: vec![[0; 6]; base_positions.len()],
            out: BlendedMesh {
                positions: base_positions.clone(),
                normals: base_normals.clone(),
            },
            base_positions,
            base_normals,
            last_weights: None,
        }
    }

    /// Deforms the face for `weights` (one per target). Errors on a wrong length or a
    /// non-finite weight; unchanged weights reuse the previous result.
    pub fn blend(&mut self, weights: &[f32]) -> Result<&BlendedMesh> {
        self.face.check_weights(weights)?;
        if self.last_weights.as_deref() == Some(weights) {
            return Ok(&self.out);
        }
        let active = blend::active_targets(weights);
        let (sp, sn) = blend::fixed_scales(&self.face, &active);
        self.acc.iter_mut().for_each(|a| *a = [0; 6]);
        for &(k, w) in &active {
            let d = &self.face.targets[k].deltas;
            for ((&v, p), n) in d.vertices.iter().zip(&d.positions).zip(&d.normals) {
                let a = &mut self.acc[v as usize];
                for c in 0..3 {
                    a[c] = a[c].wrapping_add(blend::quantize(w, p[c], sp));
                    a[3 + c] = a[3 + c].wrapping_add(blend::quantize(w, n[c], sn));
                }
            }
        }
        let (ip, inn) = (1.0 / sp, 1.0 / sn);
        for (i, a) in self.acc.iter().enumerate() {
            self.out.positions[i] = blend::resolve(self.base_positions[i], [a[0], a[1], a[2]], ip);
            let n = blend::resolve(self.base_normals[i], [a[3], a[4], a[5]], inn);
            self.out.normals[i] = blend::renormalize(n, self.base_normals[i]);
        }
        self.last_weights = Some(weights.to_vec());
        Ok(&self.out)
    }

    /// The last result (the undeformed face before the first blend).
    pub fn mesh(&self) -> &BlendedMesh {
        &self.out
    }

    pub fn face(&self) -> &Face {
        &self.face
    }
}
