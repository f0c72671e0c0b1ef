//! HTK labels and MLF (100 ns units, full-context and state-level names).
#![no_main]

use kuchipaku_analysis::align::parse_alignment;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let mut bytes = if sel & 1 == 0 {
        b"#!MLF!#\n".to_vec()
    } else {
        b"0 1000000 sil\n".to_vec()
    };
    bytes.extend_from_slice(rest);
    let tier = (sel & 0x80 != 0).then_some("a.lab");
    let _ = parse_alignment(&bytes, Path::new("f.lab"), tier);
});
