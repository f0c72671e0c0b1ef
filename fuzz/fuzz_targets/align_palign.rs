//! Julius `-palign` log reader.
#![no_main]

use kuchipaku_analysis::align::parse_alignment;
use kuchipaku_analysis::julius::runs_from_log;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let mut bytes = b"STAT: Julius\n=== begin forced alignment ===\n".to_vec();
    bytes.extend_from_slice(data);
    let _ = parse_alignment(&bytes, Path::new("f.log"), None);
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = runs_from_log(text);
    }
});
