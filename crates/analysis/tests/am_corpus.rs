//! The built-in acoustic model on the dev corpus (`tests/corpus`) and on real people's speech
//! (`tests/realvoice`), scored as `shared/tools/score_lipsync.py` scores them (`common::score`),
//! with the figures the README states asserted (at most 2 points below them, never below the
//! issue's floors where they are met).
//!
//! `cargo test --release -p kuchipaku-analysis --test am_corpus -- --nocapture` prints them.

mod common;

use common::score::{Acc, corpus, csv_of, read_lab, score_csv};
use kuchipaku_analysis::align::{Alignment, boundary_differences, read_alignment};
use kuchipaku_analysis::am::aligner::{AlignOptions, align_features};
use kuchipaku_analysis::am::{binhmm, kana, recognize};
use kuchipaku_analysis::audio::{Audio, read_audio};
use kuchipaku_analysis::calibration::Calibration;
use kuchipaku_analysis::pipeline::{AnalyzeOptions, TranscriptText, analyze};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn wavs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "wav"))
        .collect();
    v.sort();
    v
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .unwrap_or_default()
        .to_string_lossy()
        .to_string()
}

fn aligned(audio: &Audio, text: &str, vtln: bool) -> Alignment {
    let model = binhmm::bundled().expect("bundled model");
    let tr = kana::parse(text, "test").expect("transcript");
    let feats = recognize::features(model, audio, vtln, false).expect("features");
    let opts = AlignOptions {
        vtln,
        ..AlignOptions::default()
    };
    align_features(
        model,
        &feats.data,
        feats.dim,
        audio.duration_s(),
        &recognize::words(&tr),
        &opts,
        "test",
    )
    .expect("alignment")
    .to_alignment()
}

fn within(d: &[f64], ms: f64) -> f64 {
    100.0 * d.iter().filter(|x| x.abs() * 1000.0 <= ms + 1e-6).count() as f64 / d.len() as f64
}

fn median_abs_ms(d: &[f64]) -> f64 {
    let mut a: Vec<f64> = d.iter().map(|x| x.abs() * 1000.0).collect();
    a.sort_by(f64::total_cmp);
    a[a.len() / 2]
}

/// Without the voice warp the front end and search are Julius's: its `-nostrip` boundaries are
/// found again (in the kit's time convention, 12.5 ms after the frame boundary; ours is
/// `DEFAULT_OFFSET_MS`). With the warp (the default), boundaries are closer to the truth than
/// Julius's: median no worse, bias within ±3 ms.
#[test]
fn alignment_matches_julius_and_the_truth() {
    let c = corpus();
    let offset = AlignOptions::default().offset_ms;
    let (mut vs_julius, mut vs_truth) = (Vec::new(), Vec::new());
    for wav in wavs(&c.join("wav")) {
        let s = stem(&wav);
        let audio = read_audio(&wav).expect("audio");
        let text = std::fs::read_to_string(wav.with_extension("txt")).expect("txt");
        let julius = read_alignment(&c.join(format!("julius/nostrip/{s}.lab")), None).expect("lab");
        let truth = read_alignment(&c.join(format!("truth/{s}.lab")), None).expect("lab");
        let plain = aligned(&audio, &text, false);
        vs_julius.extend(
            boundary_differences(&plain, &julius)
                .into_iter()
                .map(|d| d + (12.5 - offset) / 1000.0),
        );
        vs_truth.extend(boundary_differences(&aligned(&audio, &text, true), &truth));
    }
    let parity = within(&vs_julius, 10.0);
    let median = median_abs_ms(&vs_truth);
    let bias = vs_truth.iter().sum::<f64>() * 1000.0 / vs_truth.len() as f64;
    println!(
        "parity with Julius (no warp): {parity:.1} % of {} boundaries within 10 ms; vs truth (warp): median {median:.1} ms, bias {bias:+.1} ms, {:.1} % within 20 ms",
        vs_julius.len(),
        within(&vs_truth, 20.0)
    );
    assert!(vs_julius.len() > 2500 && vs_truth.len() > 2500);
    assert!(parity >= 96.4, "parity {parity:.1} %");
    assert!(median <= 12.5, "median {median:.1} ms");
    assert!(bias.abs() <= 3.0, "bias {bias:+.1} ms");
    assert!(within(&vs_truth, 20.0) >= 80.4);
}

