//! Any bytes, as a WAV or as another format: decoding must return Ok or Err, never panic, and
//! decoded audio must be finite and analysable.
#![no_main]

use kuchipaku_analysis::audio::decode_bytes;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    for name in ["fuzz.wav", "fuzz.flac"] {
        if let Ok(a) = decode_bytes(data, Path::new(name)) {
            assert!(a.samples.iter().all(|s| s.is_finite()));
        }
    }
});
