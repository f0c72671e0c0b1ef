//! Odd audio through the acoustic-model paths (phone loop and alignment): silence, DC offset,
//! clipping, 8 and 96 kHz, stereo, a transcript much longer or shorter than the audio. Each gives
//! a track or a clear error, never a panic.

use kuchipaku_analysis::Error;
use kuchipaku_analysis::pipeline::{AnalyzeOptions, TranscriptText, analyze};
use std::path::{Path, PathBuf};

fn corpus_wav(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../tests/corpus/wav/{name}.wav"))
}

struct Dir(PathBuf);
impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn temp(tag: &str) -> Dir {
    let d = std::env::temp_dir().join(format!("kuchipaku-am-bad-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    Dir(d)
}

/// Writes `channels` interleaved channels of 16-bit audio.
fn write(path: &Path, rate: u32, channels: u16, samples: &[f32]) {
    let spec = hound::WavSpec {
        channels,
        sample_rate: rate,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(path, spec).expect("wav");
    for s in samples {
        w.write_sample((s.clamp(-1.0, 1.0) * 32767.0).round() as i16)
            .expect("sample");
    }
    w.finalize().expect("wav");
}

fn speech() -> (Vec<f32>, u32) {
    let a = kuchipaku_analysis::audio::read_audio(&corpus_wav("spk1_s01")).expect("audio");
    (a.samples, a.sample_rate)
}

fn opts() -> AnalyzeOptions {
    AnalyzeOptions {
        fps: 30.0,
        ..AnalyzeOptions::default()
    }
}

fn open_frames(track: &kuchipaku_analysis::Track) -> usize {
    track
        .weights
        .iter()
        .filter(|w| w[..5].iter().copied().fold(0.0, f32::max) >= 0.25)
        .count()
}

#[test]
fn silence_gives_a_closed_mouth() {
    let d = temp("silence");
    let p = d.0.join("zero.wav");
    write(&p, 16_000, 1, &vec![0.0; 32_000]);
    let t = analyze(&p, &opts()).expect("silence is no error");
    assert_eq!(t.len(), 60);
    assert_eq!(open_frames(&t), 0);
    let n = d.0.join("noise.wav");
    let mut x = 1u32;
    let quiet: Vec<f32> = (0..32_000)
        .map(|_| {
            x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            ((x >> 8) as f32 / (1u32 << 24) as f32 - 0.5) * 1e-3
        })
        .collect();
    write(&n, 16_000, 1, &quiet);
    assert!(analyze(&n, &opts()).is_ok());
}

#[test]
fn rates_channels_offsets_and_clipping_still_speak() {
    let (s, rate) = speech();
    let d = temp("variants");
    let reference = analyze(&corpus_wav("spk1_s01"), &opts()).expect("reference");
    let base = open_frames(&reference);
    assert!(base > 20);
    let resample = |to: u32| -> Vec<f32> {
        kuchipaku_analysis::audio::resample(&s, rate, to).expect("resample")
    };
    let stereo: Vec<f32> = s.iter().flat_map(|v| [*v, 0.5 * v]).collect();
    let dc: Vec<f32> = s.iter().map(|v| 0.3 + 0.6 * v).collect();
    let clipped: Vec<f32> = s.iter().map(|v| (v * 8.0).clamp(-1.0, 1.0)).collect();
    let cases: Vec<(&str, u32, u16, Vec<f32>)> = vec![
        ("8k", 8_000, 1, resample(8_000)),
        ("96k", 96_000, 1, resample(96_000)),
        ("stereo", rate, 2, stereo),
        ("dc", rate, 1, dc),
        ("clipped", rate, 1, clipped),
    ];
    for (name, r, ch, x) in cases {
        let p = d.0.join(format!("{name}.wav"));
        write(&p, r, ch, &x);
        let t = analyze(&p, &opts()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(t.len(), reference.len(), "{name}");
        let open = open_frames(&t);
        // The mouth moves with the speech, not wildly more or less than on the clean file.
        assert!(
            open * 10 >= base * 6 && open * 10 <= base * 14,
            "{name}: {open} open frames, clean {base}"
        );
    }
}

#[test]
fn a_transcript_that_does_not_fit_is_an_error_or_a_warning() {
    let wav = corpus_wav("spk1_s01");
    let with = |text: &str| AnalyzeOptions {
        transcript: Some(TranscriptText {
            text: text.into(),
            source: "--text".into(),
        }),
        ..opts()
    };
    // Far too long for 4 s of audio.
    let long = "あいうえおかきくけこさしすせそ".repeat(12);
    match analyze(&wav, &with(&long)) {
        Err(Error::Mismatch { message, .. }) => assert!(message.contains("too long"), "{message}"),
        other => panic!("expected a mismatch, got {other:?}"),
    }
    // Kanji and an empty text: errors naming the problem.
    let e = analyze(&wav, &with("ママが猫")).expect_err("kanji");
    assert!(e.to_string().contains('猫'), "{e}");
    assert!(analyze(&wav, &with("   ")).is_err());
    // Much shorter than the audio: it aligns (what there is of it) and the rest is silence.
    let t = analyze(&wav, &with("まま")).expect("a short text still aligns");
    assert_eq!(t.len(), analyze(&wav, &opts()).expect("reference").len());
}

#[test]
fn the_detailed_analysis_returns_the_aligned_phones_and_the_misfit_report() {
    use kuchipaku_analysis::am::kana;
    use kuchipaku_analysis::pipeline::analyze_detailed;
    let wav = corpus_wav("spk1_s01");
    let text = std::fs::read_to_string(wav.with_extension("txt")).expect("transcript");
    let with = |text: &str| AnalyzeOptions {
        transcript: Some(TranscriptText {
            text: text.into(),
            source: "--text".into(),
        }),
        ..opts()
    };
    let spoken = |a: &kuchipaku_analysis::pipeline::Analysis| -> Vec<String> {
        let al = a.phones.as_ref().expect("phones");
        al.segments
            .iter()
            .map(|s| s.phone.clone())
            .filter(|p| !p.starts_with("sil") && p != "sp")
            .collect()
    };
    let right = analyze_detailed(&wav, &with(&text)).expect("aligns");
    let expected = kana::parse(&text, "--text").expect("kana");
    assert_eq!(spoken(&right), expected.phones());
    assert_eq!(right.track, analyze(&wav, &with(&text)).expect("same run"));
    assert!(
        !right.warnings.iter().any(|w| w.contains("does not fit")),
        "{:?}",
        right.warnings
    );
    // Another sentence of about the same length: aligned anyway, with the phones that do not
    // fit named, with their times.
    let other =
        std::fs::read_to_string(corpus_wav("spk0_s02").with_extension("txt")).expect("transcript");
    let wrong = analyze_detailed(&wav, &with(&other)).expect("still aligns");
    assert_eq!(
        spoken(&wrong),
        kana::parse(&other, "--text").expect("kana").phones()
    );
    let misfit: Vec<&String> = wrong
        .warnings
        .iter()
        .filter(|w| w.contains("does not fit the audio ("))
        .collect();
    assert!(!misfit.is_empty(), "{:?}", wrong.warnings);
    assert!(
        misfit
            .iter()
            .all(|w| w.contains("phone `") && w.contains(" s "))
    );
    // The phone loop's phones come back too.
    let looped = analyze_detailed(&wav, &opts()).expect("phone loop");
    assert!(!spoken(&looped).is_empty());
}
