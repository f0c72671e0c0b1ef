//! `render` and `export` end to end on the bundled face and sample (GPU through lavapipe in CI).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kuchipaku"))
}

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

fn ok(o: Output) -> Output {
    assert!(
        o.status.success(),
        "kuchipaku failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// The sample's track at 30 fps, timed by its exact phone labels.
fn track(dir: &Path) -> PathBuf {
    let out = dir.join("track.json");
    ok(bin()
        .arg("analyze")
        .arg(assets().join("sample/spk1_s01.wav"))
        .arg("--alignment")
        .arg(assets().join("sample/spk1_s01.truth.lab"))
        .args(["--fps", "30", "--max-error", "0.02", "-o"])
        .arg(&out)
        .output()
        .expect("runs"));
    out
}

fn render(dir: &Path, track: &Path, frame: usize, cpu: bool) -> image::RgbImage {
    let png = dir.join(format!("f{frame}_{cpu}.png"));
    let mut cmd = bin();
    cmd.args(["render", "--face"])
        .arg(assets().join("face/ict_face_arkit.glb"))
        .arg("--track")
        .arg(track)
        .args(["--frame", &frame.to_string(), "--size", "256x256", "-o"])
        .arg(&png);
    if cpu {
        cmd.arg("--cpu");
    }
    ok(cmd.output().expect("runs"));
    image::open(&png).expect("a PNG").to_rgb8()
}

/// Bounding box (x0, y0, x1, y1) of the pixels that differ by more than `t` in any channel,
/// and how many differ.
fn diff_box(a: &image::RgbImage, b: &image::RgbImage, t: u8) -> (u32, u32, u32, u32, usize) {
    let (mut x0, mut y0, mut x1, mut y1, mut n) = (u32::MAX, u32::MAX, 0, 0, 0);
    for (x, y, p) in a.enumerate_pixels() {
        let q = b.get_pixel(x, y);
        if p.0.iter().zip(q.0).any(|(u, v)| u.abs_diff(v) > t) {
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
            n += 1;
        }
    }
    (x0, y0, x1, y1, n)
}

#[test]
fn a_vowel_and_a_closure_differ_around_the_mouth() {
    let dir = tempfile::tempdir().expect("tempdir");
    let t = track(dir.path());
    // spk1_s01: あ at 0.715–0.820 s (frame 23 at 30 fps), b closure at 1.080–1.130 s (frame 33).
    let open = render(dir.path(), &t, 23, false);
    let closed = render(dir.path(), &t, 33, false);
    let lit = open
        .pixels()
        .filter(|p| p.0.iter().any(|&c| c > 40))
        .count();
    assert!(
        lit > 256 * 256 / 8,
        "the face is drawn and lit ({lit} bright pixels)"
    );
    let (x0, y0, x1, y1, n) = diff_box(&open, &closed, 24);
    assert!(n > 100, "the mouths differ visibly ({n} pixels)");
    // Only the lower, central part of the face moves: the mouth and jaw.
    assert!(y0 > 256 / 3, "the change starts below the eyes (y0 = {y0})");
    assert!(
        x0 > 256 / 6 && x1 < 256 * 5 / 6,
        "the change is central ({x0}..{x1})"
    );
    assert!(y1 > y0);
}

#[test]
fn gpu_and_cpu_renders_match() {
    let dir = tempfile::tempdir().expect("tempdir");
    let t = track(dir.path());
    let gpu = render(dir.path(), &t, 23, false);
    let cpu = render(dir.path(), &t, 23, true);
    let (_, _, _, _, n) = diff_box(&gpu, &cpu, 2);
    assert!(n < 20, "{n} pixels differ between the GPU and CPU blends");
}

#[test]
fn export_writes_a_weights_animation() {
    let dir = tempfile::tempdir().expect("tempdir");
    let t = track(dir.path());
    let out = dir.path().join("anim.gltf");
    ok(bin()
        .args(["export", "--face"])
        .arg(assets().join("face/ict_face_arkit.glb"))
        .arg("--track")
        .arg(&t)
        .arg("-o")
        .arg(&out)
        .output()
        .expect("runs"));
    let gltf: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("gltf")).expect("json");
    let anims = gltf["animations"].as_array().expect("animations");
    assert_eq!(anims.len(), 1);
    let channels = anims[0]["channels"].as_array().expect("channels");
    assert!(channels.iter().any(|c| c["target"]["path"] == "weights"));
}

#[test]
fn a_range_renders_to_a_folder_or_a_contact_sheet() {
    let dir = tempfile::tempdir().expect("tempdir");
    let t = track(dir.path());
    let frames = dir.path().join("frames");
    let base = |out: &Path| {
        let mut c = bin();
        c.args(["render", "--face"])
            .arg(assets().join("face/ict_face_arkit.glb"))
            .arg("--track")
            .arg(&t)
            .args(["--frames", "20..26", "--size", "64x48", "-o"])
            .arg(out);
        c
    };
    ok(base(&frames).output().expect("runs"));
    let mut names: Vec<String> = std::fs::read_dir(&frames)
        .expect("folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.first().map(String::as_str), Some("frame_00020.png"));
    assert_eq!(names.len(), 6);
    let sheet = dir.path().join("sheet.png");
    ok(base(&sheet)
        .args(["--every", "2", "--columns", "2"])
        .output()
        .expect("runs"));
    let img = image::open(&sheet).expect("png");
    assert_eq!(
        (img.width(), img.height()),
        (128, 96),
        "3 frames in rows of 2"
    );
}

/// A project whose only edit is control point 0 lifted by 3 % of the face's size (ΔM as a
/// control offset, as the viewer keys it).
fn tweak_project(dir: &Path) -> (PathBuf, f32) {
    let face =
        kuchipaku::morph::Face::load(&assets().join("face/ict_face_arkit.glb")).expect("face");
    let lift = face.bounds.extent() * 0.03;
    let zero = serde_json::json!({"keys": [], "default": 0.0});
    let project = serde_json::json!({
        "format": "kuchipaku-project",
        "version": 1,
        "scene": {
            "gamma": {"keys": [], "default": 1.0},
            "control_tweaks": {"0": [zero, {"keys": [], "default": lift}, zero]},
        },
    });
    let path = dir.join("tweak.kuchipaku.json");
    std::fs::write(&path, project.to_string()).expect("write project");
    (path, lift)
}

#[test]
fn render_project_applies_control_point_tweaks_quietly() {
    let dir = tempfile::tempdir().expect("tempdir");
    let t = track(dir.path());
    let (project, _) = tweak_project(dir.path());
    let plain = render(dir.path(), &t, 23, false);
    for cpu in [false, true] {
        let png = dir.path().join(format!("tweaked_{cpu}.png"));
        let mut cmd = bin();
        cmd.args(["render", "--face"])
            .arg(assets().join("face/ict_face_arkit.glb"))
            .arg("--track")
            .arg(&t)
            .arg("--project")
            .arg(&project)
            .args(["--frame", "23", "--size", "256x256", "-o"])
            .arg(&png);
        if cpu {
            cmd.arg("--cpu");
        }
        // As on a fresh headless machine: no session, no hints to the Vulkan loader.
        cmd.env_remove("XDG_RUNTIME_DIR")
            .env_remove("NODEVICE_SELECT")
            .env_remove("WGPU_BACKEND");
        let o = ok(cmd.output().expect("runs"));
        // Headless runs print no scary noise: no "XDG_RUNTIME_DIR is invalid" from a Wayland
        // probe, no warnings or errors (Mesa's own lavapipe notice may remain).
        let err = String::from_utf8_lossy(&o.stderr).to_lowercase();
        assert!(
            !err.contains("xdg_runtime_dir")
                && !err.contains("kuchipaku:")
                && !err.contains("error"),
            "cpu {cpu}: {err}"
        );
        let tweaked = image::open(&png).expect("a PNG").to_rgb8();
        let (_, y0, _, _, n) = diff_box(&plain, &tweaked, 24);
        assert!(n > 10, "the tweak moves the lips (cpu {cpu}: {n} pixels)");
        assert!(y0 > 256 / 3, "only around the mouth (y0 = {y0})");
    }
}

#[test]
fn export_project_carries_control_point_tweaks_as_a_morph_target() {
    let dir = tempfile::tempdir().expect("tempdir");
    let t = track(dir.path());
    let (project, lift) = tweak_project(dir.path());
    let out = dir.path().join("tweaked.glb");
    ok(bin()
        .args(["export", "--face"])
        .arg(assets().join("face/ict_face_arkit.glb"))
        .arg("--track")
        .arg(&t)
        .arg("--project")
        .arg(&project)
        .arg("-o")
        .arg(&out)
        .output()
        .expect("runs"));
    let face =
        kuchipaku::morph::Face::load(&assets().join("face/ict_face_arkit.glb")).expect("face");
    let exported = kuchipaku::morph::Face::load(&out).expect("the export reads back");
    assert_eq!(exported.targets.len(), face.targets.len() + 1);
    let k = exported
        .target_index("kuchipaku_control_0_y")
        .expect("a target for point 0's y offset");
    let target = &exported.targets[k];
    assert!(!target.deltas.is_empty());
    // Every delta is along y, at most the lift, and the largest is the point's own vertex.
    let top = target
        .deltas
        .positions
        .iter()
        .map(|d| {
            assert!(d[0] == 0.0 && d[2] == 0.0, "{d:?}");
            d[1]
        })
        .fold(0.0f32, f32::max);
    assert!(top > 0.5 * lift && top <= lift * 1.0001, "{top} vs {lift}");
    // The animation drives it at weight 1 in every frame (every frame: --project ignores keys).
    let bytes = std::fs::read(&out).expect("glb");
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().expect("4 bytes")) as usize;
    let json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).expect("json");
    let track: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&t).expect("track")).expect("json");
    let frames = track["weights"].as_array().expect("weights").len();
    let sampler = &json["animations"][0]["samplers"][0];
    let input = &json["accessors"][sampler["input"].as_u64().expect("input") as usize];
    let output = &json["accessors"][sampler["output"].as_u64().expect("output") as usize];
    assert_eq!(input["count"].as_u64(), Some(frames as u64));
    assert_eq!(
        output["count"].as_u64(),
        Some((frames * exported.targets.len()) as u64)
    );
    let view = &json["bufferViews"][output["bufferView"].as_u64().expect("view") as usize];
    let start =
        20 + json_len.div_ceil(4) * 4 + 8 + view["byteOffset"].as_u64().unwrap_or(0) as usize;
    let weight = |f: usize| {
        let at = start + (f * exported.targets.len() + k) * 4;
        f32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"))
    };
    assert_eq!(weight(0), 1.0);
    assert_eq!(weight(frames - 1), 1.0);
}

