//! Phone alignments from forced aligners: one reader per format, chosen by content, and writers.
//!
//! Every reader produces the same [`Alignment`]: segments in seconds on the audio's timeline, with
//! the 1-based source line each came from, so later checks (labels past the audio end, unknown
//! phones) can name the line. Readers never panic on bad input; they return
//! [`crate::Error::Alignment`] naming the file and line.
//!
//! Time conventions:
//! - Julius segmentation-kit `.lab` times are kept as written (the kit adds 12.5 ms to every time
//!   except a first 0). `-palign` logs are converted with the *same* rule, so a log and the `.lab`
//!   the kit makes from it give identical segments. The kit's late bias is corrected, on request,
//!   by [`crate::julius`].
//! - HTK labels are in 100 ns units; MLF files read their first label block (or the one whose
//!   name matches the tier argument).
//! - TextGrid intervals keep Praat's absolute times (a grid may start at a non-zero `xmin`).
//! - Rhubarb cues become segments named by the Rhubarb shape letter (`A`…`H`, `X`); the format
//!   tells the timing model to read them as Rhubarb shapes, not phones.

mod compare;
mod detect;
mod htk;
mod lab;
mod palign;
mod rhubarb;
mod textgrid;
mod write;

use crate::{Error, Result};
use std::path::Path;

pub use compare::boundary_differences;
pub use detect::detect_format;
pub(crate) use write::atomic_write as write_text_atomic;

/// One labelled interval, in seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub start: f64,
    pub end: f64,
    /// The label as written (ARPAbet stress digits, HTS context and state suffixes removed).
    pub phone: String,
    /// 1-based line of the source file where the segment was defined (0 when not known).
    pub line: usize,
}

impl Segment {
    pub fn duration(&self) -> f64 {
        self.end - self.start
    }
}

/// The file formats kuchipaku reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `start end phone` in seconds (Julius segmentation-kit, WaveSurfer, Audacity labels).
    Lab,
    /// Julius `-palign` log (the forced-alignment block of its output).
    JuliusPalign,
    /// HTK label file (100 ns units), mono-phone, full-context or state-level.
    Htk,
    /// HTK master label file (`#!MLF!#`).
    HtkMlf,
    /// Praat TextGrid (long, short or chronological text form).
    TextGrid,
    /// Rhubarb Lip Sync TSV output (`time<TAB>shape`).
    RhubarbTsv,
    /// Rhubarb Lip Sync JSON output.
    RhubarbJson,
    /// Rhubarb Lip Sync XML output.
    RhubarbXml,
    /// MFA-style JSON (`{"tiers": {"phones": {"entries": [[b, e, label], …]}}}`), also what
    /// [`write_alignment`] writes for `.json`.
    Json,
}

impl Format {
    /// True when segment labels are Rhubarb mouth shapes rather than phones.
    pub fn is_rhubarb(self) -> bool {
        matches!(
            self,
            Self::RhubarbTsv | Self::RhubarbJson | Self::RhubarbXml
        )
    }

    /// True for Julius output (where the zero-strip repair applies).
    pub fn is_julius(self) -> bool {
        matches!(self, Self::Lab | Self::JuliusPalign)
    }
}

/// A phone alignment read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Alignment {
    pub segments: Vec<Segment>,
    pub format: Format,
    /// Things the reader tolerated (snapped gaps, dropped empty segments, Julius strip messages…),
    /// each naming the file and line.
    pub warnings: Vec<String>,
}

impl Alignment {
    /// End of the last segment (0 for an empty alignment).
    pub fn end(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.end)
    }
}

/// Reads an alignment, choosing the reader by the file's content (the extension only breaks
/// ties). `tier` selects a TextGrid tier (exact name, or a `"<speaker> - <tier>"` name) or an
/// MLF entry; without it a TextGrid's phone tier is found by name (`phones`, `phone`, …).
pub fn read_alignment(path: &Path, tier: Option<&str>) -> Result<Alignment> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_alignment(&bytes, path, tier)
}

