//! Writes a face with one glTF animation: a LINEAR `weights` channel on the node that shows the
//! morphed mesh, sampled at every frame or only at given key frames.
//!
//! The output is self-contained: all buffers of the source are merged into one (the GLB BIN
//! chunk, or a base64 `data:` URI for `.gltf`), external images are embedded, existing
//! animations are replaced. Key frame `n` is placed at the centre of its frame,
//! `(n + 0.5) / fps` seconds, matching the track's time convention.

use crate::document::Document;
use crate::error::{Error, Result};
use crate::face::Face;
use serde_json::{Value, json};
use std::io::Write;
use std::path::Path;

/// See the module docs. `keys`, when given, are frame indices (any order, duplicates ignored).
pub fn write_animated_gltf(
    face_path: &Path,
    out: &Path,
    fps: f64,
    frame_weights: &[Vec<f32>],
    keys: Option<&[u32]>,
) -> Result<()> {
    let doc = Document::load(face_path)?;
    let face = Face::from_document(&doc)?;
    let node = face.node_index.ok_or_else(|| {
        Error::invalid(
            face_path,
            "no node shows the morphed mesh, so nothing can be animated",
        )
    })?;
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Error::Input(format!("fps {fps} must be positive")));
    }
    if frame_weights.is_empty() {
        return Err(Error::Input("no frames to export".into()));
    }
    for w in frame_weights {
        face.check_weights(w)?;
    }
    let frames: Vec<u32> = match keys {
        Some(k) => {
            let mut k = k.to_vec();
            k.sort_unstable();
            k.dedup();
            if k.is_empty() {
                return Err(Error::Input("key frame list is empty".into()));
            }
            if let Some(&bad) = k.iter().find(|&&f| f as usize >= frame_weights.len()) {
                return Err(Error::Input(format!(
                    "key frame {bad} is past the last frame ({})",
                    frame_weights.len() - 1
                )));
            }
            k
        }
        None => (0..frame_weights.len() as u32).collect(),
    };
    let glb = match out.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("glb") => true,
        Some(e) if e.eq_ignore_ascii_case("gltf") => false,
        _ => {
            return Err(Error::Input(format!(
                "{}: output must end in .glb or .gltf",
                out.display()
            )));
        }
    };

    // The file's own JSON rather than `gltf::json::Root` serialised again: the typed model has
    // no field for some of what a face carries (unknown properties, extras deep inside), and
    // the exporter promises to keep everything it does not touch.
    let mut json: Value = serde_json::from_slice(&doc.json).map_err(|source| Error::Json {
        path: face_path.to_path_buf(),
        source,
    })?;
    let mut bin: Vec<u8> = Vec::new();
    let mut offsets = Vec::with_capacity(doc.buffers.len());
    for b in &doc.buffers {
        offsets.push(bin.len() as u64);
        bin.extend_from_slice(b);
        pad(&mut bin, 0);
    }
    let views = json
        .get_mut("bufferViews")
        .and_then(Value::as_array_mut)
        .map(std::mem::take)
        .unwrap_or_default();
    let mut views: Vec<Value> = views
        .into_iter()
        .map(|mut v| {
            let b = v.get("buffer").and_then(Value::as_u64).unwrap_or(0) as usize;
            let off = v.get("byteOffset").and_then(Value::as_u64).unwrap_or(0);
            v["buffer"] = json!(0);
            v["byteOffset"] = json!(off + offsets.get(b).copied().unwrap_or(0));
            v
        })
        .collect();

    // Embed external images so the file stands alone wherever it is written.
    if let Some(images) = json.get_mut("images").and_then(Value::as_array_mut) {
        for img in images {
            let Some(uri) = img.get("uri").and_then(Value::as_str).map(str::to_owned) else {
                continue;
            };
            if uri.starts_with("data:") {
                continue;
            }
            let file = face_path.parent().unwrap_or(Path::new(".")).join(&uri);
            match std::fs::read(&file) {
                Ok(bytes) => {
                    let mime = if uri.to_ascii_lowercase().ends_with(".png") {
                        "image/png"
                    } else {
                        "image/jpeg"
                    };
                    views.push(
                        json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()}),
                    );
                    bin.extend_from_slice(&bytes);
                    pad(&mut bin, 0);
                    let obj = img.as_object_mut();
                    if let Some(obj) = obj {
                        obj.remove("uri");
                        obj.insert("bufferView".into(), json!(views.len() - 1));
                        obj.insert("mimeType".into(), json!(mime));
                    }
                }
                Err(e) => log::warn!(
                    "{}: image {} not embedded: {e}",
                    face_path.display(),
                    file.display()
                ),
            }
        }
    }

    let n_targets = face.targets.len();
    let times: Vec<f32> = frames
        .iter()
        .map(|&f| ((f64::from(f) + 0.5) / fps) as f32)
        .collect();
    let time_offset = bin.len();
    for t in &times {
        bin.extend_from_slice(&t.to_le_bytes());
    }
    let weights_offset = bin.len();
    for &f in &frames {
        for w in &frame_weights[f as usize] {
            bin.extend_from_slice(&w.to_le_bytes());
        }
    }
    pad(&mut bin, 0);
    let tv = views.len();
    views.push(json!({"buffer": 0, "byteOffset": time_offset, "byteLength": times.len() * 4}));
    views.push(json!({"buffer": 0, "byteOffset": weights_offset, "byteLength": frames.len() * n_targets * 4}));
    json["bufferViews"] = Value::Array(views);

    let accessors = json
        .as_object_mut()
        .map(|o| o.entry("accessors").or_insert_with(|| json!([])))
        .and_then(Value::as_array_mut)
        .ok_or_else(|| Error::invalid(face_path, "accessors is not an array"))?;
    let ta = accessors.len();
    let (t_min, t_max) = (times[0], times[times.len() - 1]);
    accessors.push(json!({"bufferView": tv, "componentType": 5126, "count": times.len(), "type": "SCALAR", "min": [t_min], "max": [t_max]}));
    accessors.push(json!({"bufferView": tv + 1, "componentType": 5126, "count": frames.len() * n_targets, "type": "SCALAR"}));
    json["animations"] = json!([{
        "name": "kuchipaku",
        "channels": [{"sampler": 0, "target": {"node": node, "path": "weights"}}],
        "samplers": [{"input": ta, "output": ta + 1, "interpolation": "LINEAR"}],
    }]);
    let mut buffer = json!({"byteLength": bin.len()});
    if !glb {
        buffer["uri"] = json!(format!(
            "data:application/octet-stream;base64,{}",
            crate::base64::encode(&bin)
        ));
    }
    json["buffers"] = json!([buffer]);

    let text = serde_json::to_vec(&json).map_err(|e| Error::Input(format!("JSON: {e}")))?;
    let bytes = if glb { glb_bytes(text, bin) } else { text };
    write_atomic(out, &bytes)
}

fn pad(v: &mut Vec<u8>, byte: u8) {
    while !v.len().is_multiple_of(4) {
        v.push(byte);
    }
}

fn glb_bytes(mut json: Vec<u8>, mut bin: Vec<u8>) -> Vec<u8> {
    pad(&mut json, b' ');
    pad(&mut bin, 0);
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
    out.extend_from_slice(&bin);
    out
}

/// Writes `bytes` to a temporary file beside `path` and renames it over `path`, so readers
/// never see a half-written file.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}
