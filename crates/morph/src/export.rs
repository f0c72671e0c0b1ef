//! Writes a face with one glTF animation: a LINEAR `weights` channel on the node that shows the
//! morphed mesh, sampled at every frame or only at given key frames.
//!
//! The output is self-contained: all buffers of the source are merged into one (the GLB BIN
//! chunk, or a base64 `data:` URI for `.gltf`), external images are embedded, existing
//! animations are replaced. Key frame `n` is placed at the centre of its frame,
//! `(n + 0.5) / fps` seconds, matching the track's time convention.
//!
//! **Control points** ([`write_animated_gltf_controlled`]): glTF has no deformation of its own
//! for them, but theirs is linear in the offsets (`Σ_j φ_vj·ΔM_j`), so each axis of each point
//! whose offset is ever non-zero becomes one more morph target, `kuchipaku_control_<j>_<x|y|z>`:
//! a sparse POSITION delta `φ_vj·s` along that axis (s = the largest |offset| of that axis over
//! the frames), animated with the weight `ΔM_j(t)/s` in [-1, 1] in the same channel as the
//! others. Any glTF player then shows the tweaks exactly at the sampled frames, linearly
//! between them. Normals are not changed (the viewer leaves them as blended too), and the
//! point indices, reach and curves themselves stay in the project file: the glTF carries
//! their effect, not the rig.

use crate::control::{ControlFrames, ControlRig};
use crate::document::Document;
use crate::error::{Error, Result};
use crate::face::Face;
use serde_json::{Value, json};
use std::path::Path;

/// See the module docs. `keys`, when given, are frame indices (any order, duplicates ignored).
pub fn write_animated_gltf(
    face_path: &Path,
    out: &Path,
    fps: f64,
    frame_weights: &[Vec<f32>],
    keys: Option<&[u32]>,
) -> Result<()> {
    write_animated_gltf_controlled(face_path, out, fps, frame_weights, keys, None)
}

/// One added morph target per animated control axis (see the module docs).
struct ControlTarget {
    name: String,
    /// Global vertex, delta.
    deltas: Vec<(u32, [f32; 3])>,
    /// Weight per frame.
    weights: Vec<f32>,
}

fn control_targets(rig: &ControlRig, offsets: &[Vec<[f32; 3]>]) -> Vec<ControlTarget> {
    let mut out = Vec::new();
    for j in 0..rig.points.len() {
        let mut influence = None;
        for (c, axis) in ["x", "y", "z"].iter().enumerate() {
            let scale = offsets
                .iter()
                .map(|o| o.get(j).map_or(0.0, |v| v[c].abs()))
                .fold(0.0f32, f32::max);
            if !(scale > 0.0 && scale.is_finite()) {
                continue;
            }
            let infl = influence.get_or_insert_with(|| rig.point_influence(j));
            let deltas = infl
                .iter()
                .map(|&(v, w)| {
                    let mut d = [0.0f32; 3];
                    d[c] = w * scale;
                    (v, d)
                })
                .collect();
            out.push(ControlTarget {
                name: format!("kuchipaku_control_{j}_{axis}"),
                deltas,
                weights: offsets
                    .iter()
                    .map(|o| o.get(j).map_or(0.0, |v| v[c] / scale))
                    .collect(),
            });
        }
    }
    out
}

