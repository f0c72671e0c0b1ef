//! Any bytes, as a WAV or as another format: decoding must return Ok or Err, never panic, and
//! decoded audio must be finite and analysable: the formant analysis (closed-phase LPC, roots,
//! tracker) takes whatever came out without panicking and gives finite formants.
#![no_main]

use kuchipaku_analysis::audio::decode_bytes;
use kuchipaku_analysis::formant::{FormantOptions, analyze_formants};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    for name in ["fuzz.wav", "fuzz.flac"] {
        if let Ok(a) = decode_bytes(data, Path::new(name)) {
            assert!(a.samples.iter().all(|s| s.is_finite()));
            // Short files only, to keep the fuzzer fast (rates are arbitrary: bound the time).
            if a.duration_s() < 0.5 && a.sample_rate >= 8000 {
                let frames = analyze_formants(&a, &FormantOptions::default()).expect("valid options");
                for f in frames {
                    assert!(f.f.iter().chain(&f.b).flatten().all(|v| v.is_finite()));
                }
            }
        }
    }
});
