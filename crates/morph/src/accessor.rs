//! Reading glTF accessors into floats or indices, with every offset, stride, count and sparse
//! index bounds-checked against the buffers (no panics, no huge allocations on lying headers).

use crate::document::Document;
use crate::error::Result;
use gltf::json::accessor::{Accessor, GenericComponentType, IndexComponentType};
use gltf::json::validation::Checked;

/// More elements than this in one accessor is treated as corrupt (16M vertices × 4 components).
const MAX_ELEMENTS: u64 = 1 << 24;
/// Most floats an accessor without a bufferView may expand to (64 MB).
const MAX_UNBACKED_VALUES: u64 = 1 << 24;

/// The accessor's element width, or `None` for a type the typed model did not recognise.
fn components(a: &Accessor) -> Option<usize> {
    match a.type_ {
        Checked::Valid(t) => Some(t.multiplicity()),
        Checked::Invalid => None,
    }
}

/// The accessor's componentType as its GL enum, or `None` when unrecognised.
fn component_type(a: &Accessor) -> Option<u32> {
    match a.component_type {
        Checked::Valid(GenericComponentType(c)) => Some(c.as_gl_enum()),
        Checked::Invalid => None,
    }
}

fn component_size(ct: u32) -> Option<usize> {
    Some(match ct {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        5125 | 5126 => 4,
        _ => return None,
    })
}

fn decode(ct: u32, normalized: bool, b: &[u8]) -> f32 {
    match (ct, normalized) {
        (5120, false) => f32::from(b[0] as i8),
        (5120, true) => (f32::from(b[0] as i8) / 127.0).max(-1.0),
        (5121, false) => f32::from(b[0]),
        (5121, true) => f32::from(b[0]) / 255.0,
        (5122, false) => f32::from(i16::from_le_bytes([b[0], b[1]])),
        (5122, true) => (f32::from(i16::from_le_bytes([b[0], b[1]])) / 32767.0).max(-1.0),
        (5123, false) => f32::from(u16::from_le_bytes([b[0], b[1]])),
        (5123, true) => f32::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0,
        (5125, _) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
        _ => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
    }
}

/// The bytes of a buffer view from `offset`, holding `count` elements of `elem` bytes at
/// `stride`; checked against the view and the buffer.
fn view_bytes<'d>(
    doc: &'d Document,
    what: &str,
    view: usize,
    offset: u64,
    count: u64,
    elem: usize,
    allow_stride: bool,
) -> Result<(&'d [u8], usize)> {
    let v = doc
        .root
        .buffer_views
        .get(view)
        .ok_or_else(|| doc.err(format!("{what}: bufferView {view} does not exist")))?;
    let buffer = v.buffer.value();
    let buf = doc
        .buffers
        .get(buffer)
        .ok_or_else(|| doc.err(format!("bufferView {view}: buffer {buffer} does not exist")))?;
    let view_offset = v.byte_offset.map_or(0, |o| o.0);
    let view_length = v.byte_length.0;
    let view_end = view_offset
        .checked_add(view_length)
        .filter(|&e| e <= buf.len() as u64)
        .ok_or_else(|| doc.err(format!("bufferView {view} runs past the end of its buffer")))?;
    let stride = match v.byte_stride.map(|s| s.0 as u64) {
        Some(s) if allow_stride => {
            if s < elem as u64 || s > 252 {
                return Err(doc.err(format!("bufferView {view}: byteStride {s} is invalid")));
            }
            s as usize
        }
        _ => elem,
    };
    let needed = if count == 0 {
        Some(0)
    } else {
        (count - 1)
            .checked_mul(stride as u64)
            .and_then(|b| b.checked_add(elem as u64))
    };
    let start = view_offset.checked_add(offset);
    let end = start.zip(needed).and_then(|(s, n)| s.checked_add(n));
    let (Some(start), Some(_)) = (start, end.filter(|&e| e <= view_end)) else {
        return Err(doc.err(format!(
            "{what}: {count} elements at offset {offset} do not fit in bufferView {view} ({view_length} bytes)"
        )));
    };
    Ok((&buf[start as usize..view_end as usize], stride))
}

