//! `start end label` text labels in seconds: the Julius segmentation-kit `.lab` (any whitespace,
//! any precision), WaveSurfer and Audacity label files.

use super::{Alignment, Format, Segment, err, lines, number};
use crate::Result;
use std::path::Path;

pub(super) fn parse(text: &str, path: &Path) -> Result<Alignment> {
    let mut segments = Vec::new();
    for (n, line) in lines(text) {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut it = line.split_whitespace();
        let (Some(a), Some(b)) = (it.next(), it.next()) else {
            return Err(err(path, n, "expected `start end phone`"));
        };
        let start = number(a, path, n, "start time")?;
        let end = number(b, path, n, "end time")?;
        // Audacity labels may hold spaces in the label: keep the rest of the line.
        let phone = it.collect::<Vec<_>>().join(" ");
        if phone.is_empty() {
            return Err(err(path, n, "missing phone label after the two times"));
        }
        segments.push(Segment {
            start,
            end,
            phone,
            line: n,
        });
    }
    if segments.is_empty() {
        return Err(err(path, 0, "no labels in the file"));
    }
    Ok(Alignment {
        segments,
        format: Format::Lab,
        warnings: Vec::new(),
    })
}

/// True when the first content line looks like `number number label`.
pub(super) fn sniff(text: &str) -> bool {
    lines(text)
        .map(|(_, l)| l.trim())
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .is_some_and(|l| {
            let mut it = l.split_whitespace();
            let a = it.next().and_then(|t| t.parse::<f64>().ok());
            let b = it.next().and_then(|t| t.parse::<f64>().ok());
            let c = it.next();
            matches!((a, b, c), (Some(_), Some(_), Some(_)))
        })
}
