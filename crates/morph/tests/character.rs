//! Character mappings: the ICT mapping file, VRM 1.0 and VRM 0.x expressions, composition on the
//! real face.

use kuchipaku_morph::face::Override;
use kuchipaku_morph::{Character, Face, Scene, compose};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn simple() -> (PathBuf, Value) {
    let p = root().join("tests/data/SimpleMorph/glTF/SimpleMorph.gltf");
    let j = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    (p, j)
}

#[test]
fn ict_mapping_loads_and_composes() {
    let face = Face::load(&root().join("../../assets/face/ict_face_arkit.glb")).unwrap();
    let c = Character::load(&root().join("../../assets/face/ict_face_arkit.mapping.json")).unwrap();
    assert_eq!(face.targets.len(), 55);
    for s in ["a", "i", "u", "e", "o", "m_b_p"] {
        assert!(c.mouth_shapes.contains_key(s), "{s}");
    }
    for e in ["joy", "anger", "sorrow", "surprise"] {
        assert!(c.emotions.contains_key(e), "{e}");
    }
    assert!(c.missing_targets(face.target_names()).is_empty());
    let shapes: Vec<String> = ["a", "o"].map(String::from).to_vec();
    let scene = Scene {
        gamma: kuchipaku_morph::Curve::constant(0.5),
        ..Scene::default()
    };
    let w = compose::frame_weights(&c, &face, &shapes, &[1.0, 0.0], &scene, 0.0);
    let jaw = face.target_index("jawOpen").unwrap();
    assert!((w[jaw] - 0.5 * 0.55).abs() < 1e-6);
    // ARKit camelCase tweak reaches the split ICT targets through the alias table.
    let tweaks = BTreeMap::from([("browInnerUp".to_owned(), 0.4f32)]);
    let w = compose::target_weights(
        &c,
        face.target_names(),
        &shapes,
        &[0.0, 0.0],
        1.0,
        &[],
        &tweaks,
    );
    assert!((w[face.target_index("browInnerUp_L").unwrap()] - 0.4).abs() < 1e-6);
    assert!((w[face.target_index("browInnerUp_R").unwrap()] - 0.4).abs() < 1e-6);
}

#[test]
fn mapping_file_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.mapping.json");
    std::fs::write(&p, "{\"visemes_ja\": {\"a\": {\"jawOpen\": \"x\"}}}").unwrap();
    let e = Character::load(&p).unwrap_err().to_string();
    assert!(e.contains("bad.mapping.json"), "{e}");
    assert!(Character::load(&dir.path().join("none.json")).is_err());
}

#[test]
fn vrm1_expressions_become_shapes_and_emotions() {
    let (p, mut j) = simple();
    j["extensionsUsed"] = json!(["VRMC_vrm"]);
    j["extensions"] = json!({"VRMC_vrm": {"specVersion": "1.0", "expressions": {"preset": {
        "aa": {"morphTargetBinds": [{"node": 0, "index": 0, "weight": 1.0}]},
        "oh": {"morphTargetBinds": [{"node": 0, "index": 1, "weight": 0.5}], "isBinary": true},
        "happy": {"morphTargetBinds": [{"node": 0, "index": 1, "weight": 0.8}], "overrideMouth": "block"},
        "sad": {"morphTargetBinds": [{"node": 0, "index": 0, "weight": 0.3}], "overrideMouth": "blend"}
    }}}});
    let face = Face::from_bytes(&p, &serde_json::to_vec(&j).unwrap()).unwrap();
    let c = Character::from_vrm(&face).expect("VRM expressions");
    let names = face.target_names();
    assert_eq!(c.mouth_shapes["a"][&names[0]], 1.0);
    assert_eq!(c.mouth_shapes["o"][&names[1]], 0.5);
    assert!(c.binary.contains("o"));
    assert_eq!(c.emotions["joy"][&names[1]], 0.8);
    assert_eq!(c.mouth_override["joy"], Override::Block);
    assert_eq!(c.mouth_override["sorrow"], Override::Blend);
    let shapes: Vec<String> = ["a", "o"].map(String::from).to_vec();
    // Happy blocks the mouth: only its own target remains.
    let w = compose::target_weights(
        &c,
        names,
        &shapes,
        &[1.0, 0.0],
        1.0,
        &[("joy", 0.5)],
        &BTreeMap::new(),
    );
    assert_eq!(w, [0.0, 0.4]);
    // isBinary: oh at 0.4 is off, at 0.6 fully on.
    let w = compose::target_weights(&c, names, &shapes, &[0.0, 0.4], 1.0, &[], &BTreeMap::new());
    assert_eq!(w, [0.0, 0.0]);
    let w = compose::target_weights(&c, names, &shapes, &[0.0, 0.6], 1.0, &[], &BTreeMap::new());
    assert_eq!(w, [0.0, 0.5]);
}

#[test]
fn vrm0_blend_shape_groups_are_read() {
    let (p, mut j) = simple();
    j["extensions"] = json!({"VRM": {"blendShapeMaster": {"blendShapeGroups": [
        {"presetName": "a", "binds": [{"mesh": 0, "index": 1, "weight": 100}]},
        {"presetName": "joy", "binds": [{"mesh": 0, "index": 0, "weight": 50}]}
    ]}}});
    let face = Face::from_bytes(&p, &serde_json::to_vec(&j).unwrap()).unwrap();
    let c = Character::from_vrm(&face).unwrap();
    assert_eq!(c.mouth_shapes["a"][&face.target_names()[1]], 1.0);
    assert_eq!(c.emotions["joy"][&face.target_names()[0]], 0.5);
    // No VRM: None.
    let plain = Face::load(&p).unwrap();
    assert!(Character::from_vrm(&plain).is_none());
}
