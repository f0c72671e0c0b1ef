//! A muted microphone (digital silence) or a steady hiss keeps the mouth shut however long the
//! take runs: the streaming analyser's speech level must not sink to the silence and read it as
//! speech, and a frame that does not stand out of the background's noise floor is no speech.
//! Speech after either still opens the mouth at once.

use kuchipaku_analysis::acoustic::AcousticOptions;
use kuchipaku_live::LiveAnalyzer;

fn opened(signal: impl Fn(usize) -> f32, seconds: usize) -> (usize, usize, Option<f64>) {
    let rate = 16_000;
    let opts = AcousticOptions {
        fps: 60.0,
        ..AcousticOptions::default()
    };
    let mut live = LiveAnalyzer::new(rate, 1, opts).expect("analyser");
    let mut frames = Vec::new();
    let block = 160;
    for b in 0..seconds * rate as usize / block {
        let samples: Vec<f32> = (0..block).map(|k| signal(b * block + k)).collect();
        frames.extend(live.push(&samples));
    }
    frames.extend(live.finish());
    let open: Vec<usize> = frames
        .iter()
        .enumerate()
        .filter(|(_, f)| f.weights[..5].iter().fold(0.0f32, |a, &w| a.max(w)) >= 0.25)
        .map(|(n, _)| n)
        .collect();
    (
        open.len(),
        frames.len(),
        open.first().map(|&n| n as f64 / 60.0),
    )
}

#[test]
fn digital_silence_keeps_the_mouth_shut() {
    let (open, total, first) = opened(|_| 0.0, 30);
    assert_eq!(
        open, 0,
        "{open} of {total} frames open, the first at {first:?} s"
    );
}

/// A vowel-like buzz (an "a") from `from_s` on, silence before.
fn buzz_from(from_s: f32) -> impl Fn(usize) -> f32 {
    move |k: usize| {
        let t = k as f32 / 16_000.0;
        if t < from_s {
            0.0
        } else {
            let f0 = 120.0;
            // Formant-ish: harmonics weighted towards 700 Hz and 1200 Hz (an "a").
            (1..30)
                .map(|h| {
                    let f = f0 * h as f32;
                    let w = (-((f - 700.0) / 200.0).powi(2)).exp()
                        + 0.6 * (-((f - 1200.0) / 250.0).powi(2)).exp();
                    w * (std::f32::consts::TAU * f * t).sin()
                })
                .sum::<f32>()
                * 0.05
        }
    }
}

#[test]
fn speech_after_a_long_silence_still_opens_the_mouth() {
    // 20 s of a muted microphone, then a vowel-like buzz: the floor must not hide it.
    let (open, _, first) = opened(buzz_from(20.0), 22);
    let first = first.expect("the vowel opens the mouth");
    assert!((20.0..20.3).contains(&first), "first open at {first} s");
    assert!(open > 60, "open for {open} of 120 frames of the vowel");
}

/// White noise at `db` dBFS RMS (deterministic).
fn hiss(db: f32) -> impl Fn(usize) -> f32 {
    let amp = 10f32.powf(db / 20.0) * 3f32.sqrt();
    move |k: usize| {
        let mut x = (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
        x ^= x >> 29;
        x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        x ^= x >> 32;
        amp * ((x >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0)
    }
}

#[test]
fn a_steady_hiss_keeps_the_mouth_shut() {
    for db in [-70.0, -55.0] {
        let (open, total, first) = opened(hiss(db), 20);
        assert!(
            open == 0,
            "hiss at {db} dBFS: {open} of {total} frames open, the first at {first:?} s"
        );
    }
}

#[test]
fn speech_over_a_hiss_still_opens_the_mouth() {
    // 10 s of −60 dBFS hiss, then the buzz over it (about 30 dB louder).
    let (noise, buzz) = (hiss(-60.0), buzz_from(10.0));
    let (open, _, first) = opened(|k| noise(k) + buzz(k), 12);
    let first = first.expect("the vowel opens the mouth");
    assert!((10.0..10.3).contains(&first), "first open at {first} s");
    assert!(open > 60, "open for {open} of 120 frames of the vowel");
}
