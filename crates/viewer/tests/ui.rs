//! The viewer driven through its UI with egui_kittest, rendered with wgpu (lavapipe in CI):
//! snapshots of the main layouts and the artist's basic flow.

mod common;

use common::*;
use egui::{Key, Modifiers, Pos2, Vec2};
use egui_kittest::kittest::Queryable;
use egui_kittest::wgpu::{create_render_state, default_wgpu_setup};
use kuchipaku_viewer::ViewerApp;
use kuchipaku_viewer::edit::{CurveId, KeyRef};

#[test]
fn add_drag_undo_save_reopen() {
    let fx = fixture(Line {
        alignment: true,
        face: true,
    });
    let mut h = harness(&fx);
    assert!(
        h.state().document().problems.is_empty(),
        "{:?}",
        h.state().document().problems
    );
    assert!(h.state().document().face.is_some());
    // Playhead in the first あ of ママ (0.3925-0.4725 in the alignment: "m a m a").
    h.state_mut().seek(0.52);
    h.run_steps(2);
    let jaw0 = h.state().weights().get("jawOpen").copied().unwrap_or(0.0);
    assert!(jaw0 > 0.3, "the analysed あ opens the jaw: {jaw0}");
    let before_img = h.render().expect("render");

    // Add a γ key by double-clicking the γ lane at value ≈ 1.
    let lane = h
        .state()
        .timeline()
        .lane_rect(&CurveId::Gamma)
        .expect("γ lane drawn");
    let x = h.state().timeline().x_of(0.52).expect("axis");
    let y_one = lane.bottom() - 3.0 - 0.5 * (lane.height() - 6.0);
    double_click(&mut h, Pos2::new(x, y_one));
    let keys = h.state().document().project.scene.gamma.keys.clone();
    assert_eq!(keys.len(), 1, "double-click adds one key");
    assert!((keys[0].value - 1.0).abs() < 0.05, "{:?}", keys[0]);
    // Snapped to a frame centre.
    let f = keys[0].t * 60.0 - 0.5;
    assert!((f - f.round()).abs() < 1e-6, "snapped: {}", keys[0].t);

    // Drag it down to γ ≈ 0.3: the mouth closes most of the way.
    let k = KeyRef {
        curve: CurveId::Gamma,
        index: 0,
    };
    let from = h
        .state()
        .timeline()
        .key_pos(&h.state().document().project.scene, &k)
        .expect("key drawn");
    let to = from + Vec2::new(0.0, 0.35 * (lane.height() - 6.0));
    drag(&mut h, from, to);
    let moved = h.state().document().project.scene.gamma.keys.clone();
    assert_eq!(moved.len(), 1);
    assert!(
        (moved[0].value - 0.3).abs() < 0.05,
        "dragged to {:?}",
        moved[0]
    );
    assert_eq!(h.state().history().undo_label(), Some("Move 1 key"));
    h.run_steps(2);
    let jaw1 = h.state().weights().get("jawOpen").copied().unwrap_or(0.0);
    assert!(
        (jaw1 - jaw0 * moved[0].value).abs() < 0.02,
        "jawOpen {jaw0} → {jaw1}"
    );
    // The face on screen changed around the mouth.
    let after_img = h.render().expect("render");
    let face_rect = egui::Rect::from_min_max(Pos2::new(300.0, 150.0), Pos2::new(700.0, 330.0));
    let d = region_diff(&before_img, &after_img, face_rect);
    assert!(d > 0.5, "the rendered face did not change (mean diff {d})");

    // Ctrl+S writes the key to the project JSON.
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run_steps(2);
    assert!(!h.state().document().is_dirty());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&fx.project).expect("read")).expect("json");
    let saved_keys = json["scene"]["gamma"]["keys"]
        .as_array()
        .expect("keys")
        .clone();
    assert_eq!(saved_keys.len(), 1);
    assert!(
        (saved_keys[0]["value"].as_f64().expect("value") - f64::from(moved[0].value)).abs() < 1e-6
    );

    // Undo brings the key back to where it was, then removes it.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert_eq!(h.state().document().project.scene.gamma.keys, keys);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(h.state().document().project.scene.gamma.keys.is_empty());
    let jaw2 = h.state().weights().get("jawOpen").copied().unwrap_or(0.0);
    assert!((jaw2 - jaw0).abs() < 1e-6);
    // Redo twice, save, reopen: the same state.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.run_steps(2);
    assert_eq!(h.state().document().project.scene.gamma.keys, moved);
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run_steps(2);
    let scene = h.state().document().project.scene.clone();
    let settings = h.state().document().project.settings.clone();
    drop(h);
    let h2 = harness(&fx);
    assert_eq!(h2.state().document().project.scene, scene);
    assert_eq!(h2.state().document().project.settings, settings);
    assert!(!h2.state().document().is_dirty());
}

