//! The face view: the morphed face at the playhead, with an orbit camera (drag to orbit, wheel to
//! zoom, double-click or Reset to frame it again). Without a GPU face (no face file, no wgpu) a
//! flat diagram of the mouth, brows and eyes is drawn from the same target weights, so the
//! composition is still visible.

use crate::control_mode::{self, ControlFrame, Projector};
use crate::face_render::{self, FaceCallback, SharedStatus};
use crate::theme;
use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Shape, Stroke, Ui, Vec2, pos2};
use kuchipaku_morph::{Camera, Face};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The view's orbit around the face: [`Camera::orbit`] of the face's bounds. The default is
/// the front view `kuchipaku render` uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// Radians around the vertical axis (0 = looking at the face's front, +Z).
    pub yaw: f32,
    pub pitch: f32,
    /// > 1 moves closer (as `kuchipaku render --zoom`).
    pub zoom: f32,
}

impl Default for Orbit {
    fn default() -> Self {
        Self {
            yaw: 0.0,
            pitch: 0.0,
            zoom: 1.0,
        }
    }
}

impl Orbit {
    pub fn camera(&self, face: &Face) -> Camera {
        Camera::orbit(&face.bounds, self.yaw, self.pitch, self.zoom)
    }
}

/// Camera and GPU status of the face view.
#[derive(Default)]
pub struct FaceView {
    pub(crate) camera: Orbit,
    pub(crate) status: SharedStatus,
    /// Control points on screen as last drawn (`None`: behind the camera).
    pub(crate) points: Vec<Option<Pos2>>,
    /// The control point being dragged, its mesh position when the drag began, and the last
    /// move (the pointer's press origin is gone on the frame it is released).
    point_drag: Option<(usize, [f32; 3], [f32; 2])>,
}

/// Hit radius of a control handle, in points.
const HANDLE_RADIUS: f32 = 9.0;

/// A control point dragged in the face view: `delta` is the mesh-space x/y move since the drag
/// began; `finished` on the frame the button is released.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointDrag {
    pub point: usize,
    pub delta: [f32; 2],
    pub finished: bool,
}

/// What the face view draws this frame.
pub struct FaceInput<'a> {
    /// The face and its generation (bumped whenever it is reloaded).
    pub face: Option<(&'a Arc<Face>, u64)>,
    /// The wgpu render state the face renderer was installed in, if any.
    pub render_state: Option<&'a egui_wgpu::RenderState>,
    /// Target weights by name (composed at the playhead).
    pub weights: &'a BTreeMap<String, f32>,
    pub caption: String,
    /// Control-point offsets to render, if any.
    pub control: Option<ControlFrame>,
    /// Whether to draw the control handles and let them be dragged.
    pub handles: bool,
    /// Resolution of the face render relative to the view's pixels (upscaled when drawn).
    pub resolution: f32,
}

impl FaceView {
    /// The camera the face is seen from (exports use it too).
    pub fn camera(&self) -> Orbit {
        self.camera
    }

    /// Where each control point was drawn last frame, in screen points (`None`: behind the
    /// face or off screen).
    pub fn points(&self) -> &[Option<Pos2>] {
        &self.points
    }

