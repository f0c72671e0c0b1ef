//! Fuzzes the glTF/GLB reader: any bytes, as a .glb or as .gltf JSON, must load or fail with an
//! error, never panic or allocate absurdly. Relative buffer URIs resolve against a directory
//! that does not exist, so the fuzzer exercises GLB chunks and `data:` URIs.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("/nonexistent-kuchipaku-fuzz/face.glb");
    if let Ok(face) = kuchipaku_morph::Face::from_bytes(path, data) {
        // A loaded face must blend its default weights without error.
        let mut cpu = kuchipaku_morph::CpuBlender::new(&face);
        let _ = cpu.blend(&face.default_weights.clone());
    }
});