fn score_set(
    wav_dir: &Path,
    lab_dir: &Path,
    fps: f64,
    opts: impl Fn(&Path) -> AnalyzeOptions,
) -> BTreeMap<String, Acc> {
    let mut by: BTreeMap<String, Acc> = BTreeMap::new();
    for wav in wavs(wav_dir) {
        let s = stem(&wav);
        let truth = read_lab(&lab_dir.join(format!("{s}.lab")));
        let track = analyze(&wav, &opts(&wav)).unwrap_or_else(|e| panic!("{s}: {e}"));
        let acc = score_csv(&truth, &csv_of(&track), fps);
        by.entry(s.split('_').next().unwrap_or("").to_string())
            .or_default()
            .add(&acc);
        by.entry("all".into()).or_default().add(&acc);
    }
    by
}

fn opts100() -> AnalyzeOptions {
    let mut o = AnalyzeOptions {
        fps: 100.0,
        ..AnalyzeOptions::default()
    };
    o.timing.lead_ms = 0.0;
    o
}

/// `analyze --transcript`: the hiragana transcripts aligned internally.
#[test]
fn lip_sync_from_a_transcript() {
    let c = corpus();
    let by = score_set(&c.join("wav"), &c.join("truth"), 100.0, |wav| {
        AnalyzeOptions {
            transcript: Some(TranscriptText {
                text: std::fs::read_to_string(wav.with_extension("txt")).expect("txt"),
                source: "txt".into(),
            }),
            ..opts100()
        }
    });
    let all = by["all"];
    println!("transcript: {}", all.show());
    assert!(all.vowel() >= 95.5, "{}", all.show());
    assert!(all.closure() >= 98.0, "{}", all.show());
    assert!(all.false_closed() <= 3.0, "{}", all.show());
}

/// Audio alone, no calibration (the phone loop, warped to each voice), every dev speaker.
#[test]
fn audio_alone_without_calibration_every_dev_speaker() {
    let c = corpus();
    let by = score_set(&c.join("wav"), &c.join("truth"), 100.0, |_| opts100());
    for (spk, acc) in &by {
        println!("audio alone, {spk}: {}", acc.show());
    }
    // README: spk0 93.1, spk1 90.9, spk2 88.3, spk3 92.8 % right vowels.
    for (spk, v) in [
        ("spk0", 91.1),
        ("spk1", 88.9),
        ("spk2", 86.5),
        ("spk3", 90.8),
    ] {
        let a = by[spk];
        assert!(a.vowel() >= v, "{spk}: {}", a.show());
        // README: closures 92.3 / 90.4 / 92.5 / 93.2 %.
        assert!(a.closure() >= 88.4, "{spk}: {}", a.show());
        assert!(a.false_closed() <= 4.0, "{spk}: {}", a.show());
    }
}

/// Each dev speaker's calibration, made from its five vowel clips at their own level.
fn calibrations(c: &Path) -> BTreeMap<String, Calibration> {
    ["spk0", "spk1", "spk2", "spk3"]
        .into_iter()
        .map(|spk| {
            let v = |x: &str| c.join(format!("calib/{spk}_vowel_{x}.wav"));
            let cal = Calibration::from_recordings([&v("a"), &v("i"), &v("u"), &v("e"), &v("o")])
                .expect("calibration");
            (spk.to_string(), cal)
        })
        .collect()
}

/// Audio alone with each speaker's five-vowel calibration: the phone loop's timing and closures
/// with the calibrated spectrum's vowels (README: 93.9 %, spk0–3 96.4 / 93.8 / 89.8 / 95.1 %),
/// at least as good as the calibrated spectral path alone (89.9 %).
#[test]
fn audio_alone_with_a_calibration_fuses_the_spectrum() {
    let c = corpus();
    let calib = calibrations(&c);
    let by = score_set(&c.join("wav"), &c.join("truth"), 100.0, |wav| {
        let spk = stem(wav).split('_').next().unwrap_or("").to_string();
        AnalyzeOptions {
            calibration: Some(calib[&spk].clone()),
            ..opts100()
        }
    });
    for (spk, acc) in &by {
        println!("calibrated, {spk}: {}", acc.show());
    }
    let all = by["all"];
    assert!(all.vowel() >= 92.2, "{}", all.show());
    assert!(
        all.closure() >= 90.2 && all.false_closed() <= 4.0,
        "{}",
        all.show()
    );
    for (spk, v) in [
        ("spk0", 94.4),
        ("spk1", 91.8),
        ("spk2", 89.1),
        ("spk3", 93.1),
    ] {
        assert!(by[spk].vowel() >= v, "{spk}: {}", by[spk].show());
    }
}

