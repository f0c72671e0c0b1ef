//! Live input's end-to-end latency, measured through the microphone's code path (blocks into
//! `live::run`): ≤ 50 ms at the default settings, and it moves with the settings the way the
//! framing says. Run with `--nocapture` to see the figures; `examples/live_bench.rs` prints the
//! README's table.

use kuchipaku_analysis::acoustic::AcousticOptions;
use kuchipaku_analysis::audio::{Audio, read_audio};
use kuchipaku_live::latency::{EVENTS, Figures, Setting, measure};
use std::path::Path;

fn vowel() -> Audio {
    read_audio(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample/calib/spk1_vowel_a.wav"),
    )
    .expect("the bundled /a/")
}

fn show(f: &Figures) {
    let ms = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{:.1}", x * 1000.0))
            .collect::<Vec<_>>()
            .join(" ")
    };
    println!(
        "{} fps, {:.0} ms blocks, {} Hz × {}: onset {} ms; release {} ms; analyser {:.1} ms",
        f.setting.fps,
        f.setting.block_s * 1000.0,
        f.setting.rate,
        f.setting.channels,
        ms(&f.onset_s),
        ms(&f.release_s),
        f.algorithmic_s * 1000.0
    );
}

#[test]
fn default_settings_answer_within_50_ms() {
    let f = measure(&Setting::default(), &vowel(), &AcousticOptions::default()).expect("measured");
    show(&f);
    assert_eq!(f.onset_s.len(), EVENTS);
    assert_eq!(f.release_s.len(), EVENTS);
    assert!(f.worst_s() <= 0.050, "worst {:.1} ms", f.worst_s() * 1000.0);
    // Causal: nothing answers before a block holding the event has been handed over.
    let block = Setting::default().block_s;
    for l in f.onset_s.iter().chain(&f.release_s) {
        assert!(*l > 0.0 && *l < 0.050, "{l}");
    }
    assert!(
        Figures::mean(&f.onset_s) >= block / 2.0,
        "a block's wait is part of the latency"
    );
}

#[test]
fn latency_follows_the_block_size_and_the_frame_rate() {
    let v = vowel();
    let o = AcousticOptions::default();
    let d = Setting::default();
    let at = |s: Setting| {
        let f = measure(&s, &v, &o).expect("measured");
        show(&f);
        Figures::mean(&f.onset_s) + Figures::mean(&f.release_s)
    };
    let small = at(Setting {
        block_s: 0.005,
        ..d
    });
    let big = at(Setting {
        block_s: 0.040,
        ..d
    });
    assert!(big > small + 0.010, "40 ms blocks {big} vs 5 ms {small}");
    let slow = at(Setting { fps: 24.0, ..d });
    assert!(slow > at(d) + 0.005, "24 fps is later than 60 fps: {slow}");
}
