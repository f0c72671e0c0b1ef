//! Any bytes, any extension hint, with and without a tier: the readers never panic.
#![no_main]

use kuchipaku_analysis::align::parse_alignment;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

const EXT: [&str; 8] = ["lab", "TextGrid", "log", "mlf", "json", "tsv", "xml", "txt"];

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let name = format!("f.{}", EXT[usize::from(sel) % EXT.len()]);
    let tier = (sel & 0x80 != 0).then_some("phones");
    let _ = parse_alignment(rest, Path::new(&name), tier);
});