/// Real people, no calibration, at their own levels.
#[test]
fn audio_alone_real_voices() {
    let root = corpus().join("../realvoice");
    let mut sets = Vec::new();
    for (set, vowel, closure, closed) in [
        ("pdaa_powerlaw", 93.0, Some(93.3), 3.4),
        ("commonvoice_ja", 78.4, Some(78.0), 12.4),
        ("world_vaiueo", 98.0, None, 4.5),
    ] {
        let d = root.join(set);
        let by = score_set(&d.join("wav"), &d.join("lab"), 100.0, |_| opts100());
        let a = by["all"];
        println!("{set}: {}", a.show());
        assert!(a.vowel() >= vowel, "{set}: {}", a.show());
        if let Some(cl) = closure {
            assert!(a.closure() >= cl, "{set}: {}", a.show());
        }
        assert!(a.false_closed() <= closed, "{set}: {}", a.show());
        sets.push(a);
    }
    // The segmentation kit's own sample (a real speaker; Julius's labels as the reference).
    let c = corpus().join("segkit_sample");
    let truth = read_lab(&c.join("sample.julius.lab"));
    let track = analyze(&c.join("sample.wav"), &opts100()).expect("sample");
    let a = score_csv(&truth, &csv_of(&track), 100.0);
    println!("segkit_sample: {}", a.show());
    assert!(a.vowel() >= 93.7 && a.false_closed() <= 2.0, "{}", a.show());
}

