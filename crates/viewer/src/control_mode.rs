//! Control-point mode: handles on the mouth region (the morph crate's [`ControlRig`]) drawn over
//! the face view; dragging one at the playhead keys its x/y offset curves in
//! `Scene::control_tweaks` (ΔM(t)), and the face deforms through the GPU control kernel.
//!
//! The rig is rebuilt whenever the face or the mapping changes, from the targets of the
//! character's mouth shapes, so point indices in a project stay stable for the same face.

use crate::face_view::Orbit;
use crate::source::Mapping;
use egui::{Pos2, Rect, Vec2, pos2};
use glam::{Mat4, Vec3, Vec4};
use kuchipaku_morph::{ControlRig, Curve, Face, Interp, Key, Scene};
use std::sync::Arc;

/// How many handles the mouth region gets, and how far each reaches: the morph crate's
/// [`ControlRig::for_mouth`], which `kuchipaku render`/`export --project` use too.
pub use kuchipaku_morph::control::{
    MOUTH_POINT_COUNT as POINT_COUNT, MOUTH_POINT_REACH as POINT_REACH,
};

/// A rig and what the face renderer needs to apply it this frame.
#[derive(Clone)]
pub struct ControlFrame {
    pub rig: Arc<ControlRig>,
    /// Changes whenever the rig is rebuilt (the GPU kernel follows it).
    pub generation: u64,
    /// ΔM_j at the playhead.
    pub offsets: Vec<[f32; 3]>,
}

/// The toggle, the rig built for the current face, and the drag in progress.
#[derive(Default)]
pub struct ControlMode {
    pub(crate) enabled: bool,
    rig: Option<Arc<ControlRig>>,
    /// Face generation the rig (or the error) was built for.
    built_for: Option<u64>,
    generation: u64,
    /// Why no rig could be built (no face, no mouth targets), for the UI.
    pub(crate) error: Option<String>,
    drag: Option<Drag>,
}

struct Drag {
    point: usize,
    before: Scene,
    start: [f32; 3],
}

impl ControlMode {
    /// Whether control-point mode is on (the handles drawn and draggable).
    pub fn is_enabled(&self) -> bool {
        self.enabled
    }

    /// Why no rig could be built (no face, no mouth targets), for the UI.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Builds the rig for `face` if it is not built yet. Only while the mode is on or `scene`
    /// holds control tweaks (a reopened project shows its ΔM without the handles): building
    /// walks every vertex.
    pub fn ensure(
        &mut self,
        face: Option<(&Arc<Face>, u64)>,
        mapping: Option<&Mapping>,
        scene: &Scene,
    ) {
        if !self.enabled && scene.control_tweaks.is_empty() {
            return;
        }
        let Some((face, generation)) = face else {
            self.rig = None;
            self.built_for = None;
            self.error = Some("no face is loaded".into());
            return;
        };
        if self.built_for == Some(generation) {
            return;
        }
        self.built_for = Some(generation);
        self.generation += 1;
        self.drag = None;
        let Some(mapping) = mapping else {
            self.rig = None;
            self.error = Some("the mapping names no mouth targets of this face".into());
            return;
        };
        match ControlRig::for_mouth(face, mapping) {
            Ok(rig) => {
                self.rig = Some(Arc::new(rig));
                self.error = None;
            }
            Err(e) => {
                self.rig = None;
                self.error = Some(match e {
                    kuchipaku_morph::Error::NoMouthTargets
                    | kuchipaku_morph::Error::NoMovingVertices => e.to_string(),
                    e => format!("control points: {e}"),
                });
            }
        }
    }

    /// Forgets the rig, so the next [`ControlMode::ensure`] rebuilds it (mapping relinked).
    pub fn invalidate(&mut self) {
        self.built_for = None;
    }

    pub fn rig(&self) -> Option<&Arc<ControlRig>> {
        self.rig.as_ref()
    }

    /// The rig and its offsets at `t`, while the mode is on or the scene holds control tweaks
    /// (so keyed ΔM keeps showing with the handles hidden).
    pub fn frame(&self, scene: &Scene, t: f64) -> Option<ControlFrame> {
        let rig = self.rig.as_ref()?;
        if !self.enabled && scene.control_tweaks.is_empty() {
            return None;
        }
        Some(ControlFrame {
            rig: Arc::clone(rig),
            generation: self.generation,
            offsets: rig.offsets_at(scene, t),
        })
    }

    pub fn dragging(&self) -> Option<usize> {
        self.drag.as_ref().map(|d| d.point)
    }

    /// Applies a drag of point `point` by `delta` (mesh units, x and y, since the drag began)
    /// at key time `t`. Returns the scene before the drag once it ends, for the history.
    pub fn drag(
        &mut self,
        scene: &mut Scene,
        point: usize,
        delta: [f32; 2],
        t: f64,
        finished: bool,
    ) -> Option<(String, Scene)> {
        let rig = self.rig.as_ref()?;
        if point >= rig.points.len() || !delta.iter().all(|d| d.is_finite()) {
            return None;
        }
        if self.drag.as_ref().is_none_or(|d| d.point != point) {
            let start = rig.offsets_at(scene, t)[point];
            self.drag = Some(Drag {
                point,
                before: scene.clone(),
                start,
            });
        }
        let d = self.drag.as_ref()?;
        let curves = scene
            .control_tweaks
            .entry(point as u32)
            .or_insert_with(|| std::array::from_fn(|_| Curve::constant(0.0)));
        for (c, curve) in curves.iter_mut().take(2).enumerate() {
            curve.insert(Key {
                t,
                value: d.start[c] + delta[c],
                interp: Interp::Smooth,
            });
        }
        if finished {
            let d = self.drag.take()?;
            return Some((format!("Move control point {}", d.point), d.before));
        }
        None
    }
}

