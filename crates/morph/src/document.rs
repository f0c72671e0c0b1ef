//! A glTF file parsed by the `gltf` crate (GLB container and typed JSON, without its
//! validation), with every buffer resolved (GLB BIN chunk, `data:` URI or a file beside it) and
//! checked against its declared length.
//!
//! The typed document is used as it comes from serde: indices, counts and offsets in it are
//! whatever the file says, so every reader in this crate checks them itself (`accessor.rs`,
//! `face.rs`) instead of going through `gltf`'s wrapper API, which assumes a validated file.

use crate::error::{Error, Result};
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// Largest buffer or file this crate will read (a header claiming more is treated as corrupt).
pub(crate) const MAX_BYTES: u64 = 1 << 31;

/// A parsed glTF/GLB file.
#[derive(Debug, Clone)]
pub(crate) struct Document {
    pub path: PathBuf,
    /// The JSON text as in the file, for the exporter: it keeps everything it does not touch,
    /// including what the typed model has no field for.
    pub json: Vec<u8>,
    pub root: gltf::json::Root,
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
            (Cow::Borrowed(bytes), None)
        };
        let root = gltf::json::Root::from_slice(&json_bytes).map_err(|source| Error::Json {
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
            let byte_length = b.byte_length.0;
            if byte_length > MAX_BYTES {
                return Err(Error::invalid(
                    path,
                    format!("buffer {i} claims {byte_length} bytes"),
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
                    bin.as_deref().map(<[u8]>::to_vec).ok_or_else(|| {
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
                    if len < byte_length {
                        return Err(Error::invalid(
                            path,
                            format!(
                                "buffer {i}: {} has {len} bytes, byteLength says {byte_length}",
                                file.display(),
                            ),
                        ));
                    }
                    std::fs::read(&file).map_err(|e| Error::io(&file, e))?
                }
            };
            if (data.len() as u64) < byte_length {
                return Err(Error::invalid(
                    path,
                    format!(
                        "buffer {i} has {} bytes, byteLength says {byte_length}",
                        data.len(),
                    ),
                ));
            }
            buffers.push(data);
        }
        Ok(Self {
            path: path.to_path_buf(),
            json: json_bytes.into_owned(),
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

/// A GLB's JSON chunk and optional BIN chunk, borrowed from the file's bytes.
type GlbChunks<'a> = (Cow<'a, [u8]>, Option<Cow<'a, [u8]>>);

/// Splits a GLB into its JSON chunk and optional BIN chunk with `gltf::Glb`, after checking
/// the header ourselves: `Glb::from_slice` subtracts the header size from the declared length
/// unchecked, and its errors do not say which length was wrong.
fn split_glb<'a>(path: &Path, bytes: &'a [u8]) -> Result<GlbChunks<'a>> {
    use gltf::binary::{ChunkType, Error as GlbError};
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
    if total < 12 {
        return Err(bad(&format!(
            "header claims {total} bytes, less than the header itself"
        )));
    }
    let glb = gltf::Glb::from_slice(&bytes[..total]).map_err(|e| match e {
        gltf::Error::Binary(GlbError::ChunkLength { ty, length, .. }) => {
            let name = match ty {
                ChunkType::Json => "JSON",
                ChunkType::Bin => "BIN",
            };
            bad(&format!(
                "{name} chunk claims {length} bytes past the end of the file"
            ))
        }
        gltf::Error::Binary(GlbError::Io(_)) => bad("truncated chunk"),
        gltf::Error::Binary(GlbError::ChunkType(ChunkType::Json)) => {
            bad("a second JSON chunk where the BIN chunk belongs")
        }
        gltf::Error::Binary(GlbError::ChunkType(ChunkType::Bin)) => {
            bad("the first chunk is BIN, it must be JSON")
        }
        other => bad(&other.to_string()),
    })?;
    Ok((glb.json, glb.bin))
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
