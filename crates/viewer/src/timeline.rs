//! The timeline: a time ruler and stacked lanes — waveform, phones, α per mouth shape, and the
//! editable γ and β_j curves — sharing one zoomable, pannable time axis and a playhead.
//!
//! *Over 800 lines on purpose: every lane shares the one time axis, hit-testing and key gestures
//! below; splitting the lanes would spread one interaction model over several files.*
//!
//! Gestures (shown in the help panel): click a key to select it (Shift/Ctrl adds), drag keys to
//! move them (snapping to frame centres unless Alt is held), double-click an empty spot to add a
//! key there, right-click a key for its interpolation, drag on an empty spot to box-select,
//! drag the ruler to scrub, Ctrl+wheel to zoom, Shift+wheel or middle-drag to pan.

use crate::edit::{self, CurveId, KeyRef, Selection};
use crate::source::Phone;
use crate::spectrogram::{self, Spectrogram};
use crate::theme;
use crate::waveform::Waveform;
use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Shape, Stroke, StrokeKind, Ui, Vec2, pos2};
use kuchipaku_analysis::Track;
use kuchipaku_morph::{Interp, Scene};

/// Width of the lane headers on the left.
pub const HEADER_W: f32 = 120.0;
const RULER_H: f32 = 20.0;
const KEY_R: f32 = 5.0;

/// Colours of the mouth shapes, in track column order (a i u e o m_b_p).
pub const SHAPE_COLORS: [Color32; 6] = theme::SHAPES;