/// Mesh-space position of each control point at these target weights (`weights` in the face's
/// target order) plus its offset: the morph blend at the point's vertex, on the CPU, only for
/// the handful of point vertices.
pub fn point_positions(
    face: &Face,
    rig: &ControlRig,
    weights: &[f32],
    offsets: &[[f32; 3]],
) -> Vec<[f32; 3]> {
    rig.points
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let mut pos = p.rest;
            for (target, &w) in face.targets.iter().zip(weights) {
                if w == 0.0 {
                    continue;
                }
                if let Ok(i) = target.deltas.vertices.binary_search(&p.vertex) {
                    let d = target.deltas.positions[i];
                    for c in 0..3 {
                        pos[c] += w * d[c];
                    }
                }
            }
            let o = offsets.get(j).copied().unwrap_or([0.0; 3]);
            [pos[0] + o[0], pos[1] + o[1], pos[2] + o[2]]
        })
        .collect()
}

/// Projects mesh-space points into `rect` with the face render's camera (`None` behind it).
pub struct Projector {
    mvp: Mat4,
    rect: Rect,
    /// A small step in mesh units for the screen Jacobian.
    step: f32,
}

impl Projector {
    pub fn new(face: &Face, orbit: Orbit, rect: Rect) -> Self {
        let aspect = rect.width() / rect.height().max(1.0);
        let mvp = orbit.camera(face).view_proj(aspect) * Mat4::from_cols_array(&face.transform);
        Self {
            mvp,
            rect,
            step: (face.bounds.extent() * 1e-3).max(1e-6),
        }
    }

    pub fn project(&self, p: [f32; 3]) -> Option<Pos2> {
        let c = self.mvp * Vec4::from((Vec3::from(p), 1.0));
        if c.w <= 1e-6 {
            return None;
        }
        let (x, y) = (c.x / c.w, c.y / c.w);
        Some(pos2(
            self.rect.left() + (x + 1.0) * 0.5 * self.rect.width(),
            self.rect.top() + (1.0 - y) * 0.5 * self.rect.height(),
        ))
    }

    /// The mesh-space x/y move (z held) that moves `p` by `screen` on screen, to first order;
    /// `None` when the view is edge-on to the x/y plane.
    pub fn unproject_xy(&self, p: [f32; 3], screen: Vec2) -> Option<[f32; 2]> {
        let s0 = self.project(p)?;
        let h = self.step;
        let sx = self.project([p[0] + h, p[1], p[2]])? - s0;
        let sy = self.project([p[0], p[1] + h, p[2]])? - s0;
        let (a, b, c, d) = (sx.x / h, sy.x / h, sx.y / h, sy.y / h);
        let det = a * d - b * c;
        if det.abs() < 1e-9 {
            return None;
        }
        let dx = (d * screen.x - b * screen.y) / det;
        let dy = (-c * screen.x + a * screen.y) / det;
        (dx.is_finite() && dy.is_finite()).then_some([dx, dy])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drag_keys_x_and_y_and_reports_the_scene_before() {
        let mut mode = ControlMode {
            enabled: true,
            ..Default::default()
        };
        let face = kuchipaku_morph::synthetic::grid_face(400, 2, 0.5, 1).expect("face");
        let rig = ControlRig::from_region(&face, &[0], 2, 1.0).expect("rig");
        mode.rig = Some(Arc::new(rig));
        let mut scene = Scene::default();
        assert!(mode.drag(&mut scene, 1, [0.1, 0.2], 0.5, false).is_none());
        assert_eq!(mode.dragging(), Some(1));
        let (label, before) = mode
            .drag(&mut scene, 1, [0.3, -0.1], 0.5, true)
            .expect("finished");
        assert_eq!(label, "Move control point 1");
        assert!(before.control_tweaks.is_empty());
        let c = &scene.control_tweaks[&1];
        assert_eq!(c[0].keys.len(), 1);
        assert!((c[0].eval(0.5) - 0.3).abs() < 1e-6);
        assert!((c[1].eval(0.5) + 0.1).abs() < 1e-6);
        assert!(c[2].keys.is_empty(), "z stays");
        assert!(mode.dragging().is_none());
        // A second drag starts from the keyed offset.
        mode.drag(&mut scene, 1, [0.1, 0.0], 0.5, true);
        assert!((scene.control_tweaks[&1][0].eval(0.5) - 0.4).abs() < 1e-6);
        // Out-of-range points and non-finite moves are ignored.
        assert!(mode.drag(&mut scene, 7, [0.1, 0.0], 0.5, true).is_none());
        assert!(
            mode.drag(&mut scene, 0, [f32::NAN, 0.0], 0.5, true)
                .is_none()
        );
    }

    #[test]
    fn unprojection_inverts_projection() {
        let face = kuchipaku_morph::synthetic::grid_face(400, 2, 0.5, 1).expect("face");
        let rect = Rect::from_min_size(pos2(10.0, 20.0), Vec2::new(400.0, 300.0));
        let cam = Orbit {
            yaw: 0.4,
            ..Default::default()
        };
        let pr = Projector::new(&face, cam, rect);
        let p = face.base_positions()[210];
        let d = pr
            .unproject_xy(p, Vec2::new(5.0, -3.0))
            .expect("invertible");
        let moved = pr
            .project([p[0] + d[0], p[1] + d[1], p[2]])
            .expect("in front");
        let s0 = pr.project(p).expect("in front");
        assert!(((moved - s0) - Vec2::new(5.0, -3.0)).length() < 0.1);
    }
}
