//! Broken and hostile glTF files give clear errors, never panics; a property test mutates real
//! files at random.

use kuchipaku_morph::{Error, Face};
use proptest::prelude::*;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(p)
}

fn simple_json() -> Value {
    serde_json::from_slice(&std::fs::read(data("SimpleMorph/glTF/SimpleMorph.gltf")).unwrap())
        .unwrap()
}

/// Loads edited JSON as if it were SimpleMorph.gltf (so its .bin files resolve).
fn load_edited(edit: impl FnOnce(&mut Value)) -> Result<Face, Error> {
    let mut j = simple_json();
    edit(&mut j);
    Face::from_bytes(
        &data("SimpleMorph/glTF/SimpleMorph.gltf"),
        &serde_json::to_vec(&j).unwrap(),
    )
}

fn msg(r: Result<Face, Error>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn missing_buffer_file() {
    let m = msg(load_edited(|j| j["buffers"][0]["uri"] = json!("nope.bin")));
    assert!(
        m.contains("SimpleMorph.gltf") && m.contains("nope.bin"),
        "{m}"
    );
}

#[test]
fn out_of_range_indices_and_accessors() {
    let m = msg(load_edited(|j| {
        j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99)
    }));
    assert!(m.contains("accessor 99"), "{m}");
    let m = msg(load_edited(|j| j["accessors"][0]["bufferView"] = json!(42)));
    assert!(m.contains("bufferView 42"), "{m}");
    let m = msg(load_edited(|j| j["accessors"][0]["count"] = json!(1000)));
    assert!(m.contains("do not fit"), "{m}");
}

#[test]
fn absurd_sizes() {
    let m = msg(load_edited(|j| {
        j["accessors"][1]["count"] = json!(4_000_000_000u64)
    }));
    assert!(m.contains("absurd"), "{m}");
    let m = msg(load_edited(|j| {
        j["buffers"][0]["byteLength"] = json!(4_294_967_296u64)
    }));
    assert!(m.contains("claims"), "{m}");
    // A GLB whose header claims 4 GB.
    let mut glb = b"glTF".to_vec();
    glb.extend(2u32.to_le_bytes());
    glb.extend(u32::MAX.to_le_bytes());
    glb.extend([0u8; 32]);
    let m = msg(Face::from_bytes(Path::new("huge.glb"), &glb));
    assert!(m.contains("huge.glb") && m.contains("claims"), "{m}");
}

/// `gltf::Glb::from_slice` subtracts the 12-byte header from the declared length unchecked, and
/// wants a JSON chunk first: both must come back as errors naming the file.
#[test]
fn glb_headers_shorter_than_themselves_and_misordered_chunks() {
    for declared in [0u32, 4, 11] {
        let mut glb = b"glTF".to_vec();
        glb.extend(2u32.to_le_bytes());
        glb.extend(declared.to_le_bytes());
        glb.extend([0u8; 32]);
        let m = msg(Face::from_bytes(Path::new("short.glb"), &glb));
        assert!(m.contains("short.glb") && m.contains("claims"), "{m}");
    }
    let mut glb = b"glTF".to_vec();
    glb.extend(2u32.to_le_bytes());
    glb.extend(28u32.to_le_bytes());
    glb.extend(8u32.to_le_bytes());
    glb.extend(b"BIN\0");
    glb.extend([0u8; 8]);
    let m = msg(Face::from_bytes(Path::new("bin_first.glb"), &glb));
    assert!(m.contains("bin_first.glb") && m.contains("JSON"), "{m}");
}

#[test]
fn unsupported_accessor_types_and_nan() {
    let m = msg(load_edited(|j| j["accessors"][1]["type"] = json!("MAT7")));
    assert!(m.contains("unknown type"), "{m}");
    let m = msg(load_edited(|j| {
        j["accessors"][1]["componentType"] = json!(5130)
    }));
    assert!(m.contains("componentType"), "{m}");
    let m = msg(load_edited(|j| {
        j["extensionsRequired"] = json!(["KHR_draco_mesh_compression"])
    }));
    assert!(m.contains("unsupported"), "{m}");
}