/// Parses alignment bytes; `path` is used for detection by extension and in messages.
pub fn parse_alignment(bytes: &[u8], path: &Path, tier: Option<&str>) -> Result<Alignment> {
    let text = decode_text(bytes, path)?;
    let format = detect_format(&text, path).ok_or_else(|| {
        err(
            path,
            0,
            "not an alignment kuchipaku knows (expected Julius .lab or -palign log, HTK label or MLF, \
             Praat TextGrid, Rhubarb TSV/JSON/XML or kuchipaku JSON)",
        )
    })?;
    let mut al = match format {
        Format::Lab => lab::parse(&text, path)?,
        Format::JuliusPalign => palign::parse(&text, path)?,
        Format::Htk => htk::parse(&text, path)?,
        Format::HtkMlf => htk::parse_mlf(&text, path, tier)?,
        Format::TextGrid => textgrid::parse(&text, path, tier)?,
        Format::RhubarbTsv => rhubarb::parse_tsv(&text, path)?,
        Format::RhubarbJson => rhubarb::parse_json(&text, path)?,
        Format::RhubarbXml => rhubarb::parse_xml(&text, path)?,
        Format::Json => write::parse_json(&text, path, tier)?,
    };
    if tier.is_some() && !matches!(format, Format::TextGrid | Format::HtkMlf | Format::Json) {
        al.warnings.push(format!(
            "{}: --tier is ignored: this file has no tiers",
            path.display()
        ));
    }
    normalise(&mut al, path)?;
    Ok(al)
}

/// Writes an alignment, choosing the format by extension: `.lab` (Julius kit style, `%.7f`),
/// `.TextGrid` (long form, one interval tier `phones`) or `.json` (MFA-style). The file is written
/// to a temporary sibling and renamed, so a failed write never leaves half a file.
pub fn write_alignment(al: &Alignment, path: &Path) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let text = match ext.as_str() {
        "lab" => write::to_lab(al),
        "textgrid" => write::to_textgrid(al),
        "json" => write::to_json(al),
        _ => {
            return Err(Error::Parameter(format!(
                "{}: cannot choose an alignment format from the extension (use .lab, .TextGrid or .json)",
                path.display()
            )));
        }
    };
    write::atomic_write(path, text.as_bytes())
}

/// Formats segments as `start end phone` lines (seconds, 7 decimals) for `kuchipaku phones`.
pub fn format_segments(al: &Alignment) -> String {
    write::to_lab(al)
}

/// Warns about (and trims) segments past the end of the audio; fails when nothing is left, which
/// almost always means the alignment belongs to another file.
pub fn check_duration(al: &mut Alignment, duration_s: f64, path: &Path) -> Result<()> {
    // The kit's last end may sit 12.5 ms past the last 10 ms frame, and aligners round: allow a
    // little slack before complaining.
    const SLACK_S: f64 = 0.05;
    let mut kept = Vec::with_capacity(al.segments.len());
    let mut first_bad = None;
    for mut s in al.segments.drain(..) {
        if s.start >= duration_s {
            first_bad.get_or_insert(s.line);
            continue;
        }
        if s.end > duration_s + SLACK_S {
            first_bad.get_or_insert(s.line);
        }
        s.end = s.end.min(duration_s.max(s.start));
        kept.push(s);
    }
    al.segments = kept;
    if let Some(line) = first_bad {
        al.warnings.push(format!(
            "{}:{line}: labels run past the end of the audio ({duration_s:.3} s); cut there",
            path.display()
        ));
    }
    if al.segments.is_empty() {
        return Err(err(
            path,
            first_bad.unwrap_or(0),
            &format!("every label lies past the end of the audio ({duration_s:.3} s)"),
        ));
    }
    Ok(())
}

pub(crate) fn err(path: &Path, line: usize, message: &str) -> Error {
    Error::Alignment {
        path: path.to_path_buf(),
        line,
        message: message.to_owned(),
    }
}