/// [`write_animated_gltf`] with control-point offsets per frame (`control.offsets[f]` for
/// `frame_weights[f]`) exported as morph targets of their own (see the module docs).
pub fn write_animated_gltf_controlled(
    face_path: &Path,
    out: &Path,
    fps: f64,
    frame_weights: &[Vec<f32>],
    keys: Option<&[u32]>,
    control: Option<ControlFrames<'_>>,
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
        return Err(Error::BadFps { fps });
    }
    if frame_weights.is_empty() {
        return Err(Error::NoFrames);
    }
    for w in frame_weights {
        face.check_weights(w)?;
    }
    let extra = match control {
        Some(c) => {
            if c.offsets.len() != frame_weights.len() {
                return Err(Error::CountMismatch {
                    what: "frames of control offsets",
                    got: c.offsets.len(),
                    per: "frames of weights",
                    expected: frame_weights.len(),
                });
            }
            if c.rig
                .points
                .first()
                .is_some_and(|p| p.vertex as usize >= face.vertex_count())
            {
                return Err(Error::OtherFace {
                    what: "the control rig and the face",
                });
            }
            control_targets(c.rig, c.offsets)
        }
        None => Vec::new(),
    };
    let frames: Vec<u32> = match keys {
        Some(k) => {
            let mut k = k.to_vec();
            k.sort_unstable();
            k.dedup();
            if k.is_empty() {
                return Err(Error::NoKeys);
            }
            if let Some(&bad) = k.iter().find(|&&f| f as usize >= frame_weights.len()) {
                return Err(Error::KeyPastEnd {
                    key: bad,
                    last: frame_weights.len() - 1,
                });
            }
            k
        }
        None => (0..frame_weights.len() as u32).collect(),
    };
    let glb = match out.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("glb") => true,
        Some(e) if e.eq_ignore_ascii_case("gltf") => false,
        _ => {
            return Err(Error::OutputExtension {
                path: out.to_path_buf(),
            });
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

    if !extra.is_empty() {
        add_control_targets(&mut json, &mut bin, &mut views, &face, &extra, face_path)?;
    }

    let n_targets = face.targets.len() + extra.len();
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
        for t in &extra {
            bin.extend_from_slice(&t.weights[f as usize].to_le_bytes());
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

    let text = serde_json::to_vec(&json).map_err(Error::ExportJson)?;
    let bytes = if glb { glb_bytes(text, bin) } else { text };
    // An export is made again by exporting again: atomic, not forced to disk.
    kuchipaku_atomic::write_bytes(out, &bytes, kuchipaku_atomic::Durability::Renamed)
        .map_err(|e| Error::io(out, e))
}

/// Appends the control targets to every primitive of the face's mesh as sparse POSITION
/// accessors (zeros but for the vertices a point moves), with their names and default weights.
fn add_control_targets(
    json: &mut Value,
    bin: &mut Vec<u8>,
    views: &mut Vec<Value>,
    face: &Face,
    extra: &[ControlTarget],
    face_path: &Path,
) -> Result<()> {
    let bad = || Error::invalid(face_path, "the morphed mesh's JSON is not as read");
    let mut new_accessors = Vec::new();
    let mut per_primitive: Vec<Vec<usize>> = vec![Vec::new(); face.primitives.len()];
    let base_index = json
        .get("accessors")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    for (pi, prim) in face.primitives.iter().enumerate() {
        let first = prim.first_vertex;
        let n = prim.positions.len() as u32;
        for t in extra {
            let local: Vec<(u32, [f32; 3])> = t
                .deltas
                .iter()
                .filter(|(v, _)| (first..first + n).contains(v))
                .map(|&(v, d)| (v - first, d))
                .collect();
            let mut acc = json!({"componentType": 5126, "count": n, "type": "VEC3"});
            // The zeros of the vertices not listed count for min and max too.
            let zero = if local.len() < n as usize {
                0.0
            } else {
                f32::INFINITY
            };
            let (mut lo, mut hi) = ([zero; 3], [-zero; 3]);
            if !local.is_empty() {
                let iv = views.len();
                views.push(
                    json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": local.len() * 4}),
                );
                for (v, _) in &local {
                    bin.extend_from_slice(&v.to_le_bytes());
                }
                pad(bin, 0);
                views.push(
                    json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": local.len() * 12}),
                );
                for (_, d) in &local {
                    for c in 0..3 {
                        bin.extend_from_slice(&d[c].to_le_bytes());
                        lo[c] = lo[c].min(d[c]);
                        hi[c] = hi[c].max(d[c]);
                    }
                }
                acc["sparse"] = json!({
                    "count": local.len(),
                    "indices": {"bufferView": iv, "componentType": 5125},
                    "values": {"bufferView": iv + 1},
                });
            }
            acc["min"] = json!(lo);
            acc["max"] = json!(hi);
            per_primitive[pi].push(base_index + new_accessors.len());
            new_accessors.push(acc);
        }
    }
    let accessors = json
        .as_object_mut()
        .map(|o| o.entry("accessors").or_insert_with(|| json!([])))
        .and_then(Value::as_array_mut)
        .ok_or_else(|| Error::invalid(face_path, "accessors is not an array"))?;
    accessors.extend(new_accessors);

    let mesh = json
        .get_mut("meshes")
        .and_then(|m| m.get_mut(face.mesh_index))
        .ok_or_else(bad)?;
    let prims = mesh
        .get_mut("primitives")
        .and_then(Value::as_array_mut)
        .ok_or_else(bad)?;
    if prims.len() != per_primitive.len() {
        return Err(bad());
    }
    for (p, ids) in prims.iter_mut().zip(&per_primitive) {
        let targets = p
            .get_mut("targets")
            .and_then(Value::as_array_mut)
            .ok_or_else(bad)?;
        targets.extend(ids.iter().map(|&a| json!({"POSITION": a})));
    }
    let zeros = || extra.iter().map(|_| json!(0.0));
    if let Some(w) = mesh.get_mut("weights").and_then(Value::as_array_mut) {
        w.extend(zeros());
    }
    if let Some(names) = mesh
        .get_mut("extras")
        .and_then(|e| e.get_mut("targetNames"))
        .and_then(Value::as_array_mut)
    {
        names.extend(extra.iter().map(|t| json!(t.name)));
    }
    if let Some(nodes) = json.get_mut("nodes").and_then(Value::as_array_mut) {
        for node in nodes {
            if node.get("mesh").and_then(Value::as_u64) == Some(face.mesh_index as u64)
                && let Some(w) = node.get_mut("weights").and_then(Value::as_array_mut)
            {
                w.extend(zeros());
            }
        }
    }
    Ok(())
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