#[test]
fn nan_deltas_are_rejected() {
    // Rewrite the geometry buffer as a data URI with a NaN in the first target's deltas.
    let mut j = simple_json();
    let geom = std::fs::read(data("SimpleMorph/glTF/simpleMorphGeometry.bin")).unwrap();
    let target_acc = j["meshes"][0]["primitives"][0]["targets"][0]["POSITION"]
        .as_u64()
        .unwrap() as usize;
    let view =
        &j["bufferViews"][j["accessors"][target_acc]["bufferView"].as_u64().unwrap() as usize];
    let off = view["byteOffset"].as_u64().unwrap_or(0) as usize
        + j["accessors"][target_acc]["byteOffset"]
            .as_u64()
            .unwrap_or(0) as usize;
    let mut g = geom.clone();
    g[off..off + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let b64 = base64(&g);
    j["buffers"][0]["uri"] = json!(format!("data:application/octet-stream;base64,{b64}"));
    let m = msg(Face::from_bytes(
        &data("SimpleMorph/glTF/SimpleMorph.gltf"),
        &serde_json::to_vec(&j).unwrap(),
    ));
    assert!(m.contains("non-finite"), "{m}");
}

fn base64(d: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in d.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for i in 0..4 {
            s.push(if i <= c.len() {
                A[((n >> (18 - 6 * i)) & 63) as usize] as char
            } else {
                '='
            });
        }
    }
    s
}

#[test]
fn mismatched_target_counts_across_primitives() {
    let path = data("MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf");
    let mut j: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let t = j["meshes"][0]["primitives"][0]["targets"][0].clone();
    j["meshes"][0]["primitives"][1]["targets"]
        .as_array_mut()
        .unwrap()
        .push(t);
    let m = msg(Face::from_bytes(&path, &serde_json::to_vec(&j).unwrap()));
    assert!(m.contains("morph targets"), "{m}");
}

#[test]
fn gltf_without_morph_targets() {
    let r = load_edited(|j| {
        j["meshes"][0]["primitives"][0]
            .as_object_mut()
            .unwrap()
            .remove("targets");
    });
    match r {
        Err(Error::NoMorphTargets { path }) => assert!(path.ends_with("SimpleMorph.gltf")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn garbage_is_an_error() {
    assert!(Face::from_bytes(Path::new("x.gltf"), b"{not json").is_err());
    assert!(Face::from_bytes(Path::new("x.glb"), b"glTF\x02\0\0\0").is_err());
    assert!(Face::from_bytes(Path::new("x.gltf"), b"{}").is_err());
    assert!(Face::load(Path::new("/nonexistent/face.glb")).is_err());
}

#[test]
fn names_and_defaults_are_read() {
    let f = Face::load(&data(
        "MorphInterpolationTest/glTF/MorphInterpolationTest.gltf",
    ))
    .unwrap();
    assert_eq!(f.target_names(), ["aa", "oh"]);
    assert_eq!(f.default_weights, [0.25, 0.5]);
    let f = Face::load(&data("AnimatedMorphCube/glTF/AnimatedMorphCube.gltf")).unwrap();
    assert_eq!(f.target_names(), ["thin", "angle"]);
    let f = Face::load(&data("MorphStressTest/glTF/MorphStressTest.gltf")).unwrap();
    assert_eq!(f.targets.len(), 8);
    assert_eq!(f.primitives.len(), 2);
    // Sparse storage: targets hold fewer deltas than vertices.
    assert!(f.targets.iter().all(|t| t.deltas.len() < f.vertex_count()));
    let f = Face::load(&data("MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf")).unwrap();
    assert_eq!(f.default_weights, [0.5]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Random byte edits of a real GLB and of glTF JSON never panic.
    #[test]
    fn mutated_files_never_panic(edits in proptest::collection::vec((any::<u32>(), any::<u8>()), 1..16), truncate in any::<u16>()) {
        let path = data("MorphStressTest/glTF-Quantized-regen/MorphStressTest.gltf");
        let mut bytes = std::fs::read(&path).unwrap();
        for (at, b) in &edits {
            let i = *at as usize % bytes.len();
            bytes[i] = *b;
        }
        let _ = Face::from_bytes(&path, &bytes);
        let cut = truncate as usize % bytes.len();
        let _ = Face::from_bytes(&path, &bytes[..cut]);
    }

    /// Random numbers in the JSON fields that size and locate data never panic.
    #[test]
    fn mutated_numbers_never_panic(which in 0usize..8, value in prop_oneof![any::<u32>().prop_map(u64::from), Just(u64::MAX), Just(0u64)]) {
        let _ = load_edited(|j| {
            let v = json!(value);
            match which {
                0 => j["accessors"][0]["count"] = v,
                1 => j["accessors"][1]["byteOffset"] = v,
                2 => j["bufferViews"][0]["byteStride"] = v,
                3 => j["bufferViews"][0]["byteLength"] = v,
                4 => j["bufferViews"][1]["byteOffset"] = v,
                5 => j["meshes"][0]["primitives"][0]["indices"] = v,
                6 => j["nodes"][0]["mesh"] = v,
                _ => j["buffers"][0]["byteLength"] = v,
            }
        });
    }
}
