//! A glTF file parsed into the few JSON objects this crate reads, with every buffer resolved
//! (GLB BIN chunk, `data:` URI or a file beside it) and checked against its declared length.

use crate::error::{Error, Result};
use serde::Deserialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Largest buffer or file this crate will read (a header claiming more is treated as corrupt).
pub(crate) const MAX_BYTES: u64 = 1 << 31;

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Root {
    #[serde(default)]
    pub accessors: Vec<Accessor>,
    #[serde(default)]
    pub buffer_views: Vec<BufferView>,
    #[serde(default)]
    pub buffers: Vec<Buffer>,
    #[serde(default)]
    pub meshes: Vec<Mesh>,
    #[serde(default)]
    pub nodes: Vec<Node>,
    #[serde(default)]
    pub materials: Vec<Material>,
    #[serde(default)]
    pub extensions_required: Vec<String>,
    #[serde(default)]
    pub extensions: Option<Value>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Accessor {
    pub buffer_view: Option<usize>,
    #[serde(default)]
    pub byte_offset: u64,
    pub component_type: u32,
    #[serde(default)]
    pub normalized: bool,
    pub count: u64,
    #[serde(rename = "type")]
    pub kind: String,
    pub sparse: Option<Sparse>,
    pub name: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Sparse {
    pub count: u64,
    pub indices: SparseIndices,
    pub values: SparseValues,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct SparseIndices {
    pub buffer_view: usize,
    #[serde(default)]
    pub byte_offset: u64,
    pub component_type: u32,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct SparseValues {
    pub buffer_view: usize,
    #[serde(default)]
    pub byte_offset: u64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct BufferView {
    pub buffer: usize,
    #[serde(default)]
    pub byte_offset: u64,
    pub byte_length: u64,
    pub byte_stride: Option<u64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Buffer {
    pub uri: Option<String>,
    pub byte_length: u64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Mesh {
    #[serde(default)]
    pub primitives: Vec<MeshPrimitive>,
    pub weights: Option<Vec<f32>>,
    pub extras: Option<Value>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct MeshPrimitive {
    #[serde(default)]
    pub attributes: BTreeMap<String, usize>,
    pub indices: Option<usize>,
    pub material: Option<usize>,
    pub mode: Option<u32>,
    #[serde(default)]
    pub targets: Vec<BTreeMap<String, usize>>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Node {
    pub mesh: Option<usize>,
    #[serde(default)]
    pub children: Vec<usize>,
    pub matrix: Option<[f32; 16]>,
    pub translation: Option<[f32; 3]>,
    pub rotation: Option<[f32; 4]>,
    pub scale: Option<[f32; 3]>,
    pub weights: Option<Vec<f32>>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Material {
    pub pbr_metallic_roughness: Option<Pbr>,
    pub name: Option<String>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Pbr {
    pub base_color_factor: Option<[f32; 4]>,
}

/// A parsed glTF/GLB file.
#[derive(Debug, Clone)]
pub(crate) struct Document {
    pub path: PathBuf,
    /// The whole JSON, for the exporter (which keeps everything it does not touch).
    pub json: Value,
    pub root: Root,
    pub buffers: Vec<Vec<u8>>,
}

impl Document {
    pub fn load(path: &Path) -> Result<Self> {
        let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
        if meta.len() > MAX_BYTES {
            return Err(Error::invalid(
                path,
                format!(
                    "file is {} bytes, more than this reader accepts",
                    meta.len()
                ),
            ));
        }
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        Self::from_bytes(path, &bytes)
    }

    /// Parses `.gltf` JSON or `.glb` bytes; `path` names the file in errors and anchors
    /// relative buffer URIs.
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Self> {
        let (json_bytes, bin) = if bytes.starts_with(b"glTF") {
            split_glb(path, bytes)?
        } else {
            (bytes, None)
        };
        let json: Value = serde_json::from_slice(json_bytes).map_err(|source| Error::Json {
            path: path.to_path_buf(),
            source,
        })?;
        let root: Root = serde_json::from_value(json.clone()).map_err(|source| Error::Json {
            path: path.to_path_buf(),
            source,
        })?;
        for ext in &root.extensions_required {
            if !matches!(
                ext.as_str(),
                "KHR_mesh_quantization"
                    | "KHR_materials_unlit"
                    | "KHR_texture_transform"
                    | "KHR_materials_emissive_strength"
            ) {
                return Err(Error::unsupported(
                    path,
                    format!("required extension {ext}"),
                ));
            }
        }
        let mut buffers = Vec::with_capacity(root.buffers.len());
        for (i, b) in root.buffers.iter().enumerate() {
            if b.byte_length > MAX_BYTES {
                return Err(Error::invalid(
                    path,
                    format!("buffer {i} claims {} bytes", b.byte_length),
                ));
            }
            let data = match &b.uri {
                None => {
                    if i != 0 {
                        return Err(Error::invalid(
                            path,
                            format!("buffer {i} has no uri (only buffer 0 may use the GLB chunk)"),
                        ));
                    }
                    bin.map(<[u8]>::to_vec).ok_or_else(|| {
                        Error::invalid(
                            path,
                            "buffer 0 has no uri and the file has no GLB BIN chunk",
                        )
                    })?
                }
                Some(uri) if uri.starts_with("data:") => {
                    let (_, payload) = uri.split_once(";base64,").ok_or_else(|| {
                        Error::unsupported(path, format!("buffer {i}: data URI is not base64"))
                    })?;
                    crate::base64::decode(payload).ok_or_else(|| {
                        Error::invalid(path, format!("buffer {i}: bad base64 in data URI"))
                    })?
                }
                Some(uri) => {
                    let file = path
                        .parent()
                        .unwrap_or(Path::new("."))
                        .join(percent_decode(uri));
                    let len = std::fs::metadata(&file)
                        .map_err(|e| {
                            Error::invalid(
                                path,
                                format!("buffer {i}: cannot open {}: {e}", file.display()),
                            )
                        })?
                        .len();
                    if len < b.byte_length {
                        return Err(Error::invalid(
                            path,
                            format!(
                                "buffer {i}: {} has {len} bytes, byteLength says {}",
                                file.display(),
                                b.byte_length
                            ),
                        ));
                    }
                    std::fs::read(&file).map_err(|e| Error::io(&file, e))?
                }
            };
            if (data.len() as u64) < b.byte_length {
                return Err(Error::invalid(
                    path,
                    format!(
                        "buffer {i} has {} bytes, byteLength says {}",
                        data.len(),
                        b.byte_length
                    ),
                ));
            }
            buffers.push(data);
        }
        Ok(Self {
            path: path.to_path_buf(),
            json,
            root,
            buffers,
        })
    }

    pub fn err(&self, what: impl Into<String>) -> Error {
        Error::invalid(&self.path, what)
    }
}

fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Splits a GLB into its JSON chunk and optional BIN chunk, checking every length.
fn split_glb<'a>(path: &Path, bytes: &'a [u8]) -> Result<(&'a [u8], Option<&'a [u8]>)> {
    let bad = |what: &str| Error::invalid(path, format!("GLB: {what}"));
    let version = read_u32(bytes, 4).ok_or_else(|| bad("truncated header"))?;
    if version != 2 {
        return Err(bad(&format!("version {version}, only 2 is supported")));
    }
    let total = read_u32(bytes, 8).ok_or_else(|| bad("truncated header"))? as usize;
    if total > bytes.len() {
        return Err(bad(&format!(
            "header claims {total} bytes but the file has {}",
            bytes.len()
        )));
    }
    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    while at + 8 <= total {
        let len = read_u32(bytes, at).ok_or_else(|| bad("truncated chunk"))? as usize;
        let kind = read_u32(bytes, at + 4).ok_or_else(|| bad("truncated chunk"))?;
        let start = at + 8;
        let end = start
            .checked_add(len)
            .filter(|&e| e <= total)
            .ok_or_else(|| {
                bad(&format!(
                    "chunk claims {len} bytes past the end of the file"
                ))
            })?;
        match kind {
            0x4E4F_534A if json.is_none() => json = Some(&bytes[start..end]),
            0x004E_4942 if bin.is_none() => bin = Some(&bytes[start..end]),
            _ => {}
        }
        at = end;
    }
    let json = json.ok_or_else(|| bad("no JSON chunk"))?;
    Ok((json, bin))
}

fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%'
            && let Some(hex) = uri.get(i + 1..i + 3)
            && let Ok(v) = u8::from_str_radix(hex, 16)
        {
            out.push(v);
            i += 3;
            continue;
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}
