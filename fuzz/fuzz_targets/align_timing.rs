//! Whatever a reader accepts, the timing model and the keyframe reducer accept too: weights stay
//! in 0..1 and keys within their bound.
#![no_main]

use kuchipaku_analysis::align::parse_alignment;
use kuchipaku_analysis::keyframes::reduce;
use kuchipaku_analysis::timing::{TimingOptions, track_from_alignment};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let Ok(al) = parse_alignment(rest, Path::new("f.lab"), None) else {
        return;
    };
    // Keep the frame count bounded so one input cannot take seconds.
    let duration = al.end().min(30.0);
    let fps = [24.0, 30.0, 60.0, 100.0][usize::from(sel) % 4];
    let opts = TimingOptions {
        fps,
        lead_ms: f64::from(sel % 100),
        ..TimingOptions::default()
    };
    let Ok(track) = track_from_alignment(&al, None, duration, &opts) else {
        return;
    };
    assert!(
        track
            .weights
            .iter()
            .flatten()
            .all(|w| (0.0..=1.0).contains(w))
    );
    let keys = reduce(&track, 0.02);
    assert!(keys.max_deviation(&track) <= 0.02);
});
