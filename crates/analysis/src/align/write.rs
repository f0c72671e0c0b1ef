//! Alignment writers (`.lab`, long-form `.TextGrid`, MFA-style `.json`) and the JSON reader.

use super::{Alignment, Format, Segment, err};
use crate::{Error, Result};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// Silence written for an empty label where the format cannot hold one (`.lab`).
const EMPTY_LABEL: &str = "sil";

pub(super) fn to_lab(al: &Alignment) -> String {
    let mut s = String::new();
    for seg in &al.segments {
        let phone = lab_label(&seg.phone);
        let _ = writeln!(s, "{:.7} {:.7} {}", seg.start, seg.end, phone);
    }
    s
}

/// One label on one line: whitespace inside (multi-line TextGrid texts) becomes `_`.
fn lab_label(p: &str) -> String {
    let t = p.trim();
    if t.is_empty() {
        return EMPTY_LABEL.to_owned();
    }
    t.split_whitespace().collect::<Vec<_>>().join("_")
}

fn quote(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// Shortest text that reads back as the same `f64`.
fn num(v: f64) -> String {
    format!("{v}")
}

pub(super) fn to_textgrid(al: &Alignment) -> String {
    let xmin = al.segments.first().map_or(0.0, |s| s.start);
    let xmax = al.end();
    // Praat wants a tier without holes: gaps become empty (silent) intervals.
    let mut items: Vec<(f64, f64, &str)> = Vec::new();
    let mut t = xmin;
    for s in &al.segments {
        if s.start > t {
            items.push((t, s.start, ""));
        }
        items.push((s.start, s.end, &s.phone));
        t = s.end;
    }
    let mut o = String::new();
    let _ = writeln!(
        o,
        "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n"
    );
    let _ = writeln!(
        o,
        "xmin = {}\nxmax = {}\ntiers? <exists>\nsize = 1\nitem []:",
        num(xmin),
        num(xmax)
    );
    let _ = writeln!(
        o,
        "    item [1]:\n        class = \"IntervalTier\"\n        name = \"phones\""
    );
    let _ = writeln!(
        o,
        "        xmin = {}\n        xmax = {}",
        num(xmin),
        num(xmax)
    );
    let _ = writeln!(o, "        intervals: size = {}", items.len());
    for (k, (a, b, text)) in items.iter().enumerate() {
        let _ = writeln!(
            o,
            "        intervals [{}]:\n            xmin = {}\n            xmax = {}\n            text = {}",
            k + 1,
            num(*a),
            num(*b),
            quote(text)
        );
    }
    o
}

pub(super) fn to_json(al: &Alignment) -> String {
    let entries: Vec<serde_json::Value> = al
        .segments
        .iter()
        .map(|s| serde_json::json!([s.start, s.end, s.phone]))
        .collect();
    let v = serde_json::json!({
        "start": al.segments.first().map_or(0.0, |s| s.start),
        "end": al.end(),
        "tiers": { "phones": { "type": "interval", "entries": entries } }
    });
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
    s.push('\n');
    s
}

/// Reads MFA-style JSON: `{"tiers": {NAME: {"type": "interval", "entries": [[b, e, label]…]}}}`.
pub(super) fn parse_json(text: &str, path: &Path, tier: Option<&str>) -> Result<Alignment> {
    let v: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| err(path, e.line(), &format!("invalid JSON: {e}")))?;
    let tiers = v.get("tiers").and_then(|t| t.as_object()).ok_or_else(|| {
        err(
            path,
            0,
            "JSON without a `tiers` object (not an MFA-style alignment)",
        )
    })?;
    let names: Vec<&String> = tiers.keys().collect();
    let name = match tier {
        Some(w) => names
            .iter()
            .find(|n| n.as_str() == w || n.ends_with(&format!(" - {w}")))
            .copied()
            .ok_or_else(|| {
                err(
                    path,
                    0,
                    &format!("no tier named \"{w}\" (tiers: {names:?})"),
                )
            })?,
        None => names
            .iter()
            .find(|n| {
                let b = n.rsplit(" - ").next().unwrap_or(n);
                b == "phones" || b == "phone"
            })
            .or(names.first())
            .copied()
            .ok_or_else(|| err(path, 0, "JSON `tiers` is empty"))?,
    };
    let entries = tiers[name]
        .get("entries")
        .and_then(|e| e.as_array())
        .ok_or_else(|| err(path, 0, &format!("tier \"{name}\" has no `entries` array")))?;
    let lines = super::rhubarb::object_lines_of_arrays(text, "entries");
    let mut segments = Vec::new();
    for (k, e) in entries.iter().enumerate() {
        let line = lines.get(k).copied().unwrap_or(0);
        let (Some(a), Some(b), Some(p)) = (
            e.get(0).and_then(serde_json::Value::as_f64),
            e.get(1).and_then(serde_json::Value::as_f64),
            e.get(2).and_then(|p| p.as_str()),
        ) else {
            return Err(err(path, line, "an entry must be [start, end, \"label\"]"));
        };
        segments.push(Segment {
            start: a,
            end: b,
            phone: p.to_owned(),
            line,
        });
    }
    if segments.is_empty() {
        return Err(err(path, 0, &format!("tier \"{name}\" is empty")));
    }
    Ok(Alignment {
        segments,
        format: Format::Json,
        warnings: Vec::new(),
    })
}

/// Writes through a temporary file in the same folder and renames it into place.
pub(crate) fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}
