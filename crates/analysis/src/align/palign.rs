//! Julius `-palign` logs: the `=== begin forced alignment ===` block inside Julius's output.
//!
//! Rows are `[from to] score unit`, 10 ms frames, `to` inclusive. They are converted with the
//! segmentation-kit's rule (start = from·10 ms + 12.5 ms unless from = 0, end = (to+1)·10 ms +
//! 12.5 ms), so a log and the kit's `.lab` agree exactly. `Warning: strip:` lines are reported: they
//! mean Julius deleted samples and every later time is early (see [`crate::julius`]).

use super::{Alignment, Format, Segment, err, lines};
use crate::Result;
use std::path::Path;

const BEGIN: &str = "=== begin forced alignment ===";
const END: &str = "=== end forced alignment ===";

pub(super) fn parse(text: &str, path: &Path) -> Result<Alignment> {
    let p = path.display();
    let mut segments = Vec::new();
    let mut warnings = Vec::new();
    let mut state = 0; // 0 before the block, 1 inside, 2 after
    let mut begin_line = 0;
    let mut word_level = false;
    let mut state_level = false;
    for (n, line) in lines(text) {
        let t = line.trim();
        if let Some(rest) = t.strip_prefix("Warning: strip: sample ") {
            warnings.push(format!(
                "{p}:{n}: Julius stripped zero samples {}; later times are early unless repaired with the audio",
                rest.split_whitespace().next().unwrap_or("?")
            ));
            continue;
        }
        match state {
            0 if t == BEGIN => {
                state = 1;
                begin_line = n;
            }
            1 if t == END => {
                state = 2;
                // Julius may align several passes or sentences; the first block is the result.
                break;
            }
            1 => {
                word_level |= t.starts_with("-- word alignment");
                state_level |= t.starts_with("-- state alignment");
                if let Some(seg) = row(t, n, path)? {
                    // State rows of one unit follow each other: one segment per unit.
                    if let Some(prev) = segments.last_mut().filter(|p: &&mut Segment| {
                        state_level && p.phone == seg.phone && (p.end - seg.start).abs() < 0.011
                    }) {
                        prev.end = seg.end;
                    } else {
                        segments.push(seg);
                    }
                }
            }
            _ => {}
        }
    }
    match state {
        0 => {
            return Err(err(
                path,
                0,
                "no `=== begin forced alignment ===` block: Julius did not align (look for `<search failed>` in the log)",
            ));
        }
        1 => {
            return Err(err(
                path,
                begin_line,
                "forced-alignment block never ends (truncated log?)",
            ));
        }
        _ => {}
    }
    if segments.is_empty() {
        return Err(err(
            path,
            begin_line,
            "forced-alignment block holds no rows",
        ));
    }
    if word_level {
        warnings.push(format!(
            "{p}:{begin_line}: word-level alignment: the labels are words, not phones"
        ));
    }
    Ok(Alignment {
        segments,
        format: Format::JuliusPalign,
        warnings,
    })
}

/// Parses `[ from to ] score unit…`, anchored on the bracket rather than column positions.
fn row(t: &str, n: usize, path: &Path) -> Result<Option<Segment>> {
    let Some(rest) = t.strip_prefix('[') else {
        return Ok(None);
    };
    let Some(close) = rest.find(']') else {
        return Ok(None);
    };
    let mut nums = rest[..close].split_whitespace();
    let (Some(a), Some(b), None) = (nums.next(), nums.next(), nums.next()) else {
        return Ok(None);
    };
    let (Ok(from), Ok(to)) = (a.parse::<u64>(), b.parse::<u64>()) else {
        return Ok(None);
    };
    if to < from {
        return Err(err(
            path,
            n,
            &format!("frame range [{from} {to}] is reversed"),
        ));
    }
    let mut fields = rest[close + 1..].split_whitespace();
    let _score = fields.next();
    let Some(unit) = fields.next() else {
        return Err(err(path, n, "alignment row without a unit name"));
    };
    Ok(Some(Segment {
        start: kit_start(from),
        end: kit_end(to),
        phone: unit_name(unit).to_owned(),
        line: n,
    }))
}

/// `name[physical]` → name; `{name}` → name.
fn unit_name(unit: &str) -> &str {
    let u = unit.split('[').next().unwrap_or(unit);
    u.trim_start_matches('{').trim_end_matches('}')
}

pub(crate) fn kit_start(frame: u64) -> f64 {
    if frame == 0 {
        0.0
    } else {
        // Whole milliseconds plus 12.5, divided once: the nearest double to the kit's decimal.
        (frame as f64 * 10.0 + 12.5) / 1000.0
    }
}

pub(crate) fn kit_end(frame: u64) -> f64 {
    ((frame + 1) as f64 * 10.0 + 12.5) / 1000.0
}

pub(super) fn sniff(text: &str) -> bool {
    text.contains(BEGIN)
        || text.contains("Julius") && (text.contains("STAT:") || text.contains("pass1_best"))
}
