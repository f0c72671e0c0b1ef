//! A face: one glTF mesh with morph targets, its primitives concatenated into one vertex range
//! and its targets stored as sparse per-vertex deltas.

use crate::accessor::{read_indices, read_vec};
use crate::document::Document;
use crate::error::{Error, Result};
use glam::{Mat4, Quat, Vec3};
use gltf::json::mesh::{MorphTarget, Semantic};
use gltf::json::validation::Checked;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// A delta whose every component is below this (in the file's units) is dropped at load time.
/// It is far below f32 resolution of any sensible coordinate, so results do not change visibly.
pub const DELTA_EPSILON: f32 = 1e-9;

/// One primitive of the face mesh (a material's part: skin, teeth, eyes…).
#[derive(Debug, Clone)]
pub struct Primitive {
    /// Index of this primitive's first vertex in the face's concatenated vertex arrays.
    pub first_vertex: u32,
    pub positions: Vec<[f32; 3]>,
    /// Unit normals (computed from the triangles when the file has none).
    pub normals: Vec<[f32; 3]>,
    /// Triangle list, local to this primitive's vertices.
    pub indices: Vec<u32>,
    /// `pbrMetallicRoughness.baseColorFactor` of its material (white when absent).
    pub base_color: [f32; 4],
    pub material_name: Option<String>,
}

/// One morph target as sparse deltas over the face's concatenated vertices.
#[derive(Debug, Clone, Default)]
pub struct SparseDeltas {
    /// Vertex indices (global, ascending).
    pub vertices: Vec<u32>,
    pub positions: Vec<[f32; 3]>,
    /// Normal deltas, zero where the target has none.
    pub normals: Vec<[f32; 3]>,
}

impl SparseDeltas {
    pub fn len(&self) -> usize {
        self.vertices.len()
    }
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }
}

#[derive(Debug, Clone)]
pub struct Target {
    pub name: String,
    pub deltas: SparseDeltas,
    /// Largest |component| of any position delta (sizes the fixed-point accumulation).
    pub max_abs_position: f32,
    pub max_abs_normal: f32,
}

/// Axis-aligned bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub min: [f32; 3],
    pub max: [f32; 3],
}

impl Bounds {
    pub fn center(&self) -> [f32; 3] {
        std::array::from_fn(|i| 0.5 * (self.min[i] + self.max[i]))
    }
    pub fn size(&self) -> [f32; 3] {
        std::array::from_fn(|i| self.max[i] - self.min[i])
    }
    /// Length of the diagonal.
    pub fn extent(&self) -> f32 {
        let s = self.size();
        (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt()
    }
    pub(crate) fn of(points: impl IntoIterator<Item = [f32; 3]>) -> Self {
        let mut b = Self {
            min: [f32::INFINITY; 3],
            max: [f32::NEG_INFINITY; 3],
        };
        for p in points {
            for (i, c) in p.into_iter().enumerate() {
                b.min[i] = b.min[i].min(c);
                b.max[i] = b.max[i].max(c);
            }
        }
        if !b.min[0].is_finite() {
            b = Self {
                min: [0.0; 3],
                max: [0.0; 3],
            };
        }
        b
    }
}

/// How a VRM expression overrides the mouth (lip-sync) expressions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Override {
    #[default]
    None,
    /// Mouth expressions are zeroed while this one is > 0.
    Block,
    /// Mouth expressions are scaled by `1 − weight`.
    Blend,
}

/// A VRM expression bound to this face's targets (VRM 1.0 `VRMC_vrm` or VRM 0.x `VRM`).
#[derive(Debug, Clone)]
pub struct VrmExpression {
    /// Preset name as in VRM 1.0 (`aa`, `happy`, …; VRM 0.x presets are translated), or custom.
    pub name: String,
    /// `(target index, weight 0–1)`.
    pub binds: Vec<(usize, f32)>,
    pub is_binary: bool,
    pub override_mouth: Override,
}