/// Decodes a text file: UTF-16 (LE/BE) by BOM, UTF-8 (BOM optional), else Latin-1 with a
/// warning-free fallback only when the bytes are not UTF-8 and contain no NUL (binary files fail).
pub(crate) fn decode_text(bytes: &[u8], path: &Path) -> Result<String> {
    if bytes.is_empty() {
        return Err(err(path, 0, "the file is empty"));
    }
    if let Some(rest) = bytes.strip_prefix(&[0xFF, 0xFE]) {
        return decode_utf16(rest, u16::from_le_bytes, path);
    }
    if let Some(rest) = bytes.strip_prefix(&[0xFE, 0xFF]) {
        return decode_utf16(rest, u16::from_be_bytes, path);
    }
    let body = bytes.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(bytes);
    match std::str::from_utf8(body) {
        Ok(s) => {
            if let Some(pos) = s.find('\0') {
                return Err(err(
                    path,
                    line_of(s, pos),
                    "binary data (NUL byte) in a text file",
                ));
            }
            Ok(s.to_owned())
        }
        Err(e) => {
            let bad = e.valid_up_to();
            if body.contains(&0) || looks_binary(body) {
                let prefix = String::from_utf8_lossy(&body[..bad]);
                return Err(err(
                    path,
                    line_of(&prefix, prefix.len()),
                    "binary data, not a text alignment",
                ));
            }
            // Old Praat files may be Latin-1. A file that is partly valid UTF-8 and partly not is
            // a mix of encodings: say where the first bad byte is rather than guess.
            if body[..bad].iter().any(|&b| b >= 0x80) {
                let prefix = String::from_utf8_lossy(&body[..bad]);
                return Err(err(
                    path,
                    line_of(&prefix, prefix.len()),
                    "mixed text encodings: valid UTF-8 up to here, then a byte that is not",
                ));
            }
            Ok(body.iter().map(|&b| char::from(b)).collect())
        }
    }
}

fn looks_binary(b: &[u8]) -> bool {
    let control = b
        .iter()
        .filter(|&&c| c < 0x20 && !matches!(c, b'\n' | b'\r' | b'\t' | 0x0c))
        .count();
    control * 20 > b.len().max(1)
}

fn decode_utf16(rest: &[u8], f: fn([u8; 2]) -> u16, path: &Path) -> Result<String> {
    if !rest.len().is_multiple_of(2) {
        return Err(err(
            path,
            0,
            "UTF-16 file with an odd number of bytes (truncated?)",
        ));
    }
    let units = rest.chunks_exact(2).map(|c| f([c[0], c[1]]));
    let mut out = String::with_capacity(rest.len() / 2);
    for ch in char::decode_utf16(units) {
        match ch {
            Ok('\0') => {
                return Err(err(
                    path,
                    line_of(&out, out.len()),
                    "NUL character in the text",
                ));
            }
            Ok(c) => out.push(c),
            Err(_) => {
                return Err(err(
                    path,
                    line_of(&out, out.len()),
                    "invalid UTF-16 (unpaired surrogate)",
                ));
            }
        }
    }
    Ok(out)
}

/// 1-based line number of byte offset `pos` in `s`, counting LF, CRLF and lone CR line ends.
pub(crate) fn line_of(s: &str, pos: usize) -> usize {
    let b = &s.as_bytes()[..pos.min(s.len())];
    let mut line = 1;
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'\n' => line += 1,
            b'\r' if b.get(i + 1) != Some(&b'\n') => line += 1,
            _ => {}
        }
        i += 1;
    }
    line
}

/// Splits text into lines on LF, CRLF or CR, with 1-based numbers.
pub(crate) fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.split('\n')
        .flat_map(|l| {
            let l = l.strip_suffix('\r').unwrap_or(l);
            l.split('\r')
        })
        .enumerate()
        .map(|(i, l)| (i + 1, l))
}