/// What the timeline shows: borrowed from the app each frame.
pub struct TimelineInput<'a> {
    pub scene: &'a mut Scene,
    pub track: Option<&'a Track>,
    /// The waveform with the audio's generation (for the texture cache).
    pub waveform: Option<(&'a Waveform, u64)>,
    /// The spectrogram lane, when shown, with the audio's generation (for the texture cache).
    pub spectrogram: Option<(&'a Spectrogram, u64)>,
    pub phones: &'a [Phone],
    pub playhead: f64,
    pub duration: f64,
    pub fps: f64,
    pub snap: bool,
    pub loop_range: Option<(f64, f64)>,
}

/// What happened: a seek, and an edit to record in the history (with the scene before it).
#[derive(Default)]
pub struct TimelineOutput {
    pub seek: Option<f64>,
    pub edit: Option<(String, Scene)>,
}

struct KeyDrag {
    before: Scene,
    origin: Selection,
    start: Pos2,
    lane_h: f32,
    px_per_s: f32,
}

/// Zoom, pan, selection and the gesture in progress.
pub struct Timeline {
    /// Visible time range in seconds.
    pub(crate) view: (f64, f64),
    pub(crate) selection: Selection,
    /// The curve that `I` keys and whose lane is highlighted.
    pub(crate) active: CurveId,
    drag: Option<KeyDrag>,
    box_select: Option<(CurveId, Pos2)>,
    fitted_to: f64,
    last_axis: Option<Axis>,
    spec_texture: Option<(u64, egui::TextureHandle)>,
    wave_texture: Option<(u64, egui::TextureHandle)>,
    /// Where each curve lane was drawn last frame (for tests and tools driving the UI).
    pub(crate) curve_rects: Vec<(CurveId, Rect)>,
}

impl Default for Timeline {
    fn default() -> Self {
        Self {
            view: (0.0, 1.0),
            selection: Selection::new(),
            active: CurveId::Gamma,
            drag: None,
            box_select: None,
            fitted_to: -1.0,
            last_axis: None,
            spec_texture: None,
            wave_texture: None,
            curve_rects: Vec::new(),
        }
    }
}

/// Maps between time and x inside the lanes' area.
#[derive(Clone, Copy)]
struct Axis {
    x0: f32,
    w: f32,
    t0: f64,
    t1: f64,
}

impl Axis {
    fn x(&self, t: f64) -> f32 {
        self.x0 + ((t - self.t0) / (self.t1 - self.t0)) as f32 * self.w
    }
    fn t(&self, x: f32) -> f64 {
        self.t0 + f64::from((x - self.x0) / self.w) * (self.t1 - self.t0)
    }
    fn px_per_s(&self) -> f32 {
        self.w / (self.t1 - self.t0) as f32
    }
}

impl Timeline {
    /// The curve that `I` keys and whose lane is highlighted.
    pub fn active(&self) -> &CurveId {
        &self.active
    }

    /// Shows the whole clip.
    pub fn fit(&mut self, duration: f64) {
        let d = if duration > 0.0 { duration } else { 1.0 };
        self.view = (-0.02 * d, d * 1.02);
        self.fitted_to = duration;
    }

    /// Zooms by `factor` (> 1 zooms in) around time `at`.
    pub fn zoom(&mut self, factor: f64, at: f64) {
        let (t0, t1) = self.view;
        let f = factor.clamp(0.05, 20.0);
        let span = ((t1 - t0) / f).clamp(0.05, 3600.0);
        let u = if t1 > t0 { (at - t0) / (t1 - t0) } else { 0.5 };
        self.view = (at - u * span, at - u * span + span);
    }

    pub fn pan(&mut self, dt: f64) {
        self.view = (self.view.0 + dt, self.view.1 + dt);
    }

    /// Screen x of time `t` as last drawn.
    pub fn x_of(&self, t: f64) -> Option<f32> {
        self.last_axis.map(|a| a.x(t))
    }

    /// The rectangle of a curve's lane as last drawn.
    pub fn lane_rect(&self, id: &CurveId) -> Option<Rect> {
        self.curve_rects
            .iter()
            .find(|(c, _)| c == id)
            .map(|(_, r)| *r)
    }

    /// Screen position of a key as last drawn.
    pub fn key_pos(&self, scene: &Scene, k: &KeyRef) -> Option<Pos2> {
        let rect = self.lane_rect(&k.curve)?;
        let key = edit::curve(scene, &k.curve)?.keys.get(k.index)?;
        let (lo, hi) = k.curve.range();
        let y = rect.bottom()
            - 3.0
            - (key.value.clamp(lo, hi) - lo) / (hi - lo) * (rect.height() - 6.0);
        Some(pos2(self.x_of(key.t)?, y))
    }

    /// Adds a key on the active curve at `t` with the curve's current value there.
    pub fn insert_at(
        &mut self,
        scene: &mut Scene,
        t: f64,
        fps: Option<f64>,
    ) -> Option<(String, Scene)> {
        let before = scene.clone();
        let t = fps.map_or(t, |f| edit::snap_to_frame(t, f));
        let value = edit::curve(scene, &self.active).map_or(0.0, |c| c.eval(t));
        let r = edit::insert_key(scene, &self.active, t, value, Interp::Linear);
        self.selection = [r].into_iter().collect();
        Some((format!("Insert key on {}", self.active.label()), before))
    }

    /// Deletes the selected keys.
    pub fn delete_selected(&mut self, scene: &mut Scene) -> Option<(String, Scene)> {
        if self.selection.is_empty() {
            return None;
        }
        let before = scene.clone();
        let n = edit::delete_keys(scene, &self.selection);
        self.selection.clear();
        (n > 0).then(|| {
            (
                format!("Delete {n} key{}", if n == 1 { "" } else { "s" }),
                before,
            )
        })
    }

    /// Draws the timeline into `ui` and handles its gestures.
    pub fn show(&mut self, ui: &mut Ui, mut input: TimelineInput<'_>) -> TimelineOutput {
        let mut out = TimelineOutput::default();
        if (self.fitted_to - input.duration).abs() > 1e-9 {
            self.fit(input.duration);
        }
        edit::prune(input.scene, &mut self.selection);

        let full = ui.available_rect_before_wrap();
        let axis = Axis {
            x0: full.left() + HEADER_W,
            w: (full.width() - HEADER_W).max(10.0),
            t0: self.view.0,
            t1: self.view.1.max(self.view.0 + 1e-3),
        };
        self.handle_zoom_pan(ui, full, axis);
        self.last_axis = Some(axis);
        self.curve_rects.clear();

        // Ruler.
        let ruler = Rect::from_min_size(pos2(axis.x0, full.top()), Vec2::new(axis.w, RULER_H));
        let r = ui.interact(ruler, ui.scope_id().with("ruler"), Sense::click_and_drag());
        if (r.clicked() || r.dragged())
            && let Some(p) = r.interact_pointer_pos()
        {
            out.seek = Some(axis.t(p.x).clamp(0.0, input.duration));
        }
        let r = r.on_hover_text("Click or drag to scrub");
        draw_ruler(ui, ruler, axis, input.fps);
        let _ = r;

        // Lanes.
        let mut lanes: Vec<(Lane, f32)> = vec![(Lane::Wave, 56.0)];
        if input.spectrogram.is_some() {
            lanes.push((Lane::Spectrogram, 90.0));
        }
        lanes.push((Lane::Phones, 22.0));
        if input.track.is_some() {
            lanes.push((Lane::Alpha, 56.0));
        }
        lanes.push((Lane::Curve(CurveId::Gamma), 64.0));
        let emotions: Vec<String> = input.scene.emotions.keys().cloned().collect();
        for e in emotions {
            lanes.push((Lane::Curve(CurveId::Emotion(e)), 46.0));
        }
        let tweaks: Vec<String> = input.scene.target_tweaks.keys().cloned().collect();
        for t in tweaks {
            lanes.push((Lane::Curve(CurveId::Target(t)), 46.0));
        }
        let mut y = ruler.bottom() + 2.0;
        let painter = ui.painter_at(full);
        for (lane, h) in &lanes {
            let rect = Rect::from_min_size(pos2(axis.x0, y), Vec2::new(axis.w, *h));
            let header = Rect::from_min_size(pos2(full.left(), y), Vec2::new(HEADER_W - 4.0, *h));
            let active = matches!(lane, Lane::Curve(id) if *id == self.active);
            if let Lane::Curve(id) = lane {
                self.curve_rects.push((id.clone(), rect));
            }
            painter.rect_filled(
                header,
                2.0,
                if active {
                    theme::LANE_HEADER_ACTIVE
                } else {
                    theme::LANE_HEADER
                },
            );
            // No fill of its own: the panel's (gray 27) is indistinguishable from a lane fill,
            // and on a software rasteriser a second coat over every lane costs frame rate.
            self.draw_lane(ui, &painter, lane, rect, header, axis, &mut input, &mut out);
            y += h + 2.0;
        }
        let lanes_bottom = y;

        // Loop range and playhead over everything.
        let area = Rect::from_x_y_ranges(axis.x0..=axis.x0 + axis.w, full.top()..=lanes_bottom);
        let painter = ui.painter_at(area);
        if let Some((a, b)) = input.loop_range {
            let lr =
                Rect::from_x_y_ranges(axis.x(a)..=axis.x(b), full.top()..=full.top() + RULER_H);
            painter.rect_filled(lr, 0.0, theme::LOOP_RANGE);
        }
        let x = axis.x(input.playhead);
        painter.vline(
            x,
            full.top()..=lanes_bottom,
            Stroke::new(1.5, theme::PLAYHEAD),
        );
        painter.add(Shape::convex_polygon(
            vec![
                pos2(x - 6.0, full.top()),
                pos2(x + 6.0, full.top()),
                pos2(x, full.top() + 9.0),
            ],
            theme::PLAYHEAD,
            Stroke::NONE,
        ));
        ui.allocate_rect(
            Rect::from_min_max(full.min, pos2(full.right(), lanes_bottom)),
            Sense::hover(),
        );
        out
    }

    fn handle_zoom_pan(&mut self, ui: &Ui, full: Rect, axis: Axis) {
        let Some(hover) = ui.input(|i| i.pointer.hover_pos()) else {
            return;
        };
        if !full.contains(hover) {
            return;
        }
        let (zoom, scroll, middle, shift) = ui.input(|i| {
            (
                i.zoom_delta(),
                i.smooth_scroll_delta,
                i.pointer.middle_down().then(|| i.pointer.delta()),
                i.modifiers.shift,
            )
        });
        if (zoom - 1.0).abs() > 1e-4 {
            self.zoom(f64::from(zoom), axis.t(hover.x));
        }
        let dx = if shift { scroll.x + scroll.y } else { scroll.x };
        if dx.abs() > 0.0 {
            self.pan(-f64::from(dx / axis.px_per_s()));
        }
        if let Some(d) = middle {
            self.pan(-f64::from(d.x / axis.px_per_s()));
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn draw_lane(
        &mut self,
        ui: &mut Ui,
        painter: &egui::Painter,
        lane: &Lane,
        rect: Rect,
        header: Rect,
        axis: Axis,
        input: &mut TimelineInput<'_>,
        out: &mut TimelineOutput,
    ) {
        let font = FontId::proportional(12.0);
        let text = theme::HEADER_TEXT;
        let hp = header.left_top() + Vec2::new(6.0, 4.0);
        let clip = painter.with_clip_rect(rect);
        match lane {
            Lane::Wave => {
                painter.text(hp, Align2::LEFT_TOP, "Audio", font, text);
                if let Some((w, generation)) = input.waveform {
                    if self
                        .wave_texture
                        .as_ref()
                        .is_none_or(|(g, _)| *g != generation)
                    {
                        let img = w.image(128, theme::WAVEFORM);
                        let img = fit_texture(img, ui.ctx().input(|i| i.max_texture_side));
                        let tex = ui.ctx().load_texture(
                            "kuchipaku-waveform",
                            img,
                            egui::TextureOptions::LINEAR,
                        );
                        self.wave_texture = Some((generation, tex));
                    }
                    let d = w.duration();
                    let a = axis.t(rect.left()).max(0.0);
                    let b = axis.t(rect.right()).min(d);
                    if let Some((_, tex)) = &self.wave_texture
                        && b > a
                    {
                        let r = Rect::from_x_y_ranges(axis.x(a)..=axis.x(b), rect.y_range());
                        let uv = Rect::from_x_y_ranges((a / d) as f32..=(b / d) as f32, 0.0..=1.0);
                        clip.image(tex.id(), r, uv, Color32::WHITE);
                    }
                } else {
                    clip.text(
                        rect.center(),
                        Align2::CENTER_CENTER,
                        "no audio",
                        FontId::proportional(12.0),
                        Color32::GRAY,
                    );
                }
            }
            Lane::Spectrogram => {
                painter.text(hp, Align2::LEFT_TOP, "Spectrogram", font, text);
                painter.text(
                    hp + Vec2::new(0.0, 16.0),
                    Align2::LEFT_TOP,
                    "0-5 kHz, F1 F2 F3",
                    FontId::proportional(11.0),
                    theme::LANE_NOTE,
                );
                let Some((spec, generation)) = input.spectrogram else {
                    return;
                };
                if self
                    .spec_texture
                    .as_ref()
                    .is_none_or(|(g, _)| *g != generation)
                {
                    let img =
                        fit_texture(spec.image.clone(), ui.ctx().input(|i| i.max_texture_side));
                    let tex = ui.ctx().load_texture(
                        "kuchipaku-spectrogram",
                        img,
                        egui::TextureOptions::LINEAR,
                    );
                    self.spec_texture = Some((generation, tex));
                }
                if let Some((_, tex)) = &self.spec_texture
                    && spec.duration > 0.0
                {
                    let a = axis.t(rect.left()).max(0.0);
                    let b = axis.t(rect.right()).min(spec.duration);
                    if b > a {
                        let r = Rect::from_x_y_ranges(axis.x(a)..=axis.x(b), rect.y_range());
                        let uv = Rect::from_x_y_ranges(
                            (a / spec.duration) as f32..=(b / spec.duration) as f32,
                            0.0..=1.0,
                        );
                        clip.image(tex.id(), r, uv, Color32::WHITE);
                    }
                }
                let colors = theme::FORMANTS;
                for (t, f) in &spec.formants {
                    let x = axis.x(*t);
                    if x < rect.left() || x > rect.right() {
                        continue;
                    }
                    for (k, hz) in f.iter().enumerate() {
                        if let Some(hz) = hz {
                            let y = rect.bottom()
                                - (f64::from(*hz) / spectrogram::MAX_HZ) as f32 * rect.height();
                            if y >= rect.top() {
                                clip.circle_filled(pos2(x, y), 1.3, colors[k]);
                            }
                        }
                    }
                }
            }
            Lane::Phones => {
                painter.text(hp, Align2::LEFT_TOP, "Phones", font, text);
                for p in input.phones {
                    let (a, b) = (axis.x(p.start), axis.x(p.end));
                    if b < rect.left() || a > rect.right() {
                        continue;
                    }
                    let r =
                        Rect::from_x_y_ranges(a..=b, rect.y_range()).shrink2(Vec2::new(0.5, 1.0));
                    let fill = phone_color(&p.label);
                    clip.rect_filled(r, 2.0, fill);
                    if r.width() > 10.0 {
                        clip.text(
                            r.center(),
                            Align2::CENTER_CENTER,
                            &p.label,
                            FontId::monospace(11.0),
                            Color32::BLACK,
                        );
                    }
                }
            }
            Lane::Alpha => {
                painter.text(hp, Align2::LEFT_TOP, "α shapes", font.clone(), text);
                let Some(track) = input.track else { return };
                // Legend: shape names in their colours.
                let mut lx = hp.x;
                for (i, s) in track.shapes.iter().enumerate() {
                    let c = SHAPE_COLORS[i % SHAPE_COLORS.len()];
                    let r = painter.text(
                        pos2(lx, hp.y + 18.0),
                        Align2::LEFT_TOP,
                        s,
                        FontId::proportional(11.0),
                        c,
                    );
                    lx = r.right() + 5.0;
                }
                let n = track.len();
                if n == 0 {
                    return;
                }
                let f0 = track.frame_at(axis.t(rect.left()));
                let f1 = (track.frame_at(axis.t(rect.right())) + 1).min(n - 1);
                for (si, _) in track.shapes.iter().enumerate() {
                    let pts: Vec<Pos2> = (f0..=f1)
                        .map(|f| {
                            let v = track.weights[f].get(si).copied().unwrap_or(0.0);
                            pos2(
                                axis.x(track.time(f)),
                                rect.bottom() - 2.0 - v * (rect.height() - 4.0),
                            )
                        })
                        .collect();
                    clip.add(Shape::line(
                        pts,
                        Stroke::new(1.3, SHAPE_COLORS[si % SHAPE_COLORS.len()]),
                    ));
                }
            }
            Lane::Curve(id) => {
                self.curve_lane(ui, painter, &clip, id, rect, header, axis, input, out);
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn curve_lane(
        &mut self,
        ui: &mut Ui,
        painter: &egui::Painter,
        clip: &egui::Painter,
        id: &CurveId,
        rect: Rect,
        header: Rect,
        axis: Axis,
        input: &mut TimelineInput<'_>,
        out: &mut TimelineOutput,
    ) {
        let (lo, hi) = id.range();
        let vy = |v: f32| rect.bottom() - 3.0 - (v - lo) / (hi - lo) * (rect.height() - 6.0);
        let yv = |y: f32| lo + (rect.bottom() - 3.0 - y) / (rect.height() - 6.0) * (hi - lo);
        let hp = header.left_top() + Vec2::new(6.0, 4.0);
        let value_now = edit::curve(input.scene, id).map_or(0.0, |c| c.eval(input.playhead));
        painter.text(
            hp,
            Align2::LEFT_TOP,
            id.label(),
            FontId::proportional(12.0),
            theme::LANE_TEXT,
        );
        painter.text(
            hp + Vec2::new(0.0, 16.0),
            Align2::LEFT_TOP,
            format!("{value_now:.2}"),
            FontId::monospace(11.0),
            theme::LANE_VALUE,
        );
        let hr = ui.interact(header, ui.scope_id().with(("hdr", id)), Sense::click());
        if hr.clicked() {
            self.active = id.clone();
        }
        hr.on_hover_text("Click to make this the curve that I (insert key) keys");

        // Guides at the range ends and 1.
        for v in [lo, 1.0, hi] {
            clip.hline(
                rect.x_range(),
                vy(v),
                Stroke::new(
                    1.0,
                    if v == 1.0 {
                        theme::GRID_ONE
                    } else {
                        theme::GRID
                    },
                ),
            );
        }
        let curve = edit::curve(input.scene, id).cloned().unwrap_or_default();
        let color = match id {
            CurveId::Gamma => theme::GAMMA,
            CurveId::Emotion(_) => theme::EMOTION,
            CurveId::Target(_) => theme::TARGET_TWEAK,
        };
        let mut pts = Vec::with_capacity(rect.width() as usize + 1);
        let mut x = rect.left();
        while x <= rect.right() {
            pts.push(pos2(x, vy(curve.eval(axis.t(x)).clamp(lo, hi))));
            // Every 3 px is smooth to the eye and keeps the renderer's triangle count down.
            x += 3.0;
        }
        clip.add(Shape::line(pts, Stroke::new(1.8, color)));

        // Interaction on the lane body.
        let resp = ui.interact(
            rect,
            ui.scope_id().with(("lane", id)),
            Sense::click_and_drag(),
        );
        let pointer = resp.interact_pointer_pos().or(resp.hover_pos());
        let hit = |p: Pos2| -> Option<usize> {
            curve
                .keys
                .iter()
                .enumerate()
                .map(|(i, k)| (i, pos2(axis.x(k.t), vy(k.value.clamp(lo, hi))).distance(p)))
                .filter(|(_, d)| *d <= KEY_R + 3.0)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(i, _)| i)
        };
        let mods = ui.input(|i| i.modifiers);
        let additive = mods.shift || mods.command;
        let snap = (input.snap && !mods.alt).then_some(input.fps);

        if resp.drag_started_by(egui::PointerButton::Primary)
            && let Some(start) = ui.input(|i| i.pointer.press_origin())
        {
            self.active = id.clone();
            if let Some(i) = hit(start) {
                let k = KeyRef {
                    curve: id.clone(),
                    index: i,
                };
                if !self.selection.contains(&k) {
                    if !additive {
                        self.selection.clear();
                    }
                    self.selection.insert(k);
                }
                self.drag = Some(KeyDrag {
                    before: input.scene.clone(),
                    origin: self.selection.clone(),
                    start,
                    lane_h: rect.height() - 6.0,
                    px_per_s: axis.px_per_s(),
                });
            } else {
                self.box_select = Some((id.clone(), start));
            }
        }
        if let Some(drag) = &self.drag
            && resp.dragged_by(egui::PointerButton::Primary)
            && let Some(p) = pointer
        {
            let d = p - drag.start;
            let (scene, sel) = edit::move_keys(
                &drag.before,
                &drag.origin,
                f64::from(d.x / drag.px_per_s),
                -d.y / drag.lane_h,
                snap,
            );
            *input.scene = scene;
            self.selection = sel;
        }
        if resp.drag_stopped()
            && let Some(drag) = self.drag.take()
            && *input.scene != drag.before
        {
            let n = drag.origin.len();
            out.edit = Some((
                format!("Move {n} key{}", if n == 1 { "" } else { "s" }),
                drag.before,
            ));
        }
        if let Some((bid, start)) = &self.box_select
            && bid == id
        {
            if let Some(p) = pointer {
                let r = Rect::from_two_pos(*start, p);
                clip.rect_filled(r, 0.0, theme::BOX_SELECT_FILL);
                clip.rect_stroke(
                    r,
                    0.0,
                    Stroke::new(1.0, theme::BOX_SELECT_STROKE),
                    StrokeKind::Inside,
                );
                if resp.drag_stopped() {
                    if !additive {
                        self.selection.clear();
                    }
                    for (i, k) in curve.keys.iter().enumerate() {
                        if r.contains(pos2(axis.x(k.t), vy(k.value.clamp(lo, hi)))) {
                            self.selection.insert(KeyRef {
                                curve: id.clone(),
                                index: i,
                            });
                        }
                    }
                    self.box_select = None;
                }
            }
            if !resp.dragged() && !resp.drag_stopped() {
                self.box_select = None;
            }
        }
        if resp.clicked()
            && let Some(p) = pointer
        {
            self.active = id.clone();
            match hit(p) {
                Some(i) => {
                    let k = KeyRef {
                        curve: id.clone(),
                        index: i,
                    };
                    if additive {
                        if !self.selection.remove(&k) {
                            self.selection.insert(k);
                        }
                    } else {
                        self.selection = [k].into_iter().collect();
                    }
                }
                None => {
                    if !additive {
                        self.selection.clear();
                    }
                    out.seek = Some(axis.t(p.x).clamp(0.0, input.duration));
                }
            }
        }
        if resp.double_clicked()
            && let Some(p) = pointer
            && hit(p).is_none()
        {
            let before = input.scene.clone();
            let mut t = axis.t(p.x).max(0.0);
            if let Some(fps) = snap {
                t = edit::snap_to_frame(t, fps);
            }
            let r = edit::insert_key(input.scene, id, t, yv(p.y).clamp(lo, hi), Interp::Linear);
            self.selection = [r].into_iter().collect();
            out.edit = Some((format!("Add key on {}", id.label()), before));
        }
        if resp.secondary_clicked()
            && let Some(p) = pointer
            && let Some(i) = hit(p)
        {
            let k = KeyRef {
                curve: id.clone(),
                index: i,
            };
            if !self.selection.contains(&k) {
                self.selection = [k].into_iter().collect();
            }
        }
        resp.context_menu(|ui| {
            if self.selection.is_empty() {
                ui.label("No key selected");
                return;
            }
            ui.label(format!("{} key(s)", self.selection.len()));
            for (name, interp) in [
                ("Step", Interp::Step),
                ("Linear", Interp::Linear),
                ("Smooth", Interp::Smooth),
            ] {
                if ui.button(name).clicked() {
                    let before = input.scene.clone();
                    edit::set_interp(input.scene, &self.selection, interp);
                    out.edit = Some((format!("Set interpolation {name}"), before));
                    ui.close();
                }
            }
            if ui.button("Delete  (Del)").clicked() {
                out.edit = self.delete_selected(input.scene);
                ui.close();
            }
        });

        // Keys on top.
        let curve = edit::curve(input.scene, id).cloned().unwrap_or_default();
        for (i, k) in curve.keys.iter().enumerate() {
            let c = pos2(axis.x(k.t), vy(k.value.clamp(lo, hi)));
            let sel = self.selection.contains(&KeyRef {
                curve: id.clone(),
                index: i,
            });
            let fill = if sel { theme::KEY_SELECTED } else { theme::KEY };
            let r = KEY_R;
            let shape = match k.interp {
                Interp::Step => vec![
                    c + Vec2::new(-r, -r),
                    c + Vec2::new(r, -r),
                    c + Vec2::new(r, r),
                    c + Vec2::new(-r, r),
                ],
                Interp::Linear => vec![
                    c + Vec2::new(0.0, -r - 1.0),
                    c + Vec2::new(r + 1.0, 0.0),
                    c + Vec2::new(0.0, r + 1.0),
                    c + Vec2::new(-r - 1.0, 0.0),
                ],
                Interp::Smooth => (0..10)
                    .map(|j| {
                        let a = j as f32 / 10.0 * std::f32::consts::TAU;
                        c + Vec2::new(a.cos(), a.sin()) * r
                    })
                    .collect(),
            };
            clip.add(Shape::convex_polygon(
                shape,
                fill,
                Stroke::new(1.0, Color32::BLACK),
            ));
        }
    }
}

#[derive(Debug, Clone)]
enum Lane {
    Wave,
    Spectrogram,
    Phones,
    Alpha,
    Curve(CurveId),
}

/// Shrinks an image to the renderer's largest texture side (egui refuses bigger ones), picking
/// columns and rows evenly: these images are only ever drawn smaller than they are.
pub fn fit_texture(img: egui::ColorImage, max_side: usize) -> egui::ColorImage {
    let [w, h] = img.size;
    let max_side = max_side.max(1);
    if w <= max_side && h <= max_side {
        return img;
    }
    let (nw, nh) = (w.min(max_side), h.min(max_side));
    let mut pixels = Vec::with_capacity(nw * nh);
    for y in 0..nh {
        let sy = y * h / nh;
        for x in 0..nw {
            pixels.push(img.pixels[sy * w + x * w / nw]);
        }
    }
    egui::ColorImage::new([nw, nh], pixels)
}

fn phone_color(label: &str) -> Color32 {
    let base = label.trim_end_matches(':').to_ascii_lowercase();
    match base.as_str() {
        "a" => SHAPE_COLORS[0],
        "i" => SHAPE_COLORS[1],
        "u" => SHAPE_COLORS[2],
        "e" => SHAPE_COLORS[3],
        "o" => SHAPE_COLORS[4],
        "m" | "b" | "p" | "my" | "by" | "py" => theme::PHONE_CLOSURE,
        "sil" | "silb" | "sile" | "sp" | "pau" | "" => theme::PHONE_SILENCE,
        _ => theme::PHONE_OTHER,
    }
}

fn draw_ruler(ui: &Ui, rect: Rect, axis: Axis, fps: f64) {
    let p = ui.painter_at(rect);
    p.rect_filled(rect, 0.0, theme::RULER_BACK);
    let span = axis.t1 - axis.t0;
    // A tick step giving labels about 80 px apart.
    let target = span * 80.0 / f64::from(axis.w);
    let step = [
        0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 30.0, 60.0,
    ]
    .into_iter()
    .find(|s| *s >= target)
    .unwrap_or(120.0);
    let mut t = (axis.t0 / step).floor() * step;
    while t <= axis.t1 {
        let x = axis.x(t);
        p.vline(x, rect.y_range(), Stroke::new(1.0, theme::RULER_TICK));
        if t >= -1e-9 {
            p.text(
                pos2(x + 3.0, rect.top() + 3.0),
                Align2::LEFT_TOP,
                format!("{t:.2}s"),
                FontId::monospace(10.0),
                theme::RULER_TEXT,
            );
        }
        t += step;
    }
    // Frame ticks when frames are at least 6 px apart.
    if fps > 0.0 && f64::from(axis.px_per_s()) / fps >= 6.0 {
        let mut f = (axis.t0 * fps).floor().max(0.0);
        while f / fps <= axis.t1 {
            let x = axis.x(f / fps);
            p.vline(
                x,
                rect.bottom() - 4.0..=rect.bottom(),
                Stroke::new(1.0, theme::RULER_FRAME_TICK),
            );
            f += 1.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn textures_fit_the_renderer() {
        let img = egui::ColorImage::new([5000, 10], vec![Color32::RED; 50_000]);
        let fitted = fit_texture(img, 2048);
        assert_eq!(fitted.size, [2048, 10]);
        assert_eq!(fitted.pixels.len(), 2048 * 10);
        let small = egui::ColorImage::new([3, 3], vec![Color32::RED; 9]);
        assert_eq!(fit_texture(small, 2048).size, [3, 3]);
    }
}
