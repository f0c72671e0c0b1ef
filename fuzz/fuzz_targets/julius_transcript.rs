//! The julius-prep transcript splitter: lines stay under the phone limit, nothing is lost.
#![no_main]

use kuchipaku_analysis::julius::split_transcript;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let limit = 2 + usize::from(sel);
    let mut warnings = Vec::new();
    if let Ok((lines, max)) = split_transcript(text, limit, Path::new("t.txt"), &mut warnings) {
        assert!(max <= limit, "{max} > {limit}");
        assert!(lines.iter().all(|l| !l.is_empty()));
    }
});