/// Parses a finite number, naming the line on failure.
pub(crate) fn number(tok: &str, path: &Path, line: usize, what: &str) -> Result<f64> {
    match tok.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(if v == 0.0 { 0.0 } else { v }),
        _ => Err(err(path, line, &format!("{what} `{tok}` is not a number"))),
    }
}

/// Common checks after any reader: finite, non-negative, non-reversed times in order; small gaps
/// and overlaps snapped; zero-length segments dropped with a warning; at least one segment.
fn normalise(al: &mut Alignment, path: &Path) -> Result<()> {
    // Published Julius labels overlap by ~0.5 ms; aligners round to 10 ms. Anything up to 5 ms is
    // rounding, not a second opinion about the timing.
    const SNAP_S: f64 = 0.005;
    let p = path.display();
    let mut out: Vec<Segment> = Vec::with_capacity(al.segments.len());
    for s in al.segments.drain(..) {
        if !(s.start.is_finite() && s.end.is_finite()) {
            return Err(err(path, s.line, "time is not a finite number"));
        }
        if s.start < 0.0 {
            return Err(err(
                path,
                s.line,
                &format!("negative start time {}", s.start),
            ));
        }
        if s.end < s.start {
            return Err(err(
                path,
                s.line,
                &format!("reversed interval: end {} before start {}", s.end, s.start),
            ));
        }
        if s.end == s.start {
            al.warnings.push(format!(
                "{p}:{}: zero-length segment `{}` dropped",
                s.line, s.phone
            ));
            continue;
        }
        if let Some(prev) = out.last_mut() {
            if s.start < prev.start {
                return Err(err(
                    path,
                    s.line,
                    &format!(
                        "segments out of order: starts at {} before the previous start {} (line {})",
                        s.start, prev.start, prev.line
                    ),
                ));
            }
            let gap = s.start - prev.end;
            if gap.abs() <= SNAP_S && gap != 0.0 {
                // Snap to the later segment's start: that keeps the later phone's start exact.
                prev.end = s.start.max(prev.start);
            } else if gap < 0.0 {
                al.warnings.push(format!(
                    "{p}:{}: overlaps the previous segment by {:.3} s; the previous one is cut",
                    s.line, -gap
                ));
                prev.end = s.start.max(prev.start);
            }
            if prev.end <= prev.start {
                let gone = out.pop();
                if let Some(g) = gone {
                    al.warnings.push(format!(
                        "{p}:{}: segment `{}` swallowed by the next one; dropped",
                        g.line, g.phone
                    ));
                }
            }
        }
        out.push(s);
    }
    if out.is_empty() {
        return Err(err(path, 0, "no segments (empty alignment or empty tier)"));
    }
    al.segments = out;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_numbers_count_every_line_end() {
        assert_eq!(line_of("a\nb\r\nc\rd", 8), 4);
        let v: Vec<_> = lines("a\r\nb\rc\nd").collect();
        assert_eq!(v, vec![(1, "a"), (2, "b"), (3, "c"), (4, "d")]);
    }

    #[test]
    fn decodes_utf16_with_bom_and_rejects_binary() {
        let p = Path::new("x");
        let mut le = vec![0xFF, 0xFE];
        for u in "aé\n".encode_utf16() {
            le.extend(u.to_le_bytes());
        }
        assert_eq!(decode_text(&le, p).expect("le"), "aé\n");
        let mut be = vec![0xFE, 0xFF];
        for u in "aé".encode_utf16() {
            be.extend(u.to_be_bytes());
        }
        assert_eq!(decode_text(&be, p).expect("be"), "aé");
        assert!(decode_text(&[0, 1, 2, 3, 0xff, 0x00], p).is_err());
        // Latin-1 fallback for an all-8-bit file, error for a UTF-8/Latin-1 mix.
        assert_eq!(decode_text(b"caf\xe9", p).expect("latin1"), "café");
        let mut mixed = "é\n".as_bytes().to_vec();
        mixed.push(0xE9);
        let msg = decode_text(&mixed, p).expect_err("mixed").to_string();
        assert!(msg.starts_with("x:2:"), "{msg}");
    }
}