/// Peak signal-to-noise ratio of two RGB images, in dB (infinite when identical).
fn psnr(a: &image::RgbImage, b: &image::RgbImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let se: f64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(&x, &y)| (f64::from(x) - f64::from(y)).powi(2))
        .sum();
    let mse = se / a.as_raw().len() as f64;
    10.0 * (255.0f64 * 255.0 / mse).log10()
}

/// The viewer's PNG export and `kuchipaku render` draw the same frame of the same project with
/// one renderer: the same camera (the viewer's default orbit is the CLI's front view), lights,
/// background, MSAA and colour encoding. The project lifts γ and moves a control point, so the
/// composition and the control kernel are in the picture too.
/// Tolerance: PSNR ≥ 40 dB between the two and against `tests/golden/viewer_and_cli_frame23.png`
/// (`KUCHIPAKU_UPDATE_GOLDEN=1` rewrites it; on failure the renders are written beside it).
#[test]
fn viewer_export_and_cli_render_give_the_same_picture() {
    use kuchipaku::viewer::{Project, control_mode::ControlMode, document::Document, export};
    let dir = tempfile::tempdir().expect("tempdir");
    let t = track(dir.path());
    let face_path = assets().join("face/ict_face_arkit.glb");
    let face = kuchipaku::morph::Face::load(&face_path).expect("face");
    let mut project = Project {
        audio: Some(assets().join("sample/spk1_s01.wav")),
        alignment: Some(assets().join("sample/spk1_s01.truth.lab")),
        face: Some(face_path.clone()),
        mapping: Some(assets().join("face/ict_face_arkit.mapping.json")),
        ..Project::default()
    };
    project.settings.fps = 30.0;
    project.scene.gamma = kuchipaku::morph::Curve::constant(1.3);
    let lift = face.bounds.extent() * 0.02;
    project
        .scene
        .control_tweaks
        .insert(0, [0.0, lift, 0.0].map(kuchipaku::morph::Curve::constant));
    let path = dir.path().join("line.kuchipaku.json");
    project.save(&path).expect("save project");

    let cli = dir.path().join("cli.png");
    ok(bin()
        .args(["render", "--face"])
        .arg(&face_path)
        .arg("--track")
        .arg(&t)
        .arg("--project")
        .arg(&path)
        .args(["--frame", "23", "--size", "512x512", "-o"])
        .arg(&cli)
        .output()
        .expect("runs"));
    let cli = image::open(&cli).expect("a PNG").to_rgb8();

    let mut doc = Document::new(Project::load(&path).expect("load project"), Some(path));
    assert!(doc.problems.is_empty(), "{:?}", doc.problems);
    // The α the CLI rendered (the viewer would analyse the audio itself), up to frame 23 only.
    let mut track =
        kuchipaku::analysis::Track::from_json(&std::fs::read_to_string(&t).expect("track"))
            .expect("track json");
    track.weights.truncate(24);
    doc.track = Some(track);
    let mut control = ControlMode::default();
    let face = doc.face.clone().expect("the viewer loaded the face");
    control.ensure(
        Some((&face, doc.face_generation)),
        doc.mapping.as_ref(),
        &doc.project.scene,
    );
    let ctx = kuchipaku::morph::Context::headless().expect("a GPU adapter (lavapipe)");
    let frames = dir.path().join("frames");
    let n = export::png_frames(
        &ctx.device,
        &ctx.queue,
        &doc,
        &frames,
        Default::default(),
        &control,
    )
    .expect("export");
    assert_eq!(n, 24);
    let viewer = image::open(frames.join("frame_00023.png"))
        .expect("a PNG")
        .to_rgb8();

    let golden_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let golden = golden_dir.join("viewer_and_cli_frame23.png");
    if std::env::var_os("KUCHIPAKU_UPDATE_GOLDEN").is_some() {
        cli.save(&golden).expect("write golden");
    }
    let expected = image::open(&golden).expect("golden PNG").to_rgb8();
    let scores = [
        ("viewer vs cli", psnr(&viewer, &cli)),
        ("cli vs golden", psnr(&cli, &expected)),
        ("viewer vs golden", psnr(&viewer, &expected)),
    ];
    println!("PSNR (dB): {scores:?}");
    if scores.iter().any(|(_, p)| *p < 40.0) {
        cli.save(golden_dir.join("viewer_and_cli_frame23.cli.png"))
            .expect("write");
        viewer
            .save(golden_dir.join("viewer_and_cli_frame23.viewer.png"))
            .expect("write");
        panic!("PSNR below 40 dB: {scores:?}; renders written beside the golden");
    }
    // The project is in the picture: without it (γ = 1, no ΔM) the mouth differs.
    let plain_png = dir.path().join("plain.png");
    ok(bin()
        .args(["render", "--face"])
        .arg(&face_path)
        .arg("--track")
        .arg(&t)
        .args(["--frame", "23", "--size", "512x512", "-o"])
        .arg(&plain_png)
        .output()
        .expect("runs"));
    let plain = image::open(&plain_png).expect("a PNG").to_rgb8();
    let (_, y0, _, _, moved) = diff_box(&plain, &cli, 24);
    assert!(moved > 100, "γ and ΔM move the mouth ({moved} pixels)");
    assert!(y0 > 512 / 3, "only around the mouth (y0 = {y0})");
}