/// A face mesh with morph targets.
#[derive(Debug, Clone)]
pub struct Face {
    pub path: PathBuf,
    pub primitives: Vec<Primitive>,
    pub targets: Vec<Target>,
    target_names: Vec<String>,
    /// `node.weights`, else `mesh.weights`, else zeros.
    pub default_weights: Vec<f32>,
    /// World transform of the first node showing the mesh (column-major); carries the
    /// dequantization of KHR_mesh_quantization files.
    pub transform: [f32; 16],
    /// Bounds of the undeformed mesh after `transform`.
    pub bounds: Bounds,
    /// glTF index of the mesh and of the node that shows it.
    pub mesh_index: usize,
    pub node_index: Option<usize>,
    pub vrm_expressions: Vec<VrmExpression>,
    vertex_count: usize,
}

impl Face {
    /// Loads the mesh with morph targets from a `.glb` or `.gltf` file (the one most used by VRM
    /// expressions when present, else the first).
    pub fn load(path: &Path) -> Result<Self> {
        let doc = Document::load(path)?;
        Self::from_document(&doc)
    }

    /// Same as [`Face::load`] from bytes already in memory; `path` names the file in errors and
    /// anchors relative buffer URIs.
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Self> {
        let doc = Document::from_bytes(path, bytes)?;
        Self::from_document(&doc)
    }