#[test]
fn keyboard_insert_select_delete() {
    let fx = fixture(Line {
        alignment: true,
        face: false,
    });
    let mut h = harness(&fx);
    h.state_mut().seek(1.0);
    h.run_steps(1);
    h.key_press(Key::I);
    h.run_steps(2);
    assert_eq!(h.state().document().project.scene.gamma.keys.len(), 1);
    assert!(h.state().document().is_dirty());
    // I selected the new key; Del deletes it.
    h.key_press(Key::Delete);
    h.run_steps(2);
    assert!(h.state().document().project.scene.gamma.keys.is_empty());
    // Space plays on the silent clock.
    h.key_press(Key::Space);
    h.run_steps(1);
    assert!(h.state().playback().is_playing());
    fx.clock.advance(0.5);
    h.run_steps(1);
    let t = h.state_mut().playhead();
    assert!((t - 1.5).abs() < 1e-6, "{t}");
    h.key_press(Key::Space);
    h.run_steps(1);
    assert!(!h.state().playback().is_playing());
}

#[test]
fn snapshot_main_window() {
    let fx = fixture(Line {
        alignment: true,
        face: true,
    });
    let mut h = harness(&fx);
    {
        let app = h.state_mut();
        app.seek(0.52);
        let scene = &mut app.document_mut().project.scene;
        for (t, v) in [(0.3, 1.0), (0.9, 1.4), (1.8, 0.7)] {
            scene.gamma.insert(kuchipaku_morph::Key {
                t,
                value: v,
                interp: kuchipaku_morph::Interp::Smooth,
            });
        }
        let mut joy = kuchipaku_morph::Curve::constant(0.0);
        joy.insert(kuchipaku_morph::Key {
            t: 1.0,
            value: 0.0,
            interp: kuchipaku_morph::Interp::Linear,
        });
        joy.insert(kuchipaku_morph::Key {
            t: 2.5,
            value: 0.8,
            interp: kuchipaku_morph::Interp::Linear,
        });
        scene.emotions.insert("joy".into(), joy);
        app.document_mut().project.settings.show_spectrogram = true;
    }
    h.run_steps(3);
    h.snapshot("main_window");
}

#[test]
fn snapshot_missing_files_and_help() {
    let fx = fixture(Line {
        alignment: true,
        face: false,
    });
    let path = fx.dir.path().join("missing.kuchipaku.json");
    std::fs::write(
        &path,
        r#"{"format":"kuchipaku-project","version":1,"audio":"gone.wav","face":"gone.glb",
            "alignment":"spk1_s01.julius.lab","mapping":"ict_face_arkit.mapping.json"}"#,
    )
    .expect("write");
    let mut h = harness_at(&fx, &path);
    let problems: Vec<_> = h
        .state()
        .document()
        .problems
        .iter()
        .map(|(k, _)| k.label())
        .collect();
    assert_eq!(problems, ["audio", "face"]);
    h.run_steps(2);
    h.snapshot("missing_files");
    h.key_press(Key::F1);
    h.run_steps(3);
    h.snapshot("help");
}

