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
