//! Rhubarb TSV / JSON / XML and kuchipaku's MFA-style JSON.
#![no_main]

use kuchipaku_analysis::align::parse_alignment;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let (head, name): (&[u8], &str) = match sel % 4 {
        0 => (b"0.00\tX\n", "f.tsv"),
        1 => (b"{\"mouthCues\": ", "f.json"),
        2 => (b"<rhubarbResult><mouthCues>", "f.xml"),
        _ => (b"{\"tiers\": ", "f.json"),
    };
    let mut bytes = head.to_vec();
    bytes.extend_from_slice(rest);
    let _ = parse_alignment(&bytes, Path::new(name), None);
});