    pub(crate) fn from_document(doc: &Document) -> Result<Self> {
        let root = &doc.root;
        let morphed: Vec<usize> = root
            .meshes
            .iter()
            .enumerate()
            .filter(|(_, m)| m.primitives.iter().any(|p| !targets_of(p).is_empty()))
            .map(|(i, _)| i)
            .collect();
        if morphed.is_empty() {
            return Err(Error::NoMorphTargets {
                path: doc.path.clone(),
            });
        }
        let vrm_raw = vrm_binds(doc);
        let mesh_index = morphed
            .iter()
            .copied()
            .max_by_key(|&m| {
                let uses = vrm_raw
                    .iter()
                    .flat_map(|e| &e.binds)
                    .filter(|b| b.0 == m)
                    .count();
                // Ties go to the first mesh.
                (uses, std::cmp::Reverse(m))
            })
            .unwrap_or(morphed[0]);
        let mesh = &root.meshes[mesh_index];
        let n_targets = targets_of(&mesh.primitives[0]).len();
        for (pi, p) in mesh.primitives.iter().enumerate() {
            if targets_of(p).len() != n_targets {
                return Err(doc.err(format!(
                    "mesh {mesh_index}: primitive {pi} has {} morph targets, primitive 0 has {n_targets}",
                    targets_of(p).len()
                )));
            }
        }

        let mut primitives = Vec::new();
        let mut per_target: Vec<SparseDeltas> = vec![SparseDeltas::default(); n_targets];
        let mut first_vertex = 0u32;
        for (pi, p) in mesh.primitives.iter().enumerate() {
            let what = format!("mesh {mesh_index} primitive {pi}");
            let pos_acc = attribute(p, Semantic::Positions)
                .ok_or_else(|| doc.err(format!("{what} has no POSITION")))?;
            let positions = to_vec3(&read_vec(doc, pos_acc, 3, &format!("{what} POSITION"))?);
            let n = positions.len();
            let mode = match p.mode {
                Checked::Valid(m) => m.as_gl_enum(),
                Checked::Invalid => {
                    return Err(Error::unsupported(
                        &doc.path,
                        format!("{what}: unknown mode"),
                    ));
                }
            };
            let indices = match (p.indices.map(|i| i.value()), mode) {
                (_, 0..=3) => {
                    log::warn!(
                        "{}: {what}: points/lines are blended but not drawn",
                        doc.path.display()
                    );
                    Vec::new()
                }
                (Some(ia), _) => read_indices(doc, ia)?,
                (None, _) => (0..n as u32).collect(),
            };
            if let Some(bad) = indices.iter().find(|&&i| i as usize >= n) {
                return Err(doc.err(format!(
                    "{what}: index {bad} is out of range ({n} vertices)"
                )));
            }
            let indices = match mode {
                4 => indices[..indices.len() / 3 * 3].to_vec(),
                5 => strip_to_list(&indices),
                6 => fan_to_list(&indices),
                0..=3 => Vec::new(),
                m => return Err(Error::unsupported(&doc.path, format!("{what}: mode {m}"))),
            };
            let normals = match attribute(p, Semantic::Normals) {
                Some(a) => {
                    let v = to_vec3(&read_vec(doc, a, 3, &format!("{what} NORMAL"))?);
                    check_count(doc, &what, "NORMAL", v.len(), n)?;
                    v.into_iter().map(normalize_or_up).collect()
                }
                None => smooth_normals(&positions, &indices),
            };
            for (k, t) in targets_of(p).iter().enumerate() {
                let dp = match t.positions.map(|a| a.value()) {
                    Some(a) => {
                        let v = to_vec3(&read_vec(
                            doc,
                            a,
                            3,
                            &format!("{what} target {k} POSITION"),
                        )?);
                        check_count(doc, &what, "target POSITION", v.len(), n)?;
                        Some(v)
                    }
                    None => None,
                };
                let dn = match (
                    t.normals.map(|a| a.value()),
                    attribute(p, Semantic::Normals).is_some(),
                ) {
                    (Some(a), true) => {
                        let v =
                            to_vec3(&read_vec(doc, a, 3, &format!("{what} target {k} NORMAL"))?);
                        check_count(doc, &what, "target NORMAL", v.len(), n)?;
                        Some(v)
                    }
                    _ => None,
                };
                let sd = &mut per_target[k];
                for v in 0..n {
                    let p3 = dp.as_ref().map_or([0.0; 3], |d| d[v]);
                    let n3 = dn.as_ref().map_or([0.0; 3], |d| d[v]);
                    if p3.iter().chain(&n3).any(|c| c.abs() > DELTA_EPSILON) {
                        sd.vertices.push(first_vertex + v as u32);
                        sd.positions.push(p3);
                        sd.normals.push(n3);
                    }
                }
            }
            let (base_color, material_name) = p
                .material
                .and_then(|m| root.materials.get(m.value()))
                .map_or(([1.0; 4], None), |m| {
                    (m.pbr_metallic_roughness.base_color_factor.0, m.name.clone())
                });
            primitives.push(Primitive {
                first_vertex,
                positions,
                normals,
                indices,
                base_color,
                material_name,
            });
            first_vertex = first_vertex
                .checked_add(n as u32)
                .filter(|&v| v <= 1 << 26)
                .ok_or_else(|| doc.err("the mesh has absurdly many vertices"))?;
        }

        let names = target_names(doc, mesh_index, n_targets);
        let targets: Vec<Target> = per_target
            .into_iter()
            .zip(&names)
            .map(|(deltas, name)| {
                let max_abs = |v: &[[f32; 3]]| {
                    v.iter()
                        .flat_map(|d| d.iter())
                        .fold(0.0f32, |m, c| m.max(c.abs()))
                };
                Target {
                    name: name.clone(),
                    max_abs_position: max_abs(&deltas.positions),
                    max_abs_normal: max_abs(&deltas.normals),
                    deltas,
                }
            })
            .collect();

        let node_index = root
            .nodes
            .iter()
            .position(|n| n.mesh.map(|m| m.value()) == Some(mesh_index));
        let mut default_weights = vec![0.0; n_targets];
        let chosen = node_index
            .and_then(|n| root.nodes[n].weights.clone())
            .or_else(|| mesh.weights.clone());
        if let Some(w) = chosen {
            if w.len() != n_targets {
                return Err(doc.err(format!(
                    "mesh {mesh_index}: default weights have {} entries for {n_targets} targets",
                    w.len()
                )));
            }
            if w.iter().any(|x| !x.is_finite()) {
                return Err(doc.err(format!("mesh {mesh_index}: non-finite default weight")));
            }
            default_weights = w;
        }
        let m = node_index.map_or(Mat4::IDENTITY, |n| world_matrix(doc, n));
        let bounds = Bounds::of(primitives.iter().flat_map(|p| {
            p.positions
                .iter()
                .map(move |q| m.transform_point3(Vec3::from(*q)).to_array())
        }));

        let vrm_expressions = vrm_raw
            .into_iter()
            .map(|e| VrmExpression {
                name: e.name,
                binds: e
                    .binds
                    .into_iter()
                    .filter(|&(mi, ti, _)| mi == mesh_index && ti < n_targets)
                    .map(|(_, ti, w)| (ti, w))
                    .collect(),
                is_binary: e.is_binary,
                override_mouth: e.override_mouth,
            })
            .collect();

        Ok(Self {
            path: doc.path.clone(),
            primitives,
            targets,
            target_names: names,
            default_weights,
            transform: m.to_cols_array(),
            bounds,
            mesh_index,
            node_index,
            vrm_expressions,
            vertex_count: first_vertex as usize,
        })
    }

