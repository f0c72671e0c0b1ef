//! glTF animation export: structure, round trip, key frames, control points as morph targets,
//! bad input, and the Khronos validator (when KUCHIPAKU_GLTF_VALIDATOR names a folder whose
//! node_modules holds `gltf-validator`, as `scripts/check.sh` sets it; without it the test says
//! it skipped, and fails in CI).

use kuchipaku_morph::export::{write_animated_gltf, write_animated_gltf_controlled};
use kuchipaku_morph::{Character, ControlFrames, ControlRig, CpuBlender, Error, Face};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn ict() -> PathBuf {
    root().join("../../assets/face/ict_face_arkit.glb")
}

fn frames(n_targets: usize, n: usize) -> Vec<Vec<f32>> {
    (0..n)
        .map(|f| {
            (0..n_targets)
                .map(|k| {
                    if k % 7 == f % 7 {
                        0.5 + 0.5 * ((f as f32) * 0.3).sin()
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect()
}

fn glb_json(bytes: &[u8]) -> Value {
    assert_eq!(&bytes[0..4], b"glTF");
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&bytes[20..20 + len]).unwrap()
}

#[test]
fn glb_export_has_one_weights_channel_with_every_frame() {
    let face = Face::load(&ict()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("anim.glb");
    let w = frames(face.targets.len(), 40);
    write_animated_gltf(&ict(), &out, 25.0, &w, None).unwrap();
    let bytes = std::fs::read(&out).unwrap();
    let json = glb_json(&bytes);
    let anims = json["animations"].as_array().unwrap();
    assert_eq!(anims.len(), 1);
    let ch = anims[0]["channels"].as_array().unwrap();
    assert_eq!(ch.len(), 1);
    assert_eq!(ch[0]["target"]["path"], "weights");
    let s = &anims[0]["samplers"][0];
    assert_eq!(s["interpolation"], "LINEAR");
    let input = &json["accessors"][s["input"].as_u64().unwrap() as usize];
    let output = &json["accessors"][s["output"].as_u64().unwrap() as usize];
    assert_eq!(input["count"], 40);
    assert_eq!(output["count"], 40 * face.targets.len());
    assert!((input["min"][0].as_f64().unwrap() - 0.02).abs() < 1e-6);
    // The exported file is still a face with the same targets.
    let again = Face::load(&out).unwrap();
    assert_eq!(again.target_names(), face.target_names());
    assert_eq!(again.vertex_count(), face.vertex_count());
    assert!(
        dir.path().read_dir().unwrap().count() == 1,
        "temporary file left behind"
    );
}

#[test]
fn gltf_export_with_keys_is_self_contained() {
    let src = root().join("tests/data/SimpleMorph/glTF/SimpleMorph.gltf");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("keys.gltf");
    let w = frames(2, 10);
    write_animated_gltf(&src, &out, 10.0, &w, Some(&[9, 0, 4, 4])).unwrap();
    let json: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let s = &json["animations"][0]["samplers"][0];
    let input = &json["accessors"][s["input"].as_u64().unwrap() as usize];
    assert_eq!(input["count"], 3);
    assert!((input["max"][0].as_f64().unwrap() - 0.95).abs() < 1e-6);
    assert_eq!(json["buffers"].as_array().unwrap().len(), 1);
    assert!(
        json["buffers"][0]["uri"]
            .as_str()
            .unwrap()
            .starts_with("data:")
    );
    // Loads from the temp dir with no .bin files beside it.
    let face = Face::load(&out).unwrap();
    assert_eq!(face.targets.len(), 2);
}

#[test]
fn export_rejects_bad_input() {
    let src = root().join("tests/data/SimpleMorph/glTF/SimpleMorph.gltf");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.glb");
    assert!(matches!(
        write_animated_gltf(&src, &out, 10.0, &[vec![0.0; 3]], None),
        Err(Error::WeightCount { .. })
    ));
    assert!(write_animated_gltf(&src, &out, 0.0, &[vec![0.0; 2]], None).is_err());
    assert!(write_animated_gltf(&src, &out, 10.0, &[], None).is_err());
    assert!(write_animated_gltf(&src, &out, 10.0, &[vec![0.0; 2]], Some(&[1])).is_err());
    assert!(
        write_animated_gltf(&src, &dir.path().join("x.obj"), 10.0, &[vec![0.0; 2]], None).is_err()
    );
    assert!(!out.exists());
}

/// `KUCHIPAKU_GLTF_VALIDATOR=/path/containing/node_modules cargo test -p kuchipaku-morph --test export -- --ignored`
/// The ICT face's mouth rig with point 0 lifted along y and point 3 pushed along x over
/// `n` frames (ΔM as control offsets).
fn controls(face: &Face, n: usize) -> (ControlRig, Vec<Vec<[f32; 3]>>) {
    let mapping = Character::load(&root().join("../../assets/face/ict_face_arkit.mapping.json"))
        .expect("mapping");
    let rig = ControlRig::for_mouth(face, &mapping).expect("mouth rig");
    let lift = face.bounds.extent() * 0.02;
    let offsets = (0..n)
        .map(|f| {
            let mut o = vec![[0.0f32; 3]; rig.points.len()];
            o[0][1] = lift * f as f32 / (n - 1) as f32;
            o[3][0] = -lift * 0.5;
            o
        })
        .collect();
    (rig, offsets)
}

#[test]
fn control_offsets_become_morph_targets_that_move_the_vertices_as_the_rig_does() {
    let face = Face::load(&ict()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("controls.glb");
    let n = 12;
    let w = frames(face.targets.len(), n);
    let (rig, offsets) = controls(&face, n);
    let control = ControlFrames {
        rig: &rig,
        offsets: &offsets,
    };
    write_animated_gltf_controlled(&ict(), &out, 30.0, &w, None, Some(control)).unwrap();
    let exported = Face::load(&out).unwrap();
    let names: Vec<&str> = exported.target_names()[face.targets.len()..]
        .iter()
        .map(String::as_str)
        .collect();
    assert_eq!(names, ["kuchipaku_control_0_y", "kuchipaku_control_3_x"]);

    // The animation's weights for a frame, blended on the exported face, give the vertices the
    // viewer shows: the morph blend plus the rig's deformation.
    let bytes = std::fs::read(&out).unwrap();
    let json = glb_json(&bytes);
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let output = &json["accessors"][json["animations"][0]["samplers"][0]["output"]
        .as_u64()
        .unwrap() as usize];
    let view = &json["bufferViews"][output["bufferView"].as_u64().unwrap() as usize];
    let start = 20 + json_len + 8 + view["byteOffset"].as_u64().unwrap_or(0) as usize;
    let k = exported.targets.len();
    let mut exported_blend = CpuBlender::new(&exported);
    let mut reference = CpuBlender::new(&face);
    for f in [0, 5, n - 1] {
        let anim: Vec<f32> = (0..k)
            .map(|i| {
                let at = start + (f * k + i) * 4;
                f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
            })
            .collect();
        assert_eq!(&anim[..face.targets.len()], w[f].as_slice());
        let got = exported_blend.blend(&anim).unwrap().clone();
        let mut want = reference.blend(&w[f]).unwrap().clone();
        rig.apply(&mut want, &offsets[f]).unwrap();
        let worst = got
            .positions
            .iter()
            .zip(&want.positions)
            .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
            .fold(0.0f32, f32::max);
        assert!(
            worst < face.bounds.extent() * 1e-5,
            "frame {f}: off by {worst}"
        );
        if f == n - 1 {
            let v = rig.points[0].vertex as usize;
            let base = reference.blend(&w[f]).unwrap().positions[v];
            assert!(got.positions[v][1] - base[1] > face.bounds.extent() * 0.015);
        }
    }
}

/// The Khronos validator's folder (with node_modules/gltf-validator), or why the test cannot
/// run: a skip says so on stderr, and fails under CI=true.
fn validator() -> Option<PathBuf> {
    match std::env::var_os("KUCHIPAKU_GLTF_VALIDATOR") {
        Some(dir) if Path::new(&dir).join("node_modules/gltf-validator").is_dir() => {
            Some(PathBuf::from(dir))
        }
        found => {
            let why = match found {
                Some(dir) => format!(
                    "{}/node_modules/gltf-validator does not exist",
                    Path::new(&dir).display()
                ),
                None => "KUCHIPAKU_GLTF_VALIDATOR is not set (scripts/check.sh sets it)".into(),
            };
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "the glTF validator must run in CI: {why}"
            );
            eprintln!("skipped: the Khronos glTF validator: {why}");
            None
        }
    }
}

#[test]
fn exports_pass_the_khronos_validator() {
    let Some(modules) = validator() else {
        return;
    };
    let face = Face::load(&ict()).unwrap();
    let dir = std::env::var("KUCHIPAKU_EXPORT_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| std::env::temp_dir());
    let glb = dir.join("kuchipaku_export_all.glb");
    let gltf = dir.join("kuchipaku_export_keys.gltf");
    let controlled = dir.join("kuchipaku_export_controls.glb");
    let w = frames(face.targets.len(), 60);
    write_animated_gltf(&ict(), &glb, 30.0, &w, None).unwrap();
    write_animated_gltf(&ict(), &gltf, 30.0, &w, Some(&[0, 10, 20, 35, 59])).unwrap();
    let (rig, offsets) = controls(&face, 60);
    let control = ControlFrames {
        rig: &rig,
        offsets: &offsets,
    };
    write_animated_gltf_controlled(&ict(), &controlled, 30.0, &w, None, Some(control)).unwrap();
    let status = std::process::Command::new("node")
        .arg(root().join("tests/validate_gltf.cjs"))
        .arg(&glb)
        .arg(&gltf)
        .arg(&controlled)
        .env("NODE_PATH", modules.join("node_modules"))
        .status()
        .expect("node runs (install nodejs)");
    assert!(status.success(), "gltf-validator reported errors");
}
