//! Rhubarb Lip Sync output (TSV, JSON, XML): mouth-shape cues `A`…`H`, `X`.
//!
//! Cues are holds, not phones; segments carry the shape letter and the format tells the timing
//! model to read them with the Rhubarb table of [`crate::phones`].

use super::{Alignment, Format, Segment, err, lines, number};
use crate::Result;
use std::path::Path;

fn check_shape(shape: &str, path: &Path, line: usize) -> Result<()> {
    if matches!(shape, "A" | "B" | "C" | "D" | "E" | "F" | "G" | "H" | "X") {
        Ok(())
    } else {
        Err(err(
            path,
            line,
            &format!("`{shape}` is not a Rhubarb mouth shape (A-H or X)"),
        ))
    }
}

/// `time<TAB>shape` per line; the last line is a sentinel that only ends the previous cue.
pub(super) fn parse_tsv(text: &str, path: &Path) -> Result<Alignment> {
    let mut cues: Vec<(f64, String, usize)> = Vec::new();
    for (n, line) in lines(text) {
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        let mut it = t.split_whitespace();
        let (Some(a), Some(shape), None) = (it.next(), it.next(), it.next()) else {
            return Err(err(path, n, "expected `time<TAB>shape`"));
        };
        let time = number(a, path, n, "cue time")?;
        check_shape(shape, path, n)?;
        if let Some((prev, _, pl)) = cues.last()
            && time < *prev
        {
            return Err(err(
                path,
                n,
                &format!("cue time {time} is before the previous cue's {prev} (line {pl})"),
            ));
        }
        cues.push((time, shape.to_owned(), n));
    }
    if cues.len() < 2 {
        return Err(err(
            path,
            cues.first().map_or(0, |c| c.2),
            "a Rhubarb TSV needs at least one cue and the closing sentinel line",
        ));
    }
    let segments = cues
        .windows(2)
        .map(|w| Segment {
            start: w[0].0,
            end: w[1].0,
            phone: w[0].1.clone(),
            line: w[0].2,
        })
        .collect();
    Ok(Alignment {
        segments,
        format: Format::RhubarbTsv,
        warnings: Vec::new(),
    })
}

pub(super) fn parse_json(text: &str, path: &Path) -> Result<Alignment> {
    let v: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| err(path, e.line(), &format!("invalid JSON: {e}")))?;
    let cues = v
        .get("mouthCues")
        .and_then(|c| c.as_array())
        .ok_or_else(|| err(path, 0, "no `mouthCues` array"))?;
    // serde_json keeps no positions: find each cue's line by scanning for its `{`.
    let cue_lines = object_lines(text, "mouthCues");
    let mut segments = Vec::new();
    for (k, c) in cues.iter().enumerate() {
        let line = cue_lines.get(k).copied().unwrap_or(0);
        let start = c.get("start").and_then(serde_json::Value::as_f64);
        let end = c.get("end").and_then(serde_json::Value::as_f64);
        let value = c.get("value").and_then(|v| v.as_str());
        let (Some(start), Some(end), Some(value)) = (start, end, value) else {
            return Err(err(
                path,
                line,
                "a mouth cue needs `start`, `end` and `value`",
            ));
        };
        check_shape(value, path, line)?;
        segments.push(Segment {
            start,
            end,
            phone: value.to_owned(),
            line,
        });
    }
    Ok(Alignment {
        segments,
        format: Format::RhubarbJson,
        warnings: Vec::new(),
    })
}

/// Lines of the `{` that open the objects of array `key` (best effort, for messages only).
pub(super) fn object_lines(text: &str, key: &str) -> Vec<usize> {
    element_lines(text, key, '{')
}

/// Lines of the `[` that open the arrays inside array `key` (MFA JSON entries).
pub(super) fn object_lines_of_arrays(text: &str, key: &str) -> Vec<usize> {
    element_lines(text, key, '[')
}

fn element_lines(text: &str, key: &str, open: char) -> Vec<usize> {
    let Some(k) = text.find(&format!("\"{key}\"")) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut line = super::line_of(text, k);
    let mut in_str = false;
    let mut esc = false;
    for ch in text[k..].chars() {
        if ch == '\n' {
            line += 1;
        }
        if in_str {
            match (esc, ch) {
                (true, _) => esc = false,
                (false, '\\') => esc = true,
                (false, '"') => in_str = false,
                _ => {}
            }
            continue;
        }
        match ch {
            '"' => in_str = true,
            '[' | '{' => {
                depth += 1;
                if depth == 2 && ch == open {
                    out.push(line);
                }
            }
            ']' | '}' => {
                depth -= 1;
                if depth <= 0 {
                    break;
                }
            }
            _ => {}
        }
    }
    out
}

/// `<mouthCue start="…" end="…">X</mouthCue>` elements; the rest of the document is not needed.
pub(super) fn parse_xml(text: &str, path: &Path) -> Result<Alignment> {
    let mut segments = Vec::new();
    let mut rest = text;
    let mut offset = 0;
    while let Some(i) = rest.find("<mouthCue ") {
        let line = super::line_of(text, offset + i);
        let tail = &rest[i..];
        let Some(gt) = tail.find('>') else {
            return Err(err(path, line, "unterminated <mouthCue> tag (truncated?)"));
        };
        let tag = &tail[..gt];
        let Some(close) = tail.find("</mouthCue>") else {
            return Err(err(
                path,
                line,
                "<mouthCue> without </mouthCue> (truncated?)",
            ));
        };
        if close < gt {
            return Err(err(path, line, "malformed <mouthCue> element"));
        }
        let value = tail[gt + 1..close].trim();
        let start = attr(tag, "start")
            .ok_or_else(|| err(path, line, "<mouthCue> without a start attribute"))?;
        let end = attr(tag, "end")
            .ok_or_else(|| err(path, line, "<mouthCue> without an end attribute"))?;
        check_shape(value, path, line)?;
        segments.push(Segment {
            start: number(start, path, line, "cue start")?,
            end: number(end, path, line, "cue end")?,
            phone: value.to_owned(),
            line,
        });
        let adv = i + close + "</mouthCue>".len();
        offset += adv;
        rest = &rest[adv..];
    }
    if segments.is_empty() {
        return Err(err(path, 0, "no <mouthCue> elements"));
    }
    Ok(Alignment {
        segments,
        format: Format::RhubarbXml,
        warnings: Vec::new(),
    })
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=");
    let i = tag.find(&key)? + key.len();
    let q = tag[i..].chars().next()?;
    if q != '"' && q != '\'' {
        return None;
    }
    let body = &tag[i + 1..];
    let j = body.find(q)?;
    Some(&body[..j])
}

/// First content line is `number<ws>shape-letter`.
pub(super) fn sniff_tsv(text: &str) -> bool {
    lines(text)
        .map(|(_, l)| l.trim())
        .find(|l| !l.is_empty())
        .is_some_and(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            matches!(f.as_slice(), [a, s] if a.parse::<f64>().is_ok()
                && matches!(*s, "A" | "B" | "C" | "D" | "E" | "F" | "G" | "H" | "X"))
        })
}
