//! Julius repairs and the pipeline on the bundled sample (assets/sample, spk1 of the corpus).

use kuchipaku_analysis::align::{Alignment, read_alignment};
use kuchipaku_analysis::julius::{
    ZeroRun, find_zero_runs, julius_prep, looks_like_kit, read_i16, repair_zero_strip,
};
use kuchipaku_analysis::pipeline::{AnalyzeOptions, analyze};
use kuchipaku_analysis::{CLOSED, VOWELS};
use std::path::{Path, PathBuf};

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/sample")
        .join(name)
}

/// Where a sample of the original lands after Julius deletes the runs.
fn strip_time(t: f64, runs: &[ZeroRun], sr: u32) -> f64 {
    let s = t * f64::from(sr);
    let mut removed = 0.0;
    for r in runs {
        let (a, b) = (r.start as f64, (r.start + r.len) as f64);
        if s >= b {
            removed += r.len as f64;
        } else if s > a {
            removed += s - a;
        }
    }
    (s - removed) / f64::from(sr)
}

#[test]
fn repair_inverts_julius_stripping_on_real_audio() {
    let (mut samples, sr) = read_i16(&sample("spk1_s01.wav")).expect("wav");
    // Half a second of digital silence inside the pause (truth: sp at 1.255-1.575 s), as in the
    // corpus's zeros_mid_500ms_in_pause case.
    let at = (1.4 * f64::from(sr)) as usize;
    samples.splice(at..at, std::iter::repeat_n(0i16, 8000));
    let runs = find_zero_runs(&samples);
    assert!(runs.iter().any(|r| r.len >= 8000));
    let mut truth = read_alignment(&sample("spk1_s01.truth.lab"), None).expect("truth");
    for s in &mut truth.segments {
        for t in [&mut s.start, &mut s.end] {
            if *t > 1.4 {
                *t += 0.5;
            }
        }
    }
    // A perfect aligner run on the stripped audio.
    let mut julius: Alignment = truth.clone();
    for s in &mut julius.segments {
        s.start = strip_time(s.start, &runs, sr);
        s.end = strip_time(s.end, &runs, sr);
    }
    let late = julius
        .segments
        .iter()
        .zip(&truth.segments)
        .map(|(a, b)| b.start - a.start)
        .fold(0.0, f64::max);
    assert!(late > 0.5, "{late}");
    let rep = repair_zero_strip(&mut julius, &samples, sr);
    assert_eq!(rep.runs, runs.len());
    for (a, b) in julius.segments.iter().zip(&truth.segments) {
        // Exact except for boundaries that fell inside a deleted run (put at its start).
        assert!(
            (a.start - b.start).abs() < 1e-9
                || runs.iter().any(|r| {
                    let s = b.start * f64::from(sr);
                    s > r.start as f64 && s < (r.start + r.len) as f64
                }),
            "{a:?} vs {b:?}"
        );
    }
}

#[test]
fn julius_prep_writes_zero_safe_audio_and_safe_lines() {
    let dir = tempfile::tempdir().expect("tmp");
    let rep =
        julius_prep(&sample("spk1_s01.wav"), &sample("spk1_s01.txt"), dir.path()).expect("prep");
    assert_eq!(rep.wav, dir.path().join("spk1_s01.wav"));
    let (orig, _) = read_i16(&sample("spk1_s01.wav")).expect("orig");
    let (safe, sr) = read_i16(&rep.wav).expect("safe");
    assert_eq!(sr, 16000);
    assert_eq!(orig.len(), safe.len());
    assert!(find_zero_runs(&safe).is_empty());
    assert_eq!(rep.runs_dithered, find_zero_runs(&orig).len());
    let changed = orig.iter().zip(&safe).filter(|(a, b)| a != b).count();
    assert_eq!(changed, rep.samples_changed);
    assert!(
        orig.iter()
            .zip(&safe)
            .all(|(a, b)| (i32::from(*a) - i32::from(*b)).abs() <= 1)
    );
    let text = std::fs::read_to_string(&rep.transcript).expect("txt");
    assert_eq!(
        text.trim(),
        std::fs::read_to_string(sample("spk1_s01.txt"))
            .expect("txt")
            .trim()
    );
    assert_eq!(rep.lines, 1);
}