#[test]
fn corrupt_and_future_projects_show_a_message_and_stay_untouched() {
    let fx = fixture(Line {
        alignment: true,
        face: false,
    });
    let bad = fx.dir.path().join("bad.kuchipaku.json");
    let future = fx.dir.path().join("future.kuchipaku.json");
    std::fs::write(&bad, "{\"format\": \"kuchipaku-project\", \"version\": 1, ").expect("write");
    let future_text = r#"{"format":"kuchipaku-project","version":99}"#;
    std::fs::write(&future, future_text).expect("write");
    let mut h = harness(&fx);
    h.state_mut().open(&bad);
    h.run_steps(2);
    assert!(
        h.state()
            .status()
            .0
            .contains("not a valid kuchipaku project"),
        "{:?}",
        h.state().status()
    );
    assert!(
        h.query_all_by_label_contains("not a valid kuchipaku project")
            .count()
            >= 1,
        "shown in the UI"
    );
    h.state_mut().open(&future);
    h.run_steps(2);
    assert!(
        h.query_all_by_label_contains("version 99 is newer").count() >= 1,
        "shown in the UI"
    );
    // The open project is still the good one, and saving it does not touch the others.
    assert_eq!(
        h.state().document().path.as_deref(),
        Some(fx.project.as_path())
    );
    assert_eq!(std::fs::read_to_string(&future).expect("read"), future_text);
    // Undecodable audio: a message, no panic.
    let noise = fx.dir.path().join("noise.wav");
    std::fs::write(&noise, b"RIFF\x10\x00\x00\x00WAVEjunkjunkjunk").expect("write");
    h.state_mut().open(&noise);
    h.run_steps(2);
    let problems = &h.state().document().problems;
    assert!(
        problems
            .iter()
            .any(|(k, m)| k.label() == "audio" && m.contains("noise.wav")),
        "{problems:?}"
    );
}

#[test]
fn exports_track_weights_gltf_and_png_frames() {
    use kuchipaku_viewer::export::ExportKind;
    let fx = fixture(Line {
        alignment: true,
        face: true,
    });
    let rs = create_render_state(
        default_wgpu_setup(),
        egui_wgpu::RendererOptions::PREDICTABLE,
    );
    let mut app = ViewerApp::new(config(&fx, &fx.project), Some(&rs));
    app.edit("γ 0.5", |p| {
        p.scene.gamma = kuchipaku_morph::Curve::constant(0.5)
    });
    let out = fx.dir.path().join("out");
    std::fs::create_dir_all(&out).expect("mkdir");
    let frames = app.document().track.as_ref().expect("track").len();

    let json = out.join("t.json");
    app.export(ExportKind::TrackJson, &json)
        .expect("track json");
    let back = kuchipaku_analysis::Track::from_json(&std::fs::read_to_string(&json).expect("read"))
        .expect("parse");
    assert_eq!(back.len(), frames);

    let csv = out.join("w.csv");
    app.export(ExportKind::WeightsCsv, &csv)
        .expect("weights csv");
    let text = std::fs::read_to_string(&csv).expect("read");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    assert_eq!(&header[..2], ["frame", "time"]);
    assert_eq!(
        header.len(),
        2 + app
            .document()
            .face
            .as_ref()
            .expect("face")
            .target_names()
            .len()
    );
    assert_eq!(text.lines().count(), frames + 1);
    // γ = 0.5 halves the analysed jaw at the frame of the playhead's あ.
    let jaw_col = header
        .iter()
        .position(|h| *h == "jawOpen")
        .expect("jawOpen column");
    let n = app.document().track.as_ref().expect("track").frame_at(0.52);
    let row: Vec<&str> = text.lines().nth(n + 1).expect("row").split(',').collect();
    let jaw: f32 = row[jaw_col].parse().expect("number");
    let expected = app
        .document()
        .weights_at(app.document().track.as_ref().expect("track").time(n))["jawOpen"];
    assert!(
        (jaw - expected).abs() < 1e-3 && jaw > 0.0,
        "{jaw} vs {expected}"
    );

    let glb = out.join("face.glb");
    app.export(ExportKind::Gltf, &glb).expect("gltf");
    let bytes = std::fs::read(&glb).expect("read glb");
    assert_eq!(&bytes[..4], b"glTF");

    // PNG frames: only a few, to keep the test quick.
    app.document_mut()
        .track
        .as_mut()
        .expect("track")
        .weights
        .truncate(3);
    let dir = out.join("frames");
    app.export(ExportKind::PngFrames, &dir).expect("png frames");
    let img = image::open(dir.join("frame_00002.png"))
        .expect("png")
        .to_rgba8();
    assert_eq!(img.dimensions(), (512, 512));
    let distinct: std::collections::BTreeSet<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    assert!(
        distinct.len() > 50,
        "the face is drawn ({} colours)",
        distinct.len()
    );
    assert!(!dir.join("frame_00003.png").exists());

    // ΔM as a control-point offset: the PNG frame changes and the glTF gains the point's
    // morph target, animated.
    let face = app.document().face.clone().expect("face");
    let lift = face.bounds.extent() * 0.03;
    let curves = [
        kuchipaku_morph::Curve::constant(0.0),
        kuchipaku_morph::Curve::constant(lift),
        kuchipaku_morph::Curve::constant(0.0),
    ];
    app.edit("lift point 0", |p| {
        p.scene.control_tweaks.insert(0, curves);
    });
    let tweaked = out.join("tweaked");
    app.export(ExportKind::PngFrames, &tweaked)
        .expect("png frames with ΔM");
    let moved = image::open(tweaked.join("frame_00002.png"))
        .expect("png")
        .to_rgba8();
    let changed = moved
        .pixels()
        .zip(img.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        changed > 20,
        "the tweak moves the lips in the PNG ({changed} pixels)"
    );
    let glb = out.join("tweaked.glb");
    app.export(ExportKind::Gltf, &glb).expect("gltf with ΔM");
    let exported = kuchipaku_morph::Face::load(&glb).expect("reads back");
    let k = exported
        .target_index("kuchipaku_control_0_y")
        .expect("the point's y offset is a morph target");
    assert_eq!(
        exported.targets.len(),
        face.targets.len() + 1,
        "only the moved axis"
    );
    let rig = app.control().rig().expect("rig");
    let v = rig.points[0].vertex;
    let i = exported.targets[k]
        .deltas
        .vertices
        .binary_search(&v)
        .expect("the point's own vertex moves");
    let d = exported.targets[k].deltas.positions[i];
    assert!(d[0] == 0.0 && d[2] == 0.0 && d[1] > 0.5 * lift, "{d:?}");
}

