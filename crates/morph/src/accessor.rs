//! Reading glTF accessors into floats or indices, with every offset, stride, count and sparse
//! index bounds-checked against the buffers (no panics, no huge allocations on lying headers).

use crate::document::{Accessor, Document};
use crate::error::Result;

/// More elements than this in one accessor is treated as corrupt (16M vertices × 4 components).
const MAX_ELEMENTS: u64 = 1 << 24;
/// Most floats an accessor without a bufferView may expand to (64 MB).
const MAX_UNBACKED_VALUES: u64 = 1 << 24;

pub(crate) fn components(kind: &str) -> Option<usize> {
    Some(match kind {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        "MAT2" => 4,
        "MAT3" => 9,
        "MAT4" => 16,
        _ => return None,
    })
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
    let buf = doc.buffers.get(v.buffer).ok_or_else(|| {
        doc.err(format!(
            "bufferView {view}: buffer {} does not exist",
            v.buffer
        ))
    })?;
    let view_end = v
        .byte_offset
        .checked_add(v.byte_length)
        .filter(|&e| e <= buf.len() as u64)
        .ok_or_else(|| doc.err(format!("bufferView {view} runs past the end of its buffer")))?;
    let stride = match v.byte_stride {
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
    let start = v.byte_offset.checked_add(offset);
    let end = start.zip(needed).and_then(|(s, n)| s.checked_add(n));
    let (Some(start), Some(_)) = (start, end.filter(|&e| e <= view_end)) else {
        return Err(doc.err(format!(
            "{what}: {count} elements at offset {offset} do not fit in bufferView {view} ({} bytes)",
            v.byte_length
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
    let n =
        components(&a.kind).ok_or_else(|| doc.err(format!("{what}: unknown type {:?}", a.kind)))?;
    let cs = component_size(a.component_type).ok_or_else(|| {
        doc.err(format!(
            "{what}: unknown componentType {}",
            a.component_type
        ))
    })?;
    if a.count > MAX_ELEMENTS {
        return Err(doc.err(format!("{what}: count {} is absurdly large", a.count)));
    }
    // Data-backed accessors are bounded by the file's size; one without a bufferView (all zeros
    // plus sparse values) is not, so cap what it may make us allocate.
    if a.buffer_view.is_none() && a.count * n as u64 > MAX_UNBACKED_VALUES {
        return Err(doc.err(format!(
            "{what}: count {} without a bufferView is absurdly large",
            a.count
        )));
    }
    let count = a.count as usize;
    let elem = cs * n;
    let mut out = vec![0.0f32; count * n];
    if let Some(view) = a.buffer_view {
        let (bytes, stride) = view_bytes(doc, &what, view, a.byte_offset, a.count, elem, true)?;
        for i in 0..count {
            for c in 0..n {
                let at = i * stride + c * cs;
                out[i * n + c] = decode(a.component_type, a.normalized, &bytes[at..at + cs]);
            }
        }
    }
    if let Some(sp) = &a.sparse {
        if sp.count > a.count {
            return Err(doc.err(format!(
                "{what}: sparse count {} exceeds the accessor count {}",
                sp.count, a.count
            )));
        }
        let ics = match sp.indices.component_type {
            5121 => 1,
            5123 => 2,
            5125 => 4,
            t => {
                return Err(doc.err(format!("{what}: sparse index componentType {t}")));
            }
        };
        let (ib, _) = view_bytes(
            doc,
            &what,
            sp.indices.buffer_view,
            sp.indices.byte_offset,
            sp.count,
            ics,
            false,
        )?;
        let (vb, _) = view_bytes(
            doc,
            &what,
            sp.values.buffer_view,
            sp.values.byte_offset,
            sp.count,
            elem,
            false,
        )?;
        for s in 0..sp.count as usize {
            let raw = &ib[s * ics..s * ics + ics];
            let vi = match ics {
                1 => u64::from(raw[0]),
                2 => u64::from(u16::from_le_bytes([raw[0], raw[1]])),
                _ => u64::from(u32::from_le_bytes([raw[0], raw[1], raw[2], raw[3]])),
            };
            if vi >= a.count {
                return Err(doc.err(format!(
                    "{what}: sparse index {vi} is out of range (count {})",
                    a.count
                )));
            }
            for c in 0..n {
                let at = s * elem + c * cs;
                out[vi as usize * n + c] = decode(a.component_type, a.normalized, &vb[at..at + cs]);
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
    if a.kind != "SCALAR" || !matches!(a.component_type, 5121 | 5123 | 5125) || a.normalized {
        return Err(Error::unsupported(
            &doc.path,
            format!(
                "index accessor {index} is {} {} (need unsigned integer SCALAR)",
                a.kind, a.component_type
            ),
        ));
    }
    // Floats represent u32 inexactly above 2^24: decode the integers directly.
    if a.sparse.is_some() || a.buffer_view.is_none() {
        let (v, _) = read_f32(doc, index)?;
        return Ok(v.into_iter().map(|x| x as u32).collect());
    }
    if a.count > MAX_ELEMENTS * 4 {
        return Err(doc.err(format!(
            "index accessor {index}: count {} is absurdly large",
            a.count
        )));
    }
    let cs = component_size(a.component_type).unwrap_or(4);
    let view = a.buffer_view.unwrap_or(0);
    let (bytes, _) = view_bytes(doc, "indices", view, a.byte_offset, a.count, cs, false)?;
    Ok((0..a.count as usize)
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