/// A voice higher than any in the corpus: each line played 1.2× faster (the same samples at
/// 1.2× the rate: formants and pitch × 1.2, timings ÷ 1.2), spk2 then sits near 1.66 × the
/// model's average, where the warp grid ends. README: 88.2 % right vowels, 92.1 % closures, 4.3 %
/// vowel frames closed; with the grid ending at 1.34, 81.2 / 79.4 / 3.8 % (`eval_lipsync` on
/// the same copies; spk2 53.1 → 85.8 %).
#[test]
fn a_higher_faster_voice_is_warped_to_the_model() {
    const SPEED: f64 = 1.2;
    let c = corpus();
    let dir = corpus_copy("fast", |_, a| {
        let rate = (f64::from(a.sample_rate) * SPEED).round() as u32;
        (a.samples.clone(), rate)
    });
    let mut acc = Acc::default();
    for wav in wavs(&c.join("wav")) {
        let s = stem(&wav);
        let truth: Vec<(f64, f64, String)> = read_lab(&c.join(format!("truth/{s}.lab")))
            .into_iter()
            .map(|(s, e, p)| (s / SPEED, e / SPEED, p))
            .collect();
        let track = analyze(&dir.join(format!("{s}.wav")), &opts100()).expect("track");
        acc.add(&score_csv(&truth, &csv_of(&track), 100.0));
    }
    println!("1.2x faster: {}", acc.show());
    assert!(acc.vowel() >= 86.2, "{}", acc.show());
    assert!(acc.closure() >= 90.3, "{}", acc.show());
    assert!(acc.false_closed() <= 6.2, "{}", acc.show());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A 16-bit copy of each corpus line in a fresh temporary folder named after `tag`: the samples
/// (on the −1..1 scale) and the rate `change` makes of the line's stem and audio.
fn corpus_copy(tag: &str, change: impl Fn(&str, &Audio) -> (Vec<f32>, u32)) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kuchipaku-am-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    for wav in wavs(&corpus().join("wav")) {
        let a = read_audio(&wav).expect("audio");
        let (samples, sample_rate) = change(&stem(&wav), &a);
        let spec = hound::WavSpec {
            channels: 1,
            sample_rate,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let mut w =
            hound::WavWriter::create(dir.join(wav.file_name().expect("name")), spec).expect("wav");
        for s in samples {
            w.write_sample((s * 32767.0).round().clamp(-32768.0, 32767.0) as i16)
                .expect("sample");
        }
        w.finalize().expect("wav");
    }
    dir
}

/// The corpus lines in `d` (named as in `tests/corpus/wav`) scored against the truth, with or
/// without each speaker's calibration.
fn score_corpus_copy(d: &Path, calib: Option<&BTreeMap<String, Calibration>>) -> Acc {
    score_corpus_copy_with(d, calib, &opts100())
}

/// [`score_corpus_copy`] from `base`'s options.
fn score_corpus_copy_with(
    d: &Path,
    calib: Option<&BTreeMap<String, Calibration>>,
    base: &AnalyzeOptions,
) -> Acc {
    let c = corpus();
    let mut acc = Acc::default();
    for wav in wavs(&c.join("wav")) {
        let s = stem(&wav);
        let truth = read_lab(&c.join(format!("truth/{s}.lab")));
        let spk = s.split('_').next().unwrap_or("");
        let opts = AnalyzeOptions {
            calibration: calib.map(|c| c[spk].clone()),
            ..base.clone()
        };
        let track = analyze(&d.join(format!("{s}.wav")), &opts).expect("track");
        acc.add(&score_csv(&truth, &csv_of(&track), 100.0));
    }
    acc
}

/// Whether two scores agree within `vowel`, `closure` and `closed` points.
fn assert_near(what: &str, loud: &Acc, other: &Acc, vowel: f64, closure: f64, closed: f64) {
    println!("{what}: {}\n  as recorded: {}", other.show(), loud.show());
    assert!((loud.vowel() - other.vowel()).abs() <= vowel, "{what}");
    assert!(
        (loud.closure() - other.closure()).abs() <= closure,
        "{what}"
    );
    assert!(
        (loud.false_closed() - other.false_closed()).abs() <= closed,
        "{what}"
    );
}

/// The same lines 20 dB quieter (re-quantised to 16 bits, so with 20 dB more quantisation noise
/// relative to the speech) give the same vowels, closures and open mouths within a point
/// (README: 0.6, 0.6 and 0.5 points), with no calibration and with each speaker's calibration
/// made at the clips' own level (0.0, 0.5 and 0.5). Peaking at −40 dBFS (each line scaled on
/// its own, 26–38 dB down) the vowels stay within 1.4 points (0.4 with the calibration) and the
/// open mouths within 0.1, but the closures lose 3.7–3.8 (README): the quiet closures keep 3–5
/// bits there.
#[test]
fn a_quieter_recording_gives_the_same_track() {
    let c = corpus();
    let quiet = corpus_copy("level", |_, a| {
        (a.samples.iter().map(|s| s * 0.1).collect(), a.sample_rate)
    });
    let peak = corpus_copy("peak", |_, a| {
        let top = a.samples.iter().fold(0f32, |m, s| m.max(s.abs()));
        let g = 0.01 / top.max(1e-9);
        (a.samples.iter().map(|s| s * g).collect(), a.sample_rate)
    });
    let calib = calibrations(&c);
    // Within (vowel, closure, closed) points of the line as recorded: 20 dB down, then peaking
    // at −40 dBFS (with the calibration made at the clips' level the vowels come back: 0.4
    // points off).
    for (calibrated, peak_within) in [(false, (2.0, 5.7, 1.0)), (true, (1.0, 5.8, 1.0))] {
        let calib = calibrated.then_some(&calib);
        let loud = score_corpus_copy(&c.join("wav"), calib);
        let q = score_corpus_copy(&quiet, calib);
        let what = format!("20 dB down, calibrated {calibrated}");
        assert_near(&what, &loud, &q, 1.0, 1.0, 1.0);
        let p = score_corpus_copy(&peak, calib);
        let (vowel, closure, closed) = peak_within;
        let what = format!("peak at −40 dBFS, calibrated {calibrated}");
        assert_near(&what, &loud, &p, vowel, closure, closed);
    }
    let _ = std::fs::remove_dir_all(&quiet);
    let _ = std::fs::remove_dir_all(&peak);
}

/// The pauses replaced by digital silence (exact zeros, as a noise gate or an editor leaves
/// them) give nearly the same track: vowels within 1.5 points and open mouths within one
/// (README: 1.3 and 0.5: the zeros still move the cepstral mean), closures within 2.5 (0.6). Before the loop had a
/// long pause inside the utterance, `silE` swallowed the speech after the first such pause
/// (84.8 % right vowels).
#[test]
fn pauses_of_digital_silence_give_the_same_track() {
    let c = corpus();
    let zeroed = corpus_copy("zeroed", |stem, a| {
        let mut x = a.samples.clone();
        let rate = f64::from(a.sample_rate);
        for (start, end, phone) in read_lab(&c.join(format!("truth/{stem}.lab"))) {
            if matches!(phone.as_str(), "sp" | "silB" | "silE") {
                let (i, j) = (
                    (start * rate) as usize,
                    ((end * rate) as usize).min(x.len()),
                );
                x[i.min(j)..j].fill(0.0);
            }
        }
        (x, a.sample_rate)
    });
    let loud = score_corpus_copy(&c.join("wav"), None);
    let z = score_corpus_copy(&zeroed, None);
    assert_near("pauses zeroed", &loud, &z, 1.5, 2.5, 1.0);
    let _ = std::fs::remove_dir_all(&zeroed);
}

/// `audio` as heard in a room: convolved with a tail of Gaussian noise decaying with time
/// constant `tau` s, `drr_db` under the direct sound in energy, over 8 `tau` (as
/// `scripts/degrade.py --reverb-ms --drr` makes it), then scaled back to the input's peak. The
/// noise is seeded by `seed`, so every run hears the same room.
fn in_a_room(audio: &Audio, tau: f64, drr_db: f64, seed: u64) -> Vec<f32> {
    use realfft::RealFftPlanner;
    let rate = f64::from(audio.sample_rate);
    let len = (8.0 * tau * rate) as usize;
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut uniform = || {
        // xorshift64*: plenty for a room's noise.
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut tail: Vec<f64> = (0..len)
        .map(|i| {
            // Box–Muller.
            let (u, v) = (uniform().max(1e-300), uniform());
            let g = (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos();
            g * (-(i as f64) / rate / tau).exp()
        })
        .collect();
    tail[0] = 0.0;
    let energy: f64 = tail.iter().map(|t| t * t).sum();
    let k = (10f64.powf(-drr_db / 10.0) / energy.max(1e-30)).sqrt();
    tail.iter_mut().for_each(|t| *t *= k);
    tail[0] = 1.0;
    let n = (audio.samples.len() + len).next_power_of_two();
    let mut planner = RealFftPlanner::<f64>::new();
    let (fwd, inv) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
    let spectrum = |x: &mut Vec<f64>| {
        x.resize(n, 0.0);
        let mut s = fwd.make_output_vec();
        fwd.process(x, &mut s).expect("fft");
        s
    };
    let mut x: Vec<f64> = audio.samples.iter().map(|&s| f64::from(s)).collect();
    let a = spectrum(&mut x);
    let b = spectrum(&mut tail);
    let mut y: Vec<_> = a.iter().zip(&b).map(|(a, b)| a * b).collect();
    let mut out = inv.make_output_vec();
    inv.process(&mut y, &mut out).expect("inverse fft");
    out.truncate(audio.samples.len());
    let peak_in = audio.samples.iter().fold(0f32, |m, s| m.max(s.abs()));
    let peak_out = out.iter().fold(0f64, |m, s| m.max(s.abs()));
    let g = f64::from(peak_in) / peak_out.max(1e-12);
    out.iter().map(|s| (s * g) as f32).collect()
}

/// The corpus heard in a furnished room (a tail of 50 ms time constant, RT60 about 0.35 s,
/// 10 dB under the direct sound: a close microphone): the closures fall from 92 % to about
/// 70 %, because the tail of each vowel fills the closure after it. `dereverb` takes the
/// tail out first and brings back at least 3 points of them (README: 70.8 → 76.0 %; the
/// right vowels stay within a point: 89.6 → 90.1 %).
#[test]
fn dereverberation_brings_back_the_closures_in_a_room() {
    let room = corpus_copy("room", |stem, a| {
        let seed = stem
            .bytes()
            .fold(7u64, |h, b| h.wrapping_mul(31) ^ u64::from(b));
        (in_a_room(a, 0.05, 10.0, seed), a.sample_rate)
    });
    let plain = score_corpus_copy(&room, None);
    let dry = score_corpus_copy_with(
        &room,
        None,
        &AnalyzeOptions {
            dereverb: true,
            ..opts100()
        },
    );
    println!(
        "in a room: {}\n  dereverberated: {}",
        plain.show(),
        dry.show()
    );
    assert!(
        plain.closure() < 85.0,
        "the room takes closures: {}",
        plain.show()
    );
    assert!(
        dry.closure() >= plain.closure() + 3.0,
        "{}\n{}",
        plain.show(),
        dry.show()
    );
    assert!(
        dry.vowel() >= plain.vowel() - 1.0,
        "{}\n{}",
        plain.show(),
        dry.show()
    );
    assert!(
        dry.false_closed() <= plain.false_closed() + 1.0,
        "{}",
        dry.show()
    );
    let _ = std::fs::remove_dir_all(&room);
}
