//! Formant accuracy on synthetic vowels with known formants, and the CSV format.

use kuchipaku_analysis::audio::read_audio;
use kuchipaku_analysis::formant::{
    FormantOptions, LpcMethod, analyze_formants, write_formants_csv,
};
use std::path::Path;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn synth_vowels_match_truth() {
    // Quasi-closed-phase analysis (the default) lands within a few hertz of the truth.
    let err = check_synth(&FormantOptions::default(), Tolerance::Close);
    // And well inside what plain LPC gets on the same clips (the Praat way: source and
    // harmonics bend it).
    let plain = check_synth(
        &FormantOptions {
            method: LpcMethod::Autocorrelation,
            ..Default::default()
        },
        Tolerance::Loose,
    );
    assert!(
        err * 3.0 < plain,
        "QCP {err:.1} Hz vs autocorrelation {plain:.1} Hz"
    );
}

#[test]
fn synth_vowels_match_truth_with_the_fft_resampler_and_with_burg() {
    check_synth(
        &FormantOptions {
            fast_resample: false,
            ..Default::default()
        },
        Tolerance::Close,
    );
    check_synth(
        &FormantOptions {
            method: LpcMethod::Burg,
            ..Default::default()
        },
        Tolerance::Loose,
    );
}

#[derive(Clone, Copy)]
enum Tolerance {
    /// 1.5 % of the truth (about 5–20 Hz).
    Close,
    /// Plain LPC: 5 %, and 12 % for F1 above f0 170 Hz, where harmonics sample the envelope
    /// sparsely.
    Loose,
}

/// Checks every clip's F1 and F2 (median over the steady part) and that no steady frame is
/// empty; returns the summed absolute error (Hz).
fn check_synth(opts: &FormantOptions, tol: Tolerance) -> f64 {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let text = std::fs::read_to_string(dir.join("synth_truth.csv")).expect("truth");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).expect(n);
    let mut checked = 0;
    let mut total = 0.0;
    for line in lines {
        let r: Vec<&str> = line.split(',').collect();
        let num = |n: &str| r[col(n)].parse::<f64>().expect(n);
        let audio = read_audio(&dir.join(r[col("file")])).expect("wav");
        let frames = analyze_formants(&audio, opts).expect("formants");
        let steady: Vec<_> = frames
            .iter()
            .filter(|f| f.time >= num("steady_t0") && f.time <= num("steady_t1"))
            .collect();
        assert!(steady.len() > 10);
        assert!(
            steady.iter().all(|f| f.f[0].is_some() && f.f[1].is_some()),
            "{}: empty voiced frame",
            r[0]
        );
        let rel = match tol {
            Tolerance::Close => [0.015, 0.015],
            Tolerance::Loose if num("f0") < 170.0 => [0.05, 0.05],
            Tolerance::Loose => [0.12, 0.05],
        };
        for (k, name) in ["F1", "F2"].iter().enumerate() {
            let est = median(
                steady
                    .iter()
                    .filter_map(|f| f.f[k].map(f64::from))
                    .collect(),
            );
            let truth = num(name);
            total += (est - truth).abs();
            assert!(
                (est - truth).abs() <= rel[k] * truth,
                "{} {name}: {est:.0} Hz vs truth {truth:.0} Hz",
                r[0]
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 5);
    total
}

#[test]
fn csv_header_and_empty_cells() {
    let audio = kuchipaku_analysis::audio::Audio::new(vec![0.0; 1600], 16000).expect("audio");
    let frames = analyze_formants(&audio, &FormantOptions::default()).expect("formants");
    assert_eq!(frames.len(), 10);
    assert!((frames[0].time - 0.005).abs() < 1e-12);
    let mut out = Vec::new();
    write_formants_csv(&frames, &mut out).expect("csv");
    let text = String::from_utf8(out).expect("utf8");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,f1,f2,f3,b1,b2,b3,loudness_db"));
    assert_eq!(lines.next(), Some("0.005000,,,,,,,-120.00"));
}

#[test]
fn invalid_options_are_errors() {
    let audio = kuchipaku_analysis::audio::Audio::new(vec![0.1; 1600], 16000).expect("audio");
    for o in [
        FormantOptions {
            step_s: 0.0,
            ..Default::default()
        },
        FormantOptions {
            window_s: f64::NAN,
            ..Default::default()
        },
        FormantOptions {
            max_formant_hz: 50.0,
            ..Default::default()
        },
    ] {
        assert!(analyze_formants(&audio, &o).is_err());
    }
}

/// A DC offset (cheap recording chains) or a gain change does not move the formants.
#[test]
fn dc_offset_and_level_do_not_move_the_formants() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let audio = read_audio(&dir.join("d05_u.wav")).expect("wav");
    let medians = |a: &kuchipaku_analysis::audio::Audio| {
        let frames = analyze_formants(a, &FormantOptions::default()).expect("formants");
        let steady: Vec<_> = frames
            .iter()
            .filter(|f| f.time >= 0.12 && f.time <= 0.4)
            .collect();
        [0, 1].map(|k| {
            median(
                steady
                    .iter()
                    .filter_map(|f| f.f[k].map(f64::from))
                    .collect(),
            )
        })
    };
    let clean = medians(&audio);
    let shifted = kuchipaku_analysis::audio::Audio::new(
        audio.samples.iter().map(|v| 0.5 * v + 0.4).collect(),
        audio.sample_rate,
    )
    .expect("audio");
    let moved = medians(&shifted);
    for k in 0..2 {
        assert!(
            (moved[k] - clean[k]).abs() < 0.01 * clean[k],
            "F{}: {:.0} Hz with DC, {:.0} Hz without",
            k + 1,
            moved[k],
            clean[k]
        );
    }
}
