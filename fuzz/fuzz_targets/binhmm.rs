//! Acoustic models: Julius binary HMM (`JBINHMM`, V1 and V2 headers) and, when the bytes are
//! UTF-8, HTK ASCII MMF.
#![no_main]

use kuchipaku_analysis::am::{binhmm, mmf};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    // Steer part of the input past the header check.
    let mut bytes = match sel & 3 {
        0 => b"JBINHMM\n\0".to_vec(),
        1 => b"JBINHMMV2\0_P_V_M\0".to_vec(),
        2 => b"JBINHMMV2\0_V\0".to_vec(),
        _ => Vec::new(),
    };
    bytes.extend_from_slice(rest);
    let _ = binhmm::read_binhmm(&bytes, Path::new("f.binhmm"));
    if let Ok(text) = std::str::from_utf8(rest) {
        if let Ok(model) = mmf::read_mmf(text, Path::new("hmmdefs")) {
            // What is written reads back.
            let again = mmf::write_mmf(&model);
            assert!(mmf::read_mmf(&again, Path::new("w")).is_ok());
        }
    }
});