#[test]
fn control_point_drag_keys_an_offset_and_undo_removes_it() {
    let fx = fixture(Line {
        alignment: true,
        face: true,
    });
    let mut h = harness(&fx);
    h.state_mut().seek(0.52);
    h.run_steps(2);
    let before_img = h.render().expect("render");

    h.get_by_label("Control points").click();
    h.run_steps(2);
    assert!(h.state().control().is_enabled());
    assert!(
        h.state().control().error().is_none(),
        "{:?}",
        h.state().control().error()
    );
    let points = h.state().face_view().points().to_vec();
    assert_eq!(points.len(), kuchipaku_viewer::control_mode::POINT_COUNT);
    // The lowest handle on screen: on the lower lip.
    let from = points
        .iter()
        .flatten()
        .copied()
        .max_by(|a, b| a.y.total_cmp(&b.y))
        .expect("a point on screen");
    assert!(
        (200.0..800.0).contains(&from.x) && (60.0..400.0).contains(&from.y),
        "the handles sit on the face: {from:?}"
    );
    drag(&mut h, from, from + Vec2::new(0.0, 30.0));

    let app = h.state();
    let tweaks = &app.document().project.scene.control_tweaks;
    assert_eq!(tweaks.len(), 1, "one point keyed: {tweaks:?}");
    let (&j, curves) = tweaks.iter().next().expect("tweak");
    let t = kuchipaku_viewer::edit::snap_to_frame(0.52, 60.0);
    assert_eq!(curves[0].keys.len(), 1);
    assert_eq!(curves[1].keys.len(), 1);
    assert!(
        (curves[1].keys[0].t - t).abs() < 1e-9,
        "keyed at the playhead"
    );
    assert!(curves[2].keys.is_empty(), "z stays");
    // Down on screen is down in the face (−y), by a visible amount; sideways barely.
    let (dx, dy) = (curves[0].keys[0].value, curves[1].keys[0].value);
    assert!(dy < 0.0 && dx.abs() < dy.abs() * 0.2, "offset ({dx}, {dy})");
    assert_eq!(
        app.history().undo_label(),
        Some(format!("Move control point {j}").as_str())
    );
    assert!(app.document().is_dirty());
    // The camera did not orbit while the point was dragged.
    assert_eq!(app.face_view().camera(), Default::default());

    h.run_steps(2);
    h.snapshot("control_points");

    // Hide the handles: the keyed offset still deforms the mouth.
    h.get_by_label("Control points").click();
    h.run_steps(3);
    let after_img = h.render().expect("render");
    let around = egui::Rect::from_center_size(from, Vec2::splat(80.0));
    let d = region_diff(&before_img, &after_img, around);
    assert!(d > 0.5, "the mouth did not move (mean diff {d})");
    let far = egui::Rect::from_min_size(Pos2::new(320.0, 60.0), Vec2::new(80.0, 40.0));
    assert!(
        region_diff(&before_img, &after_img, far) < 0.2,
        "only the mouth region changes"
    );

    // Saved in the project.
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run_steps(2);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&fx.project).expect("read")).expect("json");
    let saved = &json["scene"]["control_tweaks"][j.to_string()];
    assert_eq!(saved[1]["keys"].as_array().map(Vec::len), Some(1), "{json}");

    // Reopened, the keyed offset deforms the face without the handles switched on.
    let reopened = harness(&fx);
    let mut reopened = reopened;
    reopened.state_mut().seek(0.52);
    reopened.run_steps(3);
    assert!(!reopened.state().control().is_enabled());
    let reopened_img = reopened.render().expect("render");
    let d = region_diff(&after_img, &reopened_img, around);
    assert!(d < 0.2, "the reopened face differs (mean diff {d})");
    drop(reopened);

    // Undo removes it, and the face is back.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(3);
    assert!(h.state().document().project.scene.control_tweaks.is_empty());
    let undone_img = h.render().expect("render");
    let d = region_diff(&before_img, &undone_img, around);
    assert!(d < 0.2, "undo restores the mouth (mean diff {d})");
}

