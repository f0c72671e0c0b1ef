//! What the viewer's UI tests share: the test data, a saved line in a temp folder, a harness
//! that renders with wgpu (lavapipe in CI), pointer gestures and an image comparison. Each test
//! binary uses part of it.
#![allow(dead_code)]

use egui::{Modifiers, Pos2, Vec2};
use egui_kittest::Harness;
use egui_kittest::wgpu::{WgpuTestRenderer, create_render_state, default_wgpu_setup};
use kuchipaku_viewer::playback::{MockTime, Playback};
use kuchipaku_viewer::{AppConfig, Project, ViewerApp};
use std::path::{Path, PathBuf};

/// A file of `tests/data`.
pub fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The bundled face.
pub fn face_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/face/ict_face_arkit.glb")
}

/// A saved project in a temp folder, and the clock its viewer runs on.
pub struct Fixture {
    pub dir: tempfile::TempDir,
    pub project: PathBuf,
    pub clock: MockTime,
}

/// What the fixture's project holds beside the sample line's audio and mapping.
#[derive(Debug, Clone, Copy)]
pub struct Line {
    /// The sample's Julius alignment.
    pub alignment: bool,
    /// The bundled face.
    pub face: bool,
}

/// The sample line (`spk1_s01`) at 60 fps, its files copied beside the project.
pub fn fixture(line: Line) -> Fixture {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut files = vec!["spk1_s01.wav", "ict_face_arkit.mapping.json"];
    if line.alignment {
        files.push("spk1_s01.julius.lab");
    }
    for f in files {
        std::fs::copy(data(f), dir.path().join(f)).expect("copy test data");
    }
    let project = dir.path().join("line.kuchipaku.json");
    let mut p = Project {
        audio: Some(dir.path().join("spk1_s01.wav")),
        alignment: line
            .alignment
            .then(|| dir.path().join("spk1_s01.julius.lab")),
        mapping: Some(dir.path().join("ict_face_arkit.mapping.json")),
        face: line.face.then(face_path),
        ..Project::default()
    };
    p.settings.fps = 60.0;
    p.save(&project).expect("save fixture project");
    Fixture {
        dir,
        project,
        clock: MockTime::default(),
    }
}

/// The viewer's start-up settings for `path`: the fixture's config folder and clock, no sound.
pub fn config(fx: &Fixture, path: &Path) -> AppConfig {
    AppConfig {
        path: Some(path.to_path_buf()),
        config_dir: fx.dir.path().join("config"),
        playback: Playback::silent(Box::new(fx.clock.clone()), "test: no sound device"),
        clock: Box::new(fx.clock.clone()),
    }
}

/// The viewer opened on `path` in a 1280×720 window, a few frames drawn.
pub fn harness_at(fx: &Fixture, path: &Path) -> Harness<'static, ViewerApp> {
    let rs = create_render_state(
        default_wgpu_setup(),
        egui_wgpu::RendererOptions::PREDICTABLE,
    );
    let app = ViewerApp::new(config(fx, path), Some(&rs));
    let mut h = Harness::builder()
        .with_size(Vec2::new(1280.0, 720.0))
        // Real frame times, so double-clicks (< 0.3 s apart) register.
        .with_step_dt(1.0 / 30.0)
        .renderer(WgpuTestRenderer::from_render_state(rs))
        .build_ui_state(|ui, app: &mut ViewerApp| app.ui(ui), app);
    h.run_steps(4);
    h
}

/// [`harness_at`] the fixture's project.
pub fn harness(fx: &Fixture) -> Harness<'static, ViewerApp> {
    harness_at(fx, &fx.project)
}

fn release(h: &mut Harness<'_, ViewerApp>, p: Pos2) {
    h.event(egui::Event::PointerButton {
        pos: p,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: Modifiers::NONE,
    });
    h.step();
}

pub fn click(h: &mut Harness<'_, ViewerApp>, p: Pos2) {
    h.hover_at(p);
    h.step();
    h.drag_at(p);
    h.step();
    release(h, p);
}

pub fn double_click(h: &mut Harness<'_, ViewerApp>, p: Pos2) {
    h.hover_at(p);
    h.step();
    for _ in 0..2 {
        h.drag_at(p);
        h.step();
        release(h, p);
    }
    h.step();
}

pub fn drag(h: &mut Harness<'_, ViewerApp>, from: Pos2, to: Pos2) {
    h.hover_at(from);
    h.step();
    h.drag_at(from);
    h.step();
    for i in 1..=5 {
        h.hover_at(from + (to - from) * (i as f32 / 5.0));
        h.step();
    }
    h.drop_at(to);
    h.step();
    h.step();
}

/// Mean absolute difference of two images inside a rectangle (points = pixels here).
pub fn region_diff(a: &image::RgbaImage, b: &image::RgbaImage, r: egui::Rect) -> f64 {
    let mut sum = 0u64;
    let mut n = 0u64;
    for y in r.top() as u32..r.bottom() as u32 {
        for x in r.left() as u32..r.right() as u32 {
            let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y));
            for c in 0..3 {
                sum += u64::from(p[c].abs_diff(q[c]));
            }
            n += 3;
        }
    }
    sum as f64 / n.max(1) as f64
}
