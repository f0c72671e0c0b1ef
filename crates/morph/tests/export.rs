//! glTF animation export: structure, round trip, key frames, bad input, and (ignored unless
//! KUCHIPAKU_GLTF_VALIDATOR names a node_modules folder holding `gltf-validator`) the Khronos
//! validator.

use kuchipaku_morph::export::write_animated_gltf;
use kuchipaku_morph::{Error, Face};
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
#[test]
#[ignore = "needs node and npm gltf-validator (KUCHIPAKU_GLTF_VALIDATOR)"]
fn exports_pass_the_khronos_validator() {
    let modules = std::env::var("KUCHIPAKU_GLTF_VALIDATOR").expect("set KUCHIPAKU_GLTF_VALIDATOR");
    let face = Face::load(&ict()).unwrap();
    let dir = std::env::var("KUCHIPAKU_EXPORT_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| std::env::temp_dir());
    let glb = dir.join("kuchipaku_export_all.glb");
    let gltf = dir.join("kuchipaku_export_keys.gltf");
    let w = frames(face.targets.len(), 60);
    write_animated_gltf(&ict(), &glb, 30.0, &w, None).unwrap();
    write_animated_gltf(&ict(), &gltf, 30.0, &w, Some(&[0, 10, 20, 35, 59])).unwrap();
    let status = std::process::Command::new("node")
        .arg(root().join("tests/validate_gltf.cjs"))
        .arg(&glb)
        .arg(&gltf)
        .env("NODE_PATH", Path::new(&modules).join("node_modules"))
        .status()
        .unwrap();
    assert!(status.success(), "gltf-validator reported errors");
}