#[test]
fn target_offset_lane_keys_a_weight_offset() {
    let fx = fixture(Line {
        alignment: true,
        face: true,
    });
    let mut h = harness(&fx);
    h.state_mut().seek(0.52);
    h.run_steps(2);
    let smile0 = h
        .state()
        .weights()
        .get("mouthSmile_L")
        .copied()
        .unwrap_or(0.0);
    h.state_mut().add_target_tweak("mouthSmile_L");
    h.run_steps(2);
    let id = CurveId::Target("mouthSmile_L".into());
    assert_eq!(h.state().timeline().active(), &id);
    let lane = h.state().timeline().lane_rect(&id).expect("ΔM lane drawn");
    let x = h.state().timeline().x_of(0.52).expect("axis");
    // Lane range −1..1: three quarters up is +0.5.
    let y = lane.bottom() - 3.0 - 0.75 * (lane.height() - 6.0);
    double_click(&mut h, Pos2::new(x, y));
    let keys = h.state().document().project.scene.target_tweaks["mouthSmile_L"]
        .keys
        .clone();
    assert_eq!(keys.len(), 1, "{keys:?}");
    assert!((keys[0].value - 0.5).abs() < 0.05, "{:?}", keys[0]);
    h.run_steps(2);
    let smile1 = h.state().weights()["mouthSmile_L"];
    assert!(
        (smile1 - (smile0 + keys[0].value).clamp(0.0, 1.0)).abs() < 0.02,
        "mouthSmile_L {smile0} → {smile1}"
    );
    // Undo the key, then the lane.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(
        h.state().document().project.scene.target_tweaks["mouthSmile_L"]
            .keys
            .is_empty()
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    assert!(h.state().document().project.scene.target_tweaks.is_empty());
    assert!(h.state().timeline().lane_rect(&id).is_none());
}
