//! Picks an alignment reader from the file's content; the extension only settles ties.

use super::{Format, htk, lab, palign, rhubarb, textgrid};
use std::path::Path;

/// The format of an alignment text, or `None` when no reader recognises it.
pub fn detect_format(text: &str, path: &Path) -> Option<Format> {
    let t = text.trim_start_matches('\u{feff}').trim_start();
    if textgrid::sniff(t) {
        return Some(Format::TextGrid);
    }
    if t.starts_with("#!MLF!#") {
        return Some(Format::HtkMlf);
    }
    if t.starts_with('{') {
        if t.contains("\"mouthCues\"") {
            return Some(Format::RhubarbJson);
        }
        return Some(Format::Json);
    }
    if t.starts_with('<') {
        if t.contains("<rhubarbResult") || t.contains("<mouthCue") {
            return Some(Format::RhubarbXml);
        }
        return None;
    }
    if palign::sniff(t) {
        return Some(Format::JuliusPalign);
    }
    if rhubarb::sniff_tsv(t) {
        return Some(Format::RhubarbTsv);
    }
    if htk::sniff(t) {
        return Some(Format::Htk);
    }
    if lab::sniff(t) {
        return Some(Format::Lab);
    }
    // A header we do not know, but a name that says what the user meant: let that reader report
    // what is wrong with the file, with its line, rather than "unknown format".
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    match ext.as_str() {
        "textgrid" => Some(Format::TextGrid),
        "lab" | "txt" => Some(Format::Lab),
        "log" => Some(Format::JuliusPalign),
        "mlf" => Some(Format::HtkMlf),
        "tsv" => Some(Format::RhubarbTsv),
        "json" => Some(Format::Json),
        "xml" => Some(Format::RhubarbXml),
        _ => None,
    }
}