    /// Target names: `mesh.extras.targetNames`, else the POSITION accessors' names, else
    /// `target_<k>`.
    pub fn target_names(&self) -> &[String] {
        &self.target_names
    }

    pub fn target_index(&self, name: &str) -> Option<usize> {
        self.target_names.iter().position(|n| n == name)
    }

    /// Vertices of all primitives together.
    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// Sum of the sparse delta counts of all targets.
    pub fn delta_count(&self) -> usize {
        self.targets.iter().map(|t| t.deltas.len()).sum()
    }

    /// Base positions of all primitives, concatenated.
    pub fn base_positions(&self) -> Vec<[f32; 3]> {
        self.primitives
            .iter()
            .flat_map(|p| p.positions.iter().copied())
            .collect()
    }

    pub fn base_normals(&self) -> Vec<[f32; 3]> {
        self.primitives
            .iter()
            .flat_map(|p| p.normals.iter().copied())
            .collect()
    }

    /// Bounds (after `transform`) of the vertices that the given targets move, e.g. the mouth
    /// region from the targets of the mouth shapes. A vertex counts when a target moves it by at
    /// least `fraction` of that target's largest delta. `None` if they move nothing.
    pub fn target_bounds(&self, targets: &[usize], fraction: f32) -> Option<Bounds> {
        let m = Mat4::from_cols_array(&self.transform);
        let base = self.base_positions();
        let mut moved: Vec<[f32; 3]> = Vec::new();
        for &k in targets {
            let Some(t) = self.targets.get(k) else {
                continue;
            };
            let thresh = t.max_abs_position * fraction;
            for (&v, d) in t.deltas.vertices.iter().zip(&t.deltas.positions) {
                if d.iter().any(|c| c.abs() > thresh) {
                    moved.push(m.transform_point3(Vec3::from(base[v as usize])).to_array());
                }
            }
        }
        (!moved.is_empty()).then(|| Bounds::of(moved))
    }

    /// Checks a weight vector against this face: right length, finite values.
    pub fn check_weights(&self, weights: &[f32]) -> Result<()> {
        check_weights(self.targets.len(), weights)
    }

    /// A face built in memory (benchmarks, tests, procedural content).
    pub fn from_parts(
        path: PathBuf,
        primitives: Vec<Primitive>,
        targets: Vec<Target>,
    ) -> Result<Self> {
        let mut first = 0u32;
        let mut fixed = primitives;
        for p in &mut fixed {
            p.first_vertex = first;
            if p.normals.len() != p.positions.len() {
                return Err(Error::invalid(
                    &path,
                    "normals and positions differ in count",
                ));
            }
            first += p.positions.len() as u32;
        }
        for t in &targets {
            if t.deltas.vertices.iter().any(|&v| v >= first)
                || t.deltas.positions.len() != t.deltas.len()
                || t.deltas.normals.len() != t.deltas.len()
            {
                return Err(Error::invalid(
                    &path,
                    format!("target {} is malformed", t.name),
                ));
            }
        }
        let bounds = Bounds::of(fixed.iter().flat_map(|p| p.positions.iter().copied()));
        Ok(Self {
            path,
            target_names: targets.iter().map(|t| t.name.clone()).collect(),
            default_weights: vec![0.0; targets.len()],
            primitives: fixed,
            targets,
            transform: Mat4::IDENTITY.to_cols_array(),
            bounds,
            mesh_index: 0,
            node_index: None,
            vrm_expressions: Vec::new(),
            vertex_count: first as usize,
        })
    }
}

pub(crate) fn check_weights(n_targets: usize, weights: &[f32]) -> Result<()> {
    if weights.len() != n_targets {
        return Err(Error::WeightCount {
            expected: n_targets,
            got: weights.len(),
        });
    }
    if let Some((index, &value)) = weights.iter().enumerate().find(|(_, w)| !w.is_finite()) {
        return Err(Error::BadWeight { index, value });
    }
    Ok(())
}

