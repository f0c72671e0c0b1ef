//! Transcript → phones: never panics, and every word has phones of the model's set only.
#![no_main]

use kuchipaku_analysis::am::kana::{Boundary, is_model_phone, parse};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let n = text.chars().count();
    if let Ok(t) = parse(text, "fuzz") {
        assert!(!t.words.is_empty());
        assert_eq!(t.words[0].boundary_before, Boundary::Optional);
        let mut last = 0;
        for w in &t.words {
            assert!(!w.phones.is_empty());
            assert!(
                w.phones
                    .iter()
                    .all(|p| is_model_phone(p) && !matches!(p.as_str(), "sp" | "silB" | "silE"))
            );
            assert!(w.start_char > last && w.start_char <= n);
            last = w.start_char;
        }
    }
});