/// Reads an accessor as floats, `n` per element (its own component count), applying the
/// normalized-integer rules and sparse substitution. Non-finite values are an error.
pub(crate) fn read_f32(doc: &Document, index: usize) -> Result<(Vec<f32>, usize)> {
    let a: &Accessor = doc
        .root
        .accessors
        .get(index)
        .ok_or_else(|| doc.err(format!("accessor {index} does not exist")))?;
    let what = format!("accessor {index}");
    let n = components(a).ok_or_else(|| doc.err(format!("{what}: unknown type")))?;
    let ct = component_type(a).ok_or_else(|| doc.err(format!("{what}: unknown componentType")))?;
    let cs = component_size(ct).unwrap_or(4);
    let a_count = a.count.0;
    let byte_offset = a.byte_offset.map_or(0, |o| o.0);
    if a_count > MAX_ELEMENTS {
        return Err(doc.err(format!("{what}: count {a_count} is absurdly large")));
    }
    // Data-backed accessors are bounded by the file's size; one without a bufferView (all zeros
    // plus sparse values) is not, so cap what it may make us allocate.
    if a.buffer_view.is_none() && a_count * n as u64 > MAX_UNBACKED_VALUES {
        return Err(doc.err(format!(
            "{what}: count {a_count} without a bufferView is absurdly large"
        )));
    }
    let count = a_count as usize;
    let elem = cs * n;
    let mut out = vec![0.0f32; count * n];
    if let Some(view) = a.buffer_view {
        let (bytes, stride) =
            view_bytes(doc, &what, view.value(), byte_offset, a_count, elem, true)?;
        for i in 0..count {
            for c in 0..n {
                let at = i * stride + c * cs;
                out[i * n + c] = decode(ct, a.normalized, &bytes[at..at + cs]);
            }
        }
    }
    if let Some(sp) = &a.sparse {
        let sp_count = sp.count.0;
        if sp_count > a_count {
            return Err(doc.err(format!(
                "{what}: sparse count {sp_count} exceeds the accessor count {a_count}"
            )));
        }
        let ics = match sp.indices.component_type {
            Checked::Valid(IndexComponentType(c)) => c.size(),
            Checked::Invalid => {
                return Err(doc.err(format!("{what}: unknown sparse index componentType")));
            }
        };
        let (ib, _) = view_bytes(
            doc,
            &what,
            sp.indices.buffer_view.value(),
            sp.indices.byte_offset.0,
            sp_count,
            ics,
            false,
        )?;
        let (vb, _) = view_bytes(
            doc,
            &what,
            sp.values.buffer_view.value(),
            sp.values.byte_offset.0,
            sp_count,
            elem,
            false,
        )?;
        for s in 0..sp_count as usize {
            let raw = &ib[s * ics..s * ics + ics];
            let vi = match ics {
                1 => u64::from(raw[0]),
                2 => u64::from(u16::from_le_bytes([raw[0], raw[1]])),
                _ => u64::from(u32::from_le_bytes([raw[0], raw[1], raw[2], raw[3]])),
            };
            if vi >= a_count {
                return Err(doc.err(format!(
                    "{what}: sparse index {vi} is out of range (count {a_count})"
                )));
            }
            for c in 0..n {
                let at = s * elem + c * cs;
                out[vi as usize * n + c] = decode(ct, a.normalized, &vb[at..at + cs]);
            }
        }
    }
    if let Some(bad) = out.iter().position(|v| !v.is_finite()) {
        return Err(doc.err(format!(
            "{what}: element {} holds a non-finite value",
            bad / n
        )));
    }
    Ok((out, n))
}

/// Reads an accessor that must be `kind` with `n` components, as floats.
pub(crate) fn read_vec(doc: &Document, index: usize, n: usize, what: &str) -> Result<Vec<f32>> {
    let (v, got) = read_f32(doc, index)?;
    if got != n {
        return Err(doc.err(format!(
            "{what} (accessor {index}) has {got} components per element, expected {n}"
        )));
    }
    Ok(v)
}

/// Reads an index accessor (unsigned integer scalars).
pub(crate) fn read_indices(doc: &Document, index: usize) -> Result<Vec<u32>> {
    let a = doc
        .root
        .accessors
        .get(index)
        .ok_or_else(|| doc.err(format!("index accessor {index} does not exist")))?;
    let ct = component_type(a);
    if components(a) != Some(1) || !matches!(ct, Some(5121 | 5123 | 5125)) || a.normalized {
        return Err(Error::unsupported(
            &doc.path,
            format!(
                "index accessor {index} is {}{} {} (need unsigned integer SCALAR)",
                if a.normalized { "normalized " } else { "" },
                match a.type_ {
                    Checked::Valid(t) => format!("{} components", t.multiplicity()),
                    Checked::Invalid => "unknown type".to_owned(),
                },
                ct.map_or_else(|| "unknown componentType".to_owned(), |c| c.to_string()),
            ),
        ));
    }
    // Floats represent u32 inexactly above 2^24: decode the integers directly.
    if a.sparse.is_some() || a.buffer_view.is_none() {
        let (v, _) = read_f32(doc, index)?;
        return Ok(v.into_iter().map(|x| x as u32).collect());
    }
    let count = a.count.0;
    if count > MAX_ELEMENTS * 4 {
        return Err(doc.err(format!(
            "index accessor {index}: count {count} is absurdly large"
        )));
    }
    let cs = ct.and_then(component_size).unwrap_or(4);
    let view = a.buffer_view.map_or(0, |v| v.value());
    let offset = a.byte_offset.map_or(0, |o| o.0);
    let (bytes, _) = view_bytes(doc, "indices", view, offset, count, cs, false)?;
    Ok((0..count as usize)
        .map(|i| {
            let b = &bytes[i * cs..i * cs + cs];
            match cs {
                1 => u32::from(b[0]),
                2 => u32::from(u16::from_le_bytes([b[0], b[1]])),
                _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            }
        })
        .collect())
}

use crate::error::Error;
