//! HTK label files (100 ns units) and master label files, including HTS full-context labels
//! (the phone between `-` and `+`) and state-level alignments (`[2]`…`[6]` suffixes, merged into
//! one segment per phone).

use super::{Alignment, Format, Segment, err, lines, number};
use crate::Result;
use std::path::Path;

/// HTK time units per second (100 ns). Dividing, not multiplying by 1e-7, gives the double
/// nearest to the decimal time.
const UNITS_PER_S: f64 = 1e7;

pub(super) fn parse(text: &str, path: &Path) -> Result<Alignment> {
    let all: Vec<(usize, &str)> = lines(text).collect();
    let al = parse_lines(&all, path)?;
    if al.segments.is_empty() {
        return Err(err(path, 0, "no labels in the file"));
    }
    Ok(al)
}

fn parse_lines(all: &[(usize, &str)], path: &Path) -> Result<Alignment> {
    // Each segment with the HMM state number of its last row (state-level files).
    let mut segments: Vec<(Segment, Option<u32>)> = Vec::new();
    let mut warnings = Vec::new();
    for &(n, line) in all {
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if t == "///" {
            // Alternative transcriptions follow: the first one is the alignment.
            warnings.push(format!(
                "{}:{n}: alternative transcriptions after `///` ignored",
                path.display()
            ));
            break;
        }
        let fields: Vec<&str> = t.split_whitespace().collect();
        let (start, end, name) = match fields.as_slice() {
            [a, b, name, ..] if is_num(a) && is_num(b) => (
                number(a, path, n, "start time")? / UNITS_PER_S,
                number(b, path, n, "end time")? / UNITS_PER_S,
                *name,
            ),
            [a, ..] if is_num(a) => {
                return Err(err(
                    path,
                    n,
                    "HTK label needs `start end name` (times in 100 ns)",
                ));
            }
            _ => return Err(err(path, n, "HTK label line does not start with a time")),
        };
        let (phone, state) = split_state(name);
        let phone = context_phone(phone).to_owned();
        // State rows of one phone: extend the phone's segment instead of starting a new one. A
        // state number that does not grow starts the next phone even when the name repeats.
        if let (Some(st), Some((prev, prev_state))) = (state, segments.last_mut())
            && prev.phone == phone
            && prev_state.is_some_and(|p| p < st)
            && (prev.end - start).abs() < 1e-9
        {
            prev.end = end;
            *prev_state = Some(st);
            continue;
        }
        segments.push((
            Segment {
                start,
                end,
                phone,
                line: n,
            },
            state,
        ));
    }
    Ok(Alignment {
        segments: segments.into_iter().map(|(s, _)| s).collect(),
        format: Format::Htk,
        warnings,
    })
}

fn is_num(s: &str) -> bool {
    s.parse::<f64>().is_ok()
}

/// `name[3]` → (name, Some(3)).
fn split_state(name: &str) -> (&str, Option<u32>) {
    if let Some(body) = name.strip_suffix(']')
        && let Some(open) = body.rfind('[')
        && let Ok(k) = body[open + 1..].parse::<u32>()
    {
        return (&body[..open], Some(k));
    }
    (name, None)
}

/// The phone of an HTS full-context label `p1^p2-p3+p4=p5@…`, or the name itself.
fn context_phone(name: &str) -> &str {
    match (name.find('-'), name.find('+')) {
        (Some(a), Some(b)) if a < b && name[..a].contains('^') => &name[a + 1..b],
        (Some(a), Some(b)) if a < b && !name[..a].is_empty() => &name[a + 1..b],
        _ => name,
    }
}

/// Reads one entry of an MLF: the one whose quoted name contains `tier`, else the first.
pub(super) fn parse_mlf(text: &str, path: &Path, tier: Option<&str>) -> Result<Alignment> {
    let all: Vec<(usize, &str)> = lines(text).collect();
    let mut i = 0;
    while i < all.len() && all[i].1.trim() != "#!MLF!#" {
        i += 1;
    }
    i += 1;
    let mut names = Vec::new();
    while i < all.len() {
        let (n, raw) = all[i];
        let t = raw.trim();
        i += 1;
        if t.is_empty() {
            continue;
        }
        let Some(name) = t.strip_prefix('"') else {
            return Err(err(path, n, "MLF: expected a quoted label-file name"));
        };
        let (name, rest) = match name.find('"') {
            Some(q) => (&name[..q], name[q + 1..].trim()),
            None => return Err(err(path, n, "MLF: unterminated label-file name")),
        };
        if rest.starts_with("->") || rest.starts_with("=>") {
            // A reference to a directory of label files: nothing to read here.
            names.push(name.to_owned());
            continue;
        }
        let body_start = i;
        while i < all.len() && all[i].1.trim() != "." {
            i += 1;
        }
        if i >= all.len() {
            return Err(err(
                path,
                n,
                "MLF entry not closed by a `.` line (truncated?)",
            ));
        }
        let wanted = tier.is_none_or(|t| name.contains(t));
        if wanted {
            let mut al = parse_lines(&all[body_start..i], path)?;
            if al.segments.is_empty() {
                return Err(err(
                    path,
                    n,
                    &format!("MLF entry \"{name}\" holds no labels"),
                ));
            }
            al.format = Format::HtkMlf;
            if tier.is_none() && all[i + 1..].iter().any(|(_, l)| l.trim().starts_with('"')) {
                al.warnings.push(format!(
                    "{}:{n}: MLF holds several label files; read \"{name}\" (choose another with --tier)",
                    path.display()
                ));
            }
            return Ok(al);
        }
        names.push(name.to_owned());
        i += 1;
    }
    match tier {
        Some(t) => Err(err(
            path,
            0,
            &format!(
                "MLF has no entry matching `{t}` (entries: {})",
                names.join(", ")
            ),
        )),
        None => Err(err(path, 0, "MLF holds no label entries")),
    }
}

/// All content lines `int int name…` with a largest time over 10⁵ units (10 ms in 100 ns), or HTS
/// context syntax: seconds-based labels never look like that.
pub(super) fn sniff(text: &str) -> bool {
    let mut max = 0u64;
    let mut any = false;
    let mut context = false;
    for (_, l) in super::lines(text) {
        let f: Vec<&str> = l.split_whitespace().collect();
        match f.as_slice() {
            [] => {}
            [a, b, name, ..] => {
                let (Ok(x), Ok(y)) = (a.parse::<u64>(), b.parse::<u64>()) else {
                    return false;
                };
                max = max.max(x).max(y);
                any = true;
                context |= name.contains('+') && name.contains('-');
            }
            _ => return false,
        }
    }
    any && (max > 100_000 || context)
}
