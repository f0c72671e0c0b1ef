//! A face posed on the GPU each frame: the sparse blend, then the control points when they moved.

use super::Geometry;
use crate::control::{ControlRig, GpuControl};
use crate::error::Result;
use crate::face::Face;
use crate::gpu::GpuBlender;

/// [`GpuBlender`] with an optional [`GpuControl`]: what the renderer draws for one frame's
/// target weights and control offsets.
pub struct GpuPose {
    device: wgpu::Device,
    queue: wgpu::Queue,
    blender: GpuBlender,
    control: Option<GpuControl>,
    /// Weights and offsets the control kernel last wrote into the vertex buffer: while set, the
    /// buffer holds offsets the plain blend does not know about.
    controlled: Option<(Vec<f32>, Vec<[f32; 3]>)>,
}

impl GpuPose {
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        face: &Face,
        rig: Option<&ControlRig>,
    ) -> Result<Self> {
        let mut pose = Self {
            device: device.clone(),
            queue: queue.clone(),
            blender: GpuBlender::new(device, queue, face)?,
            control: None,
            controlled: None,
        };
        pose.set_rig(rig)?;
        Ok(pose)
    }

    /// Replaces the control rig (it must be built for this face).
    pub fn set_rig(&mut self, rig: Option<&ControlRig>) -> Result<()> {
        self.control = match rig {
            Some(r) => Some(GpuControl::new(
                &self.device,
                &self.queue,
                r,
                &self.blender,
            )?),
            None => None,
        };
        if self.controlled.take().is_some() {
            self.blender.invalidate();
        }
        Ok(())
    }

    /// Poses the face for `weights` and control `offsets` (one per rig point, or empty).
    /// Without offsets the blend is recorded into `encoder` and re-resolves only what moved;
    /// with them the control kernel runs the blend and its own pass in a submission of its own,
    /// ahead of `encoder`'s, and is skipped when neither weights nor offsets changed.
    pub fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        weights: &[f32],
        offsets: &[[f32; 3]],
    ) -> Result<()> {
        let moved = offsets.iter().flatten().any(|v| *v != 0.0);
        match self.control.as_mut() {
            Some(k) if moved => {
                let same = self
                    .controlled
                    .as_ref()
                    .is_some_and(|(w, o)| w.as_slice() == weights && o.as_slice() == offsets);
                if !same {
                    k.blend(&mut self.blender, weights, offsets)?;
                    self.controlled = Some((weights.to_vec(), offsets.to_vec()));
                }
            }
            _ => {
                if self.controlled.take().is_some() {
                    self.blender.invalidate();
                }
                self.blender.encode(encoder, weights)?;
            }
        }
        Ok(())
    }

    pub fn geometry(&self) -> Geometry<'_> {
        self.blender.geometry()
    }

    pub fn blender(&self) -> &GpuBlender {
        &self.blender
    }
}