    /// Draws the view; returns the control-point drag of this frame, if any.
    pub fn show(&mut self, ui: &mut Ui, input: FaceInput<'_>) -> Option<PointDrag> {
        let rect = ui.available_rect_before_wrap();
        let resp = ui.allocate_rect(rect, Sense::click_and_drag());
        // Control points in mesh space and on screen, from last frame's camera (what the user
        // sees and grabs).
        let handles = match (&input.control, input.face) {
            (Some(c), Some((face, _))) if input.handles => {
                let weights: Vec<f32> = face
                    .target_names()
                    .iter()
                    .map(|n| input.weights.get(n).copied().unwrap_or(0.0))
                    .collect();
                let mesh = control_mode::point_positions(face, &c.rig, &weights, &c.offsets);
                Some((Projector::new(face, self.camera, rect), mesh))
            }
            _ => None,
        };
        let mut out = None;
        if let Some((proj, mesh)) = &handles {
            if resp.drag_started_by(egui::PointerButton::Primary)
                && let Some(press) = ui.input(|i| i.pointer.press_origin())
            {
                self.point_drag = mesh
                    .iter()
                    .enumerate()
                    .filter_map(|(j, p)| Some((j, proj.project(*p)?.distance(press), *p)))
                    .filter(|(_, d, _)| *d <= HANDLE_RADIUS)
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(j, _, p)| (j, p, [0.0; 2]));
            }
            if let Some((j, start, last)) = self.point_drag {
                let total = ui.input(|i| {
                    i.pointer
                        .press_origin()
                        .zip(i.pointer.latest_pos())
                        .map(|(a, b)| b - a)
                });
                let finished = resp.drag_stopped() || !resp.dragged();
                let delta = total
                    .and_then(|d| proj.unproject_xy(start, d))
                    .unwrap_or(last);
                out = Some(PointDrag {
                    point: j,
                    delta,
                    finished,
                });
                self.point_drag = (!finished).then_some((j, start, delta));
            }
        } else {
            self.point_drag = None;
        }
        if self.point_drag.is_none()
            && out.is_none()
            && resp.dragged_by(egui::PointerButton::Primary)
        {
            let d = resp.drag_delta();
            self.camera.yaw -= d.x * 0.01;
            self.camera.pitch = (self.camera.pitch + d.y * 0.01).clamp(-1.4, 1.4);
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll.abs() > 0.0 {
                self.camera.zoom = (self.camera.zoom * (scroll * 0.002).exp()).clamp(0.2, 5.0);
            }
        }
        if resp.double_clicked() {
            self.camera = Orbit::default();
        }
        let painter = ui.painter_at(rect);
        let texture = |face: &Face| {
            let rs = input.render_state.filter(|_| !face.targets.is_empty())?;
            let ppp = ui.ctx().pixels_per_point() * input.resolution.clamp(0.1, 1.0);
            let size_px = [
                (rect.width() * ppp).round().clamp(1.0, 4096.0) as u32,
                (rect.height() * ppp).round().clamp(1.0, 4096.0) as u32,
            ];
            face_render::texture(rs, size_px)
        };
        match input.face.and_then(|(f, g)| Some((f, g, texture(f)?))) {
            Some((face, generation, texture)) => {
                let weights: Vec<f32> = face
                    .target_names()
                    .iter()
                    .map(|n| input.weights.get(n).copied().unwrap_or(0.0))
                    .collect();
                // The callback renders into the texture before egui's pass draws it.
                painter.add(egui_wgpu::Callback::new_paint_callback(
                    rect,
                    FaceCallback {
                        face: Arc::clone(face),
                        generation,
                        weights,
                        camera: self.camera.camera(face),
                        status: Arc::clone(&self.status),
                        control: input.control.clone(),
                    },
                ));
                let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
                painter.image(texture, rect, uv, Color32::WHITE);
            }
            None => {
                painter.rect_filled(rect, 0.0, theme::FACE_BACK);
                draw_diagram(&painter, rect, input.weights, self.camera.zoom);
            }
        }
        if let Some(e) = self.status.lock().ok().and_then(|s| s.error.clone()) {
            painter.text(
                rect.left_bottom() + Vec2::new(8.0, -8.0),
                Align2::LEFT_BOTTOM,
                format!("face renderer: {e}"),
                FontId::proportional(12.0),
                theme::FACE_ERROR,
            );
        }
        painter.text(
            rect.left_top() + Vec2::new(8.0, 6.0),
            Align2::LEFT_TOP,
            input.caption,
            FontId::monospace(12.0),
            theme::FACE_TEXT,
        );
        let mut top: Vec<(&String, &f32)> =
            input.weights.iter().filter(|(_, w)| **w > 0.01).collect();
        top.sort_by(|a, b| b.1.total_cmp(a.1));
        for (i, (name, w)) in top.iter().take(8).enumerate() {
            painter.text(
                rect.right_top() + Vec2::new(-8.0, 6.0 + 15.0 * i as f32),
                Align2::RIGHT_TOP,
                format!("{name} {w:.2}"),
                FontId::monospace(11.0),
                theme::FACE_TEXT_DIM,
            );
        }
        self.points.clear();
        if let Some((proj, mesh)) = &handles {
            let hover = ui.input(|i| i.pointer.hover_pos());
            for (j, p) in mesh.iter().enumerate() {
                let s = proj.project(*p);
                self.points.push(s);
                let Some(s) = s.filter(|s| rect.contains(*s)) else {
                    continue;
                };
                let active = out.is_some_and(|d| d.point == j)
                    || hover.is_some_and(|h| h.distance(s) <= HANDLE_RADIUS);
                let fill = if active {
                    theme::HANDLE_ACTIVE
                } else {
                    theme::HANDLE
                };
                painter.circle(s, 4.5, fill, Stroke::new(1.5, theme::HANDLE_OUTLINE));
            }
        }
        resp.on_hover_text(if handles.is_some() {
            "Drag a control point to key its offset at the playhead; drag elsewhere to orbit"
        } else {
            "Drag to orbit, wheel to zoom, double-click to reset the camera"
        });
        out
    }
}