fn check_count(doc: &Document, what: &str, attr: &str, got: usize, n: usize) -> Result<()> {
    if got == n {
        Ok(())
    } else {
        Err(doc.err(format!(
            "{what}: {attr} has {got} elements but POSITION has {n}"
        )))
    }
}

fn to_vec3(flat: &[f32]) -> Vec<[f32; 3]> {
    flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

fn normalize_or_up(n: [f32; 3]) -> [f32; 3] {
    let v = Vec3::from(n);
    let l = v.length();
    if l > 1e-20 {
        (v / l).to_array()
    } else {
        [0.0, 0.0, 1.0]
    }
}

fn strip_to_list(ix: &[u32]) -> Vec<u32> {
    let mut out = Vec::new();
    for i in 2..ix.len() {
        if i % 2 == 0 {
            out.extend([ix[i - 2], ix[i - 1], ix[i]]);
        } else {
            out.extend([ix[i - 1], ix[i - 2], ix[i]]);
        }
    }
    out
}

fn fan_to_list(ix: &[u32]) -> Vec<u32> {
    let mut out = Vec::new();
    for i in 2..ix.len() {
        out.extend([ix[0], ix[i - 1], ix[i]]);
    }
    out
}

/// Area-weighted vertex normals, for primitives stored without NORMAL.
pub(crate) fn smooth_normals(positions: &[[f32; 3]], indices: &[u32]) -> Vec<[f32; 3]> {
    let mut acc = vec![Vec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        let (pa, pb, pc) = (
            Vec3::from(positions[a]),
            Vec3::from(positions[b]),
            Vec3::from(positions[c]),
        );
        let n = (pb - pa).cross(pc - pa);
        acc[a] += n;
        acc[b] += n;
        acc[c] += n;
    }
    acc.into_iter()
        .map(|n| normalize_or_up(n.to_array()))
        .collect()
}

/// The primitive's morph targets (none when the file has no `targets`).
fn targets_of(p: &gltf::json::mesh::Primitive) -> &[MorphTarget] {
    p.targets.as_deref().unwrap_or(&[])
}

/// The accessor index of one of the primitive's attributes.
fn attribute(p: &gltf::json::mesh::Primitive, semantic: Semantic) -> Option<usize> {
    p.attributes
        .get(&Checked::Valid(semantic))
        .map(|a| a.value())
}

fn target_names(doc: &Document, mesh_index: usize, n: usize) -> Vec<String> {
    let mesh = &doc.root.meshes[mesh_index];
    // The typed model keeps `extras` as raw JSON text; only a valid `targetNames` is used.
    let extras: Option<Value> = mesh
        .extras
        .as_ref()
        .and_then(|raw| serde_json::from_str(raw.get()).ok());
    if let Some(Value::Array(names)) = extras.as_ref().and_then(|e| e.get("targetNames"))
        && names.len() == n
        && names.iter().all(Value::is_string)
    {
        return names
            .iter()
            .map(|v| v.as_str().unwrap_or_default().to_owned())
            .collect();
    }
    let from_accessors: Vec<Option<String>> = targets_of(&mesh.primitives[0])
        .iter()
        .map(|t| {
            t.positions
                .and_then(|a| doc.root.accessors.get(a.value()))
                .and_then(|a| a.name.clone())
        })
        .collect();
    let mut seen = std::collections::BTreeSet::new();
    (0..n)
        .map(|k| match from_accessors.get(k).cloned().flatten() {
            Some(name) if seen.insert(name.clone()) => name,
            _ => format!("target_{k}"),
        })
        .collect()
}

fn local_matrix(node: &gltf::json::Node) -> Mat4 {
    if let Some(m) = node.matrix {
        return Mat4::from_cols_array(&m);
    }
    let t = Vec3::from(node.translation.unwrap_or([0.0; 3]));
    let r = node
        .rotation
        .map_or(Quat::IDENTITY, |q| Quat::from_array(q.0).normalize());
    let s = Vec3::from(node.scale.unwrap_or([1.0; 3]));
    Mat4::from_scale_rotation_translation(s, r, t)
}

fn world_matrix(doc: &Document, node: usize) -> Mat4 {
    let nodes = &doc.root.nodes;
    let parent_of = |c: usize| {
        nodes.iter().position(|n| {
            n.children
                .as_deref()
                .is_some_and(|ch| ch.iter().any(|i| i.value() == c))
        })
    };
    let mut m = local_matrix(&nodes[node]);
    let mut at = node;
    // Bounded walk: a malformed file may contain a cycle.
    for _ in 0..nodes.len() {
        match parent_of(at) {
            Some(p) => {
                m = local_matrix(&nodes[p]) * m;
                at = p;
            }
            None => break,
        }
    }
    if m.is_finite() { m } else { Mat4::IDENTITY }
}

struct RawExpression {
    name: String,
    /// (mesh, target, weight 0–1)
    binds: Vec<(usize, usize, f32)>,
    is_binary: bool,
    override_mouth: Override,
}

/// Expressions of VRM 1.0 (`VRMC_vrm`) or VRM 0.x (`VRM`), binds resolved to meshes.
fn vrm_binds(doc: &Document) -> Vec<RawExpression> {
    // VRM is no extension the typed model knows: its JSON stays in `others`, as in the file.
    let Some(ext) = doc.root.extensions.as_ref().map(|e| &e.others) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    if let Some(exprs) = ext.get("VRMC_vrm").and_then(|v| v.get("expressions")) {
        for group in ["preset", "custom"] {
            let Some(Value::Object(map)) = exprs.get(group) else {
                continue;
            };
            for (name, e) in map {
                let binds = e
                    .get("morphTargetBinds")
                    .and_then(Value::as_array)
                    .map(|bs| {
                        bs.iter()
                            .filter_map(|b| {
                                let node = b.get("node")?.as_u64()? as usize;
                                let mesh = doc.root.nodes.get(node)?.mesh?.value();
                                let index = b.get("index")?.as_u64()? as usize;
                                let w =
                                    b.get("weight").and_then(Value::as_f64).unwrap_or(1.0) as f32;
                                w.is_finite().then_some((mesh, index, w.clamp(0.0, 1.0)))
                            })
                            .collect()
                    })
                    .unwrap_or_default();
                let override_mouth = match e.get("overrideMouth").and_then(Value::as_str) {
                    Some("block") => Override::Block,
                    Some("blend") => Override::Blend,
                    _ => Override::None,
                };
                out.push(RawExpression {
                    name: name.clone(),
                    binds,
                    is_binary: e.get("isBinary").and_then(Value::as_bool).unwrap_or(false),
                    override_mouth,
                });
            }
        }
    } else if let Some(groups) = ext
        .get("VRM")
        .and_then(|v| v.get("blendShapeMaster"))
        .and_then(|v| v.get("blendShapeGroups"))
        .and_then(Value::as_array)
    {
        for g in groups {
            let preset = g
                .get("presetName")
                .and_then(Value::as_str)
                .unwrap_or("unknown");
            let name = match preset {
                "a" => "aa",
                "i" => "ih",
                "u" => "ou",
                "e" => "ee",
                "o" => "oh",
                "joy" => "happy",
                "angry" => "angry",
                "sorrow" => "sad",
                "fun" => "relaxed",
                "unknown" => g.get("name").and_then(Value::as_str).unwrap_or("unknown"),
                other => other,
            }
            .to_owned();
            let binds = g
                .get("binds")
                .and_then(Value::as_array)
                .map(|bs| {
                    bs.iter()
                        .filter_map(|b| {
                            let mesh = b.get("mesh")?.as_u64()? as usize;
                            let index = b.get("index")?.as_u64()? as usize;
                            // VRM 0.x weights are 0–100.
                            let w = b.get("weight").and_then(Value::as_f64).unwrap_or(100.0) as f32
                                / 100.0;
                            w.is_finite().then_some((mesh, index, w.clamp(0.0, 1.0)))
                        })
                        .collect()
                })
                .unwrap_or_default();
            out.push(RawExpression {
                name,
                binds,
                is_binary: g.get("isBinary").and_then(Value::as_bool).unwrap_or(false),
                override_mouth: Override::None,
            });
        }
    }
    out
}
