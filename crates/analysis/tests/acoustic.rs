//! Calibration, vowel/closure weights on a real sentence, streaming == offline.

use kuchipaku_analysis::acoustic::{AcousticOptions, analyze_acoustic};
use kuchipaku_analysis::audio::{Audio, read_audio};
use kuchipaku_analysis::calibration::Calibration;
use kuchipaku_analysis::stream::StreamAnalyzer;
use std::path::{Path, PathBuf};

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample")
}

fn calib_paths() -> Vec<PathBuf> {
    ["a", "i", "u", "e", "o"]
        .iter()
        .map(|v| sample().join(format!("calib/spk1_vowel_{v}.wav")))
        .collect()
}

fn calibration() -> Calibration {
    let p = calib_paths();
    Calibration::from_recordings([&p[0], &p[1], &p[2], &p[3], &p[4]]).expect("calibration")
}

#[test]
fn calibration_round_trip_and_contents() {
    let cal = calibration();
    assert_eq!(cal.vowels.len(), 5);
    let f1 = |i: usize| cal.vowels[i].formants_hz[0].expect("F1");
    assert!(f1(0) > f1(1) && f1(0) > f1(2), "a has the highest F1");
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("spk1.calib.json");
    cal.save(&path).expect("save");
    assert_eq!(Calibration::load(&path).expect("load"), cal);
    // Only the target file is left behind (the temporary one was renamed).
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 1);
    std::fs::write(&path, "{\"version\": 99}").expect("write");
    assert!(Calibration::load(&path).is_err());
    // A file from before the murmur split was recorded keeps its 1 kHz; a new one has the
    // current split; a nonsensical split is refused.
    assert_eq!(
        cal.high_split_hz,
        kuchipaku_analysis::features::HIGH_SPLIT_HZ
    );
    let mut json: serde_json::Value = serde_json::to_value(&cal).expect("json");
    json.as_object_mut()
        .expect("object")
        .remove("high_split_hz");
    std::fs::write(&path, json.to_string()).expect("write");
    assert_eq!(
        Calibration::load(&path).expect("old file").high_split_hz,
        1000.0
    );
    json["high_split_hz"] = serde_json::json!(-5.0);
    std::fs::write(&path, json.to_string()).expect("write");
    let e = Calibration::load(&path).expect_err("bad split").to_string();
    assert!(e.contains("high_split_hz"), "{e}");
}

#[test]
fn calibration_rejects_silent_and_duplicate_clips() {
    let p = calib_paths();
    let dir = tempfile::tempdir().expect("tmp");
    let silent = dir.path().join("silent.wav");
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: 16000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(&silent, spec).expect("wav");
    for _ in 0..8000 {
        w.write_sample(0i16).expect("sample");
    }
    w.finalize().expect("finalize");
    let e =
        Calibration::from_recordings([&p[0], &silent, &p[2], &p[3], &p[4]]).expect_err("silent");
    assert!(
        e.to_string().contains("silent.wav") && e.to_string().contains("silent"),
        "{e}"
    );
    // /a/ recorded where /i/ should be.
    let e =
        Calibration::from_recordings([&p[0], &p[0], &p[2], &p[3], &p[4]]).expect_err("duplicate");
    assert!(e.to_string().contains("same vowel"), "{e}");
}

/// Frames in the centre 60 % of segments of `phones` in a truth .lab.
fn centre_frames(
    lab: &str,
    track: &kuchipaku_analysis::Track,
    phones: &[&str],
) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for line in lab.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        let (s, e): (f64, f64) = (f[0].parse().expect("start"), f[1].parse().expect("end"));
        let ph = f[2].trim_end_matches(':');
        if !phones.contains(&ph) {
            continue;
        }
        for n in 0..track.len() {
            let t = track.time(n);
            if t >= s + 0.2 * (e - s) && t <= e - 0.2 * (e - s) {
                out.push((n, ph.to_owned()));
            }
        }
    }
    out
}

