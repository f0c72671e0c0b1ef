//! TextGrid reader: the header is given so the fuzzer spends its time in the tokenizer and the
//! tier grammar (long, short and chronological forms).
#![no_main]

use kuchipaku_analysis::align::parse_alignment;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let head: &[u8] = match sel % 3 {
        0 => b"File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n",
        1 => b"\"ooTextFile\"\n\"TextGrid\"\n",
        _ => b"\"Praat chronological TextGrid text file\"\n",
    };
    let mut bytes = head.to_vec();
    bytes.extend_from_slice(rest);
    let tier = (sel & 0x80 != 0).then_some("phones");
    let _ = parse_alignment(&bytes, Path::new("f.TextGrid"), tier);
});