#[test]
fn pipeline_with_truth_and_julius_alignments() {
    let wav = sample("spk1_s01.wav");
    let truth_path = sample("spk1_s01.truth.lab");
    let truth = read_alignment(&truth_path, None).expect("truth");
    let opts = AnalyzeOptions {
        fps: 100.0,
        alignment: Some(truth_path.clone()),
        max_error: Some(0.02),
        ..AnalyzeOptions::default()
    };
    let track = analyze(&wav, &opts).expect("analyze");
    assert_eq!(
        track.source.alignment.as_deref(),
        Some(truth_path.display().to_string().as_str())
    );
    let keys = track.keys.as_ref().expect("keys");
    assert!(keys.max_deviation(&track) <= 0.02);
    let (mut ok, mut n, mut closed, mut cn) = (0, 0, 0, 0);
    for seg in &truth.segments {
        let l = seg.end - seg.start;
        let v = VOWELS
            .iter()
            .position(|v| seg.phone.trim_end_matches(':') == *v);
        let c = matches!(seg.phone.as_str(), "m" | "b" | "p" | "my" | "by" | "py");
        for f in 0..track.len() {
            let t = track.time(f);
            if t < seg.start + 0.2 * l || t > seg.end - 0.2 * l {
                continue;
            }
            let row = &track.weights[f];
            if let Some(v) = v {
                n += 1;
                ok += usize::from((0..5).all(|k| k == v || row[k] < row[v]));
            }
            if c {
                cn += 1;
                closed += usize::from(
                    row[..5].iter().all(|&w| w < 0.25) && track.weight(f, CLOSED) > 0.9,
                );
            }
        }
    }
    assert!(ok * 100 >= 98 * n, "vowels {ok}/{n}");
    assert!(closed * 100 >= 98 * cn, "closures {closed}/{cn}");

    // The kit's output is recognised as such; repaired, every time moves later (never earlier).
    let jpath = sample("spk1_s01.julius.lab");
    let face = read_alignment(&jpath, None).expect("julius");
    assert!(looks_like_kit(&face));
    assert!(!looks_like_kit(&truth));
    let fixed = analyze(
        &wav,
        &AnalyzeOptions {
            julius_fix: true,
            alignment: Some(jpath.clone()),
            ..AnalyzeOptions::default()
        },
    )
    .expect("fixed");
    let plain = analyze(
        &wav,
        &AnalyzeOptions {
            julius_fix: false,
            alignment: Some(jpath),
            ..AnalyzeOptions::default()
        },
    )
    .expect("plain");
    // The fix never touches alignments that are not Julius output.
    let truth_off = analyze(
        &wav,
        &AnalyzeOptions {
            julius_fix: false,
            alignment: Some(truth_path.clone()),
            ..AnalyzeOptions::default()
        },
    )
    .expect("truth");
    let truth_on = analyze(
        &wav,
        &AnalyzeOptions {
            alignment: Some(truth_path),
            ..AnalyzeOptions::default()
        },
    )
    .expect("truth");
    assert_eq!(truth_on.weights, truth_off.weights);
    assert_eq!(fixed.len(), plain.len());
    assert_ne!(fixed.weights, plain.weights);
}

#[test]
fn pipeline_errors_name_the_file() {
    let dir = tempfile::tempdir().expect("tmp");
    let bad = dir.path().join("late.lab");
    std::fs::write(&bad, "10.0 11.0 a\n11.0 12.0 i\n").expect("write");
    let e = analyze(
        &sample("spk1_s01.wav"),
        &AnalyzeOptions {
            alignment: Some(bad),
            ..AnalyzeOptions::default()
        },
    )
    .expect_err("labels past the end");
    let m = e.to_string();
    assert!(
        m.contains("late.lab:1:") && m.contains("past the end"),
        "{m}"
    );
}