/// The flat fallback: a face diagram driven by ARKit-style target names.
fn draw_diagram(p: &egui::Painter, rect: Rect, w: &BTreeMap<String, f32>, zoom: f32) {
    let g = |names: &[&str]| -> f32 {
        names
            .iter()
            .map(|n| w.get(*n).copied().unwrap_or(0.0))
            .fold(0.0, f32::max)
    };
    let c = rect.center();
    let s = rect.height().min(rect.width()) * 0.42 * zoom.clamp(0.2, 5.0);
    let skin = theme::SKETCH_SKIN;
    let dark = theme::SKETCH_DARK;
    let ellipse = |center: Pos2, rx: f32, ry: f32, n: usize| -> Vec<Pos2> {
        (0..n)
            .map(|i| {
                let a = i as f32 / n as f32 * std::f32::consts::TAU;
                center + Vec2::new(a.cos() * rx, a.sin() * ry)
            })
            .collect()
    };
    let jaw = g(&["jawOpen"]);
    p.add(Shape::convex_polygon(
        ellipse(
            c + Vec2::new(0.0, s * 0.05 + jaw * s * 0.08),
            s * 0.7,
            s * (0.95 + jaw * 0.08),
            48,
        ),
        skin,
        Stroke::new(1.0, theme::SKETCH_OUTLINE),
    ));
    // Eyes and brows.
    let blink = g(&["eyeBlink_L", "eyeBlink_R"]);
    let wide = g(&["eyeWide_L", "eyeWide_R"]);
    let squint = g(&["eyeSquint_L", "eyeSquint_R"]);
    let brow_up = g(&[
        "browInnerUp_L",
        "browInnerUp_R",
        "browOuterUp_L",
        "browOuterUp_R",
    ]);
    let brow_down = g(&["browDown_L", "browDown_R"]);
    for side in [-1.0f32, 1.0] {
        let e = c + Vec2::new(side * s * 0.28, -s * 0.22);
        let open = (0.09 * (1.0 - blink) * (1.0 - 0.5 * squint) + 0.05 * wide).max(0.005);
        p.add(Shape::convex_polygon(
            ellipse(e, s * 0.12, s * open, 24),
            Color32::WHITE,
            Stroke::new(1.0, dark),
        ));
        p.circle_filled(e, s * open.min(0.06), theme::SKETCH_EYE);
        let by = e.y - s * (0.17 + 0.08 * brow_up - 0.06 * brow_down);
        let tilt = side * s * 0.04 * (brow_down - brow_up);
        p.line_segment(
            [
                pos2(e.x - s * 0.13, by - tilt * side.signum()),
                pos2(e.x + s * 0.13, by + tilt * side.signum()),
            ],
            Stroke::new(s * 0.03, theme::SKETCH_BROW),
        );
    }
    // Mouth.
    let smile = g(&["mouthSmile_L", "mouthSmile_R"]);
    let frown = g(&["mouthFrown_L", "mouthFrown_R"]);
    let stretch = g(&["mouthStretch_L", "mouthStretch_R"]);
    let pucker = g(&["mouthPucker"]);
    let funnel = g(&["mouthFunnel"]);
    let press = g(&["mouthPress_L", "mouthPress_R"]);
    let lower = g(&["mouthLowerDown_L", "mouthLowerDown_R"]);
    let upper = g(&["mouthUpperUp_L", "mouthUpperUp_R"]);
    let mc = c + Vec2::new(0.0, s * (0.42 + jaw * 0.08));
    let half_w = s * (0.22 + 0.1 * stretch + 0.06 * smile - 0.1 * pucker - 0.06 * funnel).max(0.05);
    let open_dn = s * (0.02 + 0.32 * jaw + 0.08 * lower) * (1.0 - 0.8 * press);
    let open_up = s * (0.01 + 0.06 * upper + 0.04 * funnel) * (1.0 - 0.8 * press);
    let corner = s * 0.06 * (frown - smile);
    let n = 24;
    let mut pts = Vec::with_capacity(2 * n);
    for i in 0..=n {
        let u = i as f32 / n as f32 * 2.0 - 1.0;
        let bulge = 1.0 - u * u;
        pts.push(mc + Vec2::new(u * half_w, -open_up * bulge + corner * u * u));
    }
    for i in (0..n).map(|i| n - i) {
        let u = i as f32 / n as f32 * 2.0 - 1.0;
        let bulge = 1.0 - u * u;
        pts.push(mc + Vec2::new(u * half_w, open_dn * bulge + corner * u * u));
    }
    p.add(Shape::closed_line(
        pts.clone(),
        Stroke::new(s * 0.035, theme::SKETCH_LIPS),
    ));
    p.add(Shape::Path(egui::epaint::PathShape {
        points: pts,
        closed: true,
        fill: theme::SKETCH_MOUTH,
        stroke: egui::epaint::PathStroke::NONE,
    }));
    p.text(
        rect.center_bottom() + Vec2::new(0.0, -6.0),
        Align2::CENTER_BOTTOM,
        "diagram view (no GPU face loaded)",
        FontId::proportional(11.0),
        theme::SKETCH_LABEL,
    );
}