#[test]
fn vowels_and_closures_on_a_sentence() {
    let opts = AcousticOptions {
        fps: 100.0,
        calibration: Some(calibration()),
        ..Default::default()
    };
    let mut vowel = (0, 0, 0);
    let mut closed = (0, 0);
    for s in ["spk1_s01", "spk1_s05"] {
        let audio = read_audio(&sample().join(format!("{s}.wav"))).expect("wav");
        let track = analyze_acoustic(&audio, &opts).expect("analyze");
        assert_eq!(track.len(), (audio.duration_s() * 100.0).ceil() as usize);
        assert!(
            track
                .weights
                .iter()
                .flatten()
                .all(|w| w.is_finite() && (0.0..=1.0).contains(w))
        );
        let lab = std::fs::read_to_string(sample().join(format!("{s}.truth.lab"))).expect("lab");
        let vowels = ["a", "i", "u", "e", "o"];
        for (n, ph) in centre_frames(&lab, &track, &vowels) {
            let w = &track.weights[n][..5];
            let arg = (0..5).fold(0, |b, i| if w[i] > w[b] { i } else { b });
            vowel.0 += 1;
            if vowels[arg] == ph && w.iter().sum::<f32>() >= 0.2 {
                vowel.1 += 1;
            }
            if w.iter().copied().fold(0.0, f32::max) < 0.25 {
                vowel.2 += 1;
            }
        }
        for (n, _) in centre_frames(&lab, &track, &["m", "b", "p", "my", "by", "py"]) {
            closed.0 += 1;
            if track.weights[n][..5].iter().copied().fold(0.0, f32::max) < 0.25 {
                closed.1 += 1;
            }
        }
    }
    let pct = |a: usize, b: usize| 100.0 * a as f64 / b as f64;
    assert!(vowel.0 > 100 && closed.0 > 10);
    assert!(
        pct(vowel.1, vowel.0) >= 80.0,
        "right vowel {:.1} %",
        pct(vowel.1, vowel.0)
    );
    assert!(
        pct(closed.1, closed.0) >= 70.0,
        "closed {:.1} %",
        pct(closed.1, closed.0)
    );
    assert!(
        pct(vowel.2, vowel.0) <= 8.0,
        "vowels closed {:.1} %",
        pct(vowel.2, vowel.0)
    );
}

#[test]
fn streaming_equals_offline() {
    let audio = read_audio(&sample().join("spk1_s01.wav")).expect("wav");
    for (fps, rate) in [(60.0, 16000), (24.0, 16000), (100.0, 44100)] {
        let audio = audio.resampled(rate).expect("resample");
        let opts = AcousticOptions {
            fps,
            calibration: Some(calibration()),
            ..Default::default()
        };
        let offline = analyze_acoustic(&audio, &opts).expect("offline");
        let mut an = StreamAnalyzer::new(rate, opts.clone()).expect("stream");
        assert!(
            fps != 60.0 || an.latency_s() <= 0.050,
            "latency {} s",
            an.latency_s()
        );
        let mut frames = Vec::new();
        let mut pos = 0;
        let mut step = 1usize;
        while pos < audio.samples.len() {
            let end = (pos + step).min(audio.samples.len());
            let got = an.push(&audio.samples[pos..end]);
            // Frames come out in order, never twice.
            for f in &got {
                assert_eq!(f.frame, frames.len());
                frames.push(*f);
            }
            pos = end;
            step = (step * 7 + 3) % 1500 + 1;
        }
        frames.extend(an.finish());
        assert_eq!(frames.len(), offline.len());
        for (f, w) in frames.iter().zip(&offline.weights) {
            assert_eq!(&f.weights[..], &w[..], "frame {} at {fps} fps", f.frame);
        }
    }
}

#[test]
fn default_calibration_is_usable() {
    let audio = Audio::new(
        (0..16000).map(|i| (i as f32 * 0.05).sin() * 0.3).collect(),
        16000,
    )
    .expect("audio");
    let t = analyze_acoustic(&audio, &AcousticOptions::default()).expect("analyze");
    assert_eq!(t.len(), 60);
    assert_eq!(t.shapes, kuchipaku_analysis::default_shapes());
}

/// Reading the file block by block gives the same track as reading it whole.
#[test]
fn file_analysis_streams_to_the_same_track() {
    let path = sample().join("spk1_s01.wav");
    let opts = kuchipaku_analysis::acoustic::AcousticOptions {
        fps: 30.0,
        calibration: Some(calibration()),
        ..Default::default()
    };
    let whole = kuchipaku_analysis::acoustic::analyze_acoustic(
        &kuchipaku_analysis::audio::read_audio(&path).expect("wav"),
        &opts,
    )
    .expect("whole");
    let streamed = kuchipaku_analysis::acoustic::analyze_acoustic_file(&path, &opts).expect("file");
    assert_eq!(whole, streamed);
    let dir = tempfile::tempdir().expect("tmp");
    let empty = dir.path().join("empty.wav");
    std::fs::write(&empty, []).expect("write");
    let e = kuchipaku_analysis::acoustic::analyze_acoustic_file(&empty, &opts)
        .expect_err("empty")
        .to_string();
    assert!(e.contains("empty.wav"), "{e}");
}
