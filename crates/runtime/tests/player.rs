//! The players against the composition the viewer, `render` and `export` use, and their errors.

use kuchipaku_runtime::morph::compose;
use kuchipaku_runtime::{Character, Error, Face, Lipsync, Project, Track, load_track};
use std::path::{Path, PathBuf};

fn assets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets")
}

fn face() -> Face {
    Face::load(&assets().join("face/ict_face_arkit.glb")).expect("face")
}

fn mapping() -> Character {
    Character::load(&assets().join("face/ict_face_arkit.mapping.json")).expect("mapping")
}

fn track() -> Track {
    load_track(&assets().join("sample/spk1_s01.track.json")).expect("track")
}

fn project() -> Project {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/line.kuchipaku.json");
    Project::load(&path).expect("a version 1 project loads")
}

#[test]
fn a_project_scene_plays_exactly_as_frame_weights_composes_it() {
    let (face, mapping, track, scene) = (face(), mapping(), track(), project().scene);
    assert_eq!(scene.gamma.keys.len(), 2, "the project's γ keys");
    let mut line = Lipsync::new(face.target_names(), mapping.clone())
        .with_scene(scene.clone())
        .play(track.clone())
        .expect("player");
    let mut out = vec![0.0; line.target_count()];
    assert_eq!(out.len(), face.target_names().len());
    for n in 0..track.len() {
        let t = track.time(n);
        line.write(t, &mut out).expect("write");
        let expected =
            compose::frame_weights(&mapping, &face, &track.shapes, &track.weights[n], &scene, t);
        assert_eq!(out, expected, "frame {n}: bit for bit");
    }
    // The tweak applies before the line's first sound as well.
    let funnel = face.target_index("mouthFunnel").expect("mouthFunnel");
    line.write(-1.0, &mut out).expect("write");
    assert!(out[funnel] >= 0.15, "ΔM on mouthFunnel: {}", out[funnel]);
}

#[test]
fn a_short_buffer_is_an_error_and_a_long_one_keeps_its_tail() {
    let face = face();
    let mut line = Lipsync::new(face.target_names(), mapping())
        .play(track())
        .expect("player");
    let need = face.target_names().len();
    let mut short = vec![0.0; need - 1];
    match line.write(0.5, &mut short) {
        Err(Error::BufferTooSmall { need: n, have }) => assert_eq!((n, have), (need, need - 1)),
        other => panic!("expected BufferTooSmall, got {other:?}"),
    }
    let mut long = vec![7.0; need + 3];
    line.write(0.77, &mut long).expect("write");
    assert_eq!(&long[need..], &[7.0; 3]);
    assert!(long[..need].iter().all(|w| (0.0..=1.0).contains(w)));
}

#[test]
fn a_mapping_for_another_face_is_refused_in_one_line() {
    let names = ["Key 1", "Key 2", "Key 3"];
    let e = Lipsync::new(&names, mapping())
        .play(track())
        .expect_err("nothing mapped")
        .to_string();
    assert!(e.contains("none of the face's 3 morph targets"), "{e}");
    assert!(!e.contains('\n'));
}

#[test]
fn vrm_and_arkit_faces_need_no_mapping_file() {
    let track = track();
    let frame = track.frame_at(0.77); // inside the あ of パン
    let t = track.time(frame);
    let vrm1 = ["blink", "aa", "ih", "ou", "ee", "oh", "happy"];
    let mut line = Lipsync::for_targets(&vrm1)
        .expect("VRM 1")
        .play(track.clone())
        .expect("player");
    let mut out = [0.0; 7];
    line.write(t, &mut out).expect("write");
    assert_eq!(out[0], 0.0, "blink is not a mouth shape");
    assert!(
        (out[1] - track.weight(frame, "a")).abs() < 1e-6,
        "aa follows α_a: {out:?}"
    );
    let vrm0 = ["A", "I", "U", "E", "O"];
    let mut line = Lipsync::for_targets(&vrm0)
        .expect("VRM 0")
        .play(track.clone())
        .expect("player");
    let mut out = [0.0; 5];
    line.write(t, &mut out).expect("write");
    assert!((out[0] - track.weight(frame, "a")).abs() < 1e-6, "{out:?}");

    // ARKit names: the bundled mapping renamed, so an ARKit face opens as the ICT face does.
    let arkit = [
        "jawOpen",
        "mouthClose",
        "mouthSmileLeft",
        "mouthLowerDownLeft",
    ];
    let mut line = Lipsync::for_targets(&arkit)
        .expect("ARKit")
        .play(track.clone())
        .expect("player");
    let mut out = [0.0; 4];
    line.write(t, &mut out).expect("write");
    let face = face();
    let mut ict = Lipsync::new(face.target_names(), mapping())
        .play(track)
        .expect("player");
    let mut reference = vec![0.0; ict.target_count()];
    ict.write(t, &mut reference).expect("write");
    let at = |name: &str| reference[face.target_index(name).expect(name)];
    assert_eq!(out[0], at("jawOpen"));
    assert_eq!(out[3], at("mouthLowerDown_L"));
    assert!(out[0] > 0.3, "あ opens the jaw: {}", out[0]);
}
