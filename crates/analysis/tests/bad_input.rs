//! Bad input: clear errors or sensible results, never a panic, never NaN weights.

use kuchipaku_analysis::acoustic::{AcousticOptions, analyze_acoustic};
use kuchipaku_analysis::audio::{Audio, decode_bytes, read_audio};
use kuchipaku_analysis::formant::{FormantOptions, analyze_formants};
use proptest::prelude::*;
use std::path::Path;

fn wav_bytes(spec: hound::WavSpec, samples: &[f32]) -> Vec<u8> {
    let mut cur = std::io::Cursor::new(Vec::new());
    {
        let mut w = hound::WavWriter::new(&mut cur, spec).expect("writer");
        for s in samples {
            match (spec.sample_format, spec.bits_per_sample) {
                (hound::SampleFormat::Float, _) => w.write_sample(*s).expect("f32"),
                (_, bits) => {
                    let max = ((1i64 << (bits - 1)) - 1) as f32;
                    w.write_sample((s.clamp(-1.0, 1.0) * max) as i32)
                        .expect("int")
                }
            }
        }
        w.finalize().expect("finalize");
    }
    cur.into_inner()
}

fn spec(bits: u16, float: bool, rate: u32, channels: u16) -> hound::WavSpec {
    hound::WavSpec {
        channels,
        sample_rate: rate,
        bits_per_sample: bits,
        sample_format: if float {
            hound::SampleFormat::Float
        } else {
            hound::SampleFormat::Int
        },
    }
}

fn check_track(audio: &Audio) {
    for fps in [24.0, 60.0, 100.0] {
        let t = analyze_acoustic(
            audio,
            &AcousticOptions {
                fps,
                ..Default::default()
            },
        )
        .expect("analyze");
        assert_eq!(
            t.len(),
            (audio.duration_s() * fps - 1e-9).ceil().max(0.0) as usize
        );
        assert!(
            t.weights
                .iter()
                .flatten()
                .all(|w| w.is_finite() && (0.0..=1.0).contains(w))
        );
        assert!(t.loudness_db.iter().all(|l| l.is_finite()));
    }
    let f = analyze_formants(audio, &FormantOptions::default()).expect("formants");
    assert!(
        f.iter()
            .all(|f| f.f.iter().chain(&f.b).flatten().all(|v| v.is_finite()))
    );
}

fn tone(rate: u32, secs: f64) -> Vec<f32> {
    let n = (rate as f64 * secs) as usize;
    (0..n)
        .map(|i| 0.3 * (2.0 * std::f32::consts::PI * 220.0 * i as f32 / rate as f32).sin())
        .collect()
}

#[test]
fn all_bit_depths_and_channels_decode() {
    let x = tone(16000, 0.1);
    for (bits, float) in [
        (8, false),
        (16, false),
        (24, false),
        (32, false),
        (32, true),
    ] {
        let bytes = wav_bytes(spec(bits, float, 16000, 1), &x);
        let a = decode_bytes(&bytes, Path::new("t.wav")).expect("decode");
        assert_eq!(a.samples.len(), x.len());
        let tol = if bits == 8 { 0.02 } else { 1e-3 };
        assert!(
            a.samples.iter().zip(&x).all(|(g, w)| (g - w).abs() < tol),
            "{bits}-bit"
        );
    }
    // Stereo with opposite channels downmixes to silence.
    let inter: Vec<f32> = x.iter().flat_map(|v| [*v, -*v]).collect();
    let a = decode_bytes(
        &wav_bytes(spec(16, false, 16000, 2), &inter),
        Path::new("s.wav"),
    )
    .expect("stereo");
    assert_eq!(a.samples.len(), x.len());
    assert!(a.samples.iter().all(|v| v.abs() < 1e-3));
}

#[test]
fn silence_zeros_dc_clipping_and_tiny_files() {
    check_track(&Audio::new(vec![0.0; 16000], 16000).expect("zeros"));
    check_track(&Audio::new(vec![1e-7; 16000], 16000).expect("near silence"));
    check_track(&Audio::new(vec![0.5; 16000], 16000).expect("dc"));
    let dc_tone: Vec<f32> = tone(16000, 1.0).iter().map(|v| v + 0.4).collect();
    check_track(&Audio::new(dc_tone, 16000).expect("dc+tone"));
    let clipped: Vec<f32> = tone(16000, 1.0)
        .iter()
        .map(|v| (v * 10.0).clamp(-1.0, 1.0))
        .collect();
    check_track(&Audio::new(clipped, 16000).expect("clipped"));
    check_track(&Audio::new(vec![0.3], 16000).expect("one sample"));
    check_track(&Audio::new(tone(8000, 1.0), 8000).expect("8k"));
    check_track(&Audio::new(tone(192000, 0.5), 192000).expect("192k"));
    check_track(&Audio::new(tone(44100, 0.5), 44100).expect("44.1k"));
}

#[test]
fn unusable_files_are_named_errors() {
    let dir = tempfile::tempdir().expect("tmp");
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).expect("write");
        p
    };
    let cases = [
        ("empty.wav", Vec::new(), "empty"),
        (
            "text.wav",
            b"this is not audio at all, just text".to_vec(),
            "",
        ),
        (
            "nosamples.wav",
            wav_bytes(spec(16, false, 16000, 1), &[]),
            "no audio",
        ),
        (
            "rate.wav",
            wav_bytes(spec(16, false, 100, 1), &[0.1; 10]),
            "sample rate",
        ),
        (
            "nan.wav",
            wav_bytes(spec(32, true, 16000, 1), &[0.1, f32::NAN, 0.2]),
            "finite",
        ),
        (
            "inf.wav",
            wav_bytes(spec(32, true, 16000, 1), &[0.1, f32::INFINITY]),
            "finite",
        ),
        (
            "huge.wav",
            wav_bytes(spec(32, true, 16000, 1), &[0.1, 1e30, 0.2]),
            "full scale",
        ),
    ];
    for (name, bytes, needle) in cases {
        let p = write(name, &bytes);
        let e = read_audio(&p).expect_err(name).to_string();
        assert!(e.contains(name) && e.contains(needle), "{name}: {e}");
    }
    let mut trunc = wav_bytes(spec(16, false, 16000, 1), &tone(16000, 0.1));
    trunc.truncate(trunc.len() - 101);
    let e = read_audio(&write("trunc.wav", &trunc))
        .expect_err("truncated")
        .to_string();
    assert!(e.contains("trunc.wav"), "{e}");
    let e = read_audio(&dir.path().join("missing.wav"))
        .expect_err("missing")
        .to_string();
    assert!(e.contains("missing.wav"), "{e}");
    assert!(Audio::new(vec![f32::NAN], 16000).is_err());
    assert!(Audio::new(vec![0.5, -2.5e38], 16000).is_err());
    // Unclipped synthesis a little over full scale is audio.
    assert!(Audio::new(vec![0.5, -2.2, 2.9], 16000).is_ok());
    assert!(
        analyze_acoustic(
            &Audio::new(vec![0.0; 10], 16000).expect("a"),
            &AcousticOptions {
                fps: 0.0,
                ..Default::default()
            }
        )
        .is_err()
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let _ = decode_bytes(&bytes, Path::new("random.bin"));
        let _ = decode_bytes(&bytes, Path::new("random.wav"));
    }

    #[test]
    fn random_wav_headers_never_panic(
        channels in 0u16..9,
        rate in prop_oneof![Just(0u32), Just(1), Just(8000), Just(16000), Just(48000), any::<u32>()],
        bits in prop_oneof![Just(8u16), Just(16), Just(24), Just(32), Just(64), any::<u16>()],
        format in prop_oneof![Just(1u16), Just(3), Just(0xFFFE), any::<u16>()],
        data_len in any::<u32>(),
        body in proptest::collection::vec(any::<u8>(), 0..512),
    ) {
        let mut b = Vec::new();
        b.extend_from_slice(b"RIFF");
        b.extend_from_slice(&(36 + body.len() as u32).to_le_bytes());
        b.extend_from_slice(b"WAVEfmt ");
        b.extend_from_slice(&16u32.to_le_bytes());
        b.extend_from_slice(&format.to_le_bytes());
        b.extend_from_slice(&channels.to_le_bytes());
        b.extend_from_slice(&rate.to_le_bytes());
        let block = u32::from(channels) * u32::from(bits) / 8;
        b.extend_from_slice(&rate.wrapping_mul(block).to_le_bytes());
        b.extend_from_slice(&(block as u16).to_le_bytes());
        b.extend_from_slice(&bits.to_le_bytes());
        b.extend_from_slice(b"data");
        b.extend_from_slice(&data_len.to_le_bytes());
        b.extend_from_slice(&body);
        if let Ok(a) = decode_bytes(&b, Path::new("header.wav")) {
            prop_assert!(a.samples.iter().all(|s| s.is_finite()));
        }
    }
}

/// Found by `cargo fuzz run audio`: a FLAC picture block claiming 4 GiB made symphonia allocate it.
#[test]
fn flac_with_huge_picture_claim_is_an_error() {
    let bytes = include_bytes!("data/fuzz_flac_picture_oom.bin");
    assert!(decode_bytes(bytes, Path::new("fuzz.flac")).is_err());
}

/// Found by the fuzzer too: the same FLAC picture claim behind a RIFF-looking prefix (symphonia's
/// probe finds a `fLaC` marker anywhere).
#[test]
fn flac_marker_inside_other_bytes_is_an_error() {
    let bytes = include_bytes!("data/fuzz_flac_marker_oom.bin");
    assert!(decode_bytes(bytes, Path::new("fuzz.wav")).is_err());
    assert!(decode_bytes(bytes, Path::new("fuzz.bin")).is_err());
    // A RIFF header with a sample rate of 0 behind a prefix: symphonia's WAV reader panics on it.
    let bytes = include_bytes!("data/fuzz_riff_marker_panic.bin");
    assert!(decode_bytes(bytes, Path::new("fuzz.wav")).is_err());
}

/// A float WAV at an odd rate whose samples reach 2.6e38: the FFT resampler overflowed and
/// rubato panicked on it (found by the fuzzer). Such values are refused when read.
#[test]
fn float_wav_with_absurd_values_is_an_error() {
    let bytes = include_bytes!("data/fuzz_float_huge_values.bin");
    let e = decode_bytes(bytes, Path::new("fuzz.wav"))
        .expect_err("huge")
        .to_string();
    assert!(e.contains("fuzz.wav") && e.contains("full scale"), "{e}");
}

/// 64-bit float WAV (hound cannot read it; symphonia does).
#[test]
fn float64_wav_decodes() {
    let x: Vec<f64> = (0..800).map(|i| 0.25 * (i as f64 * 0.1).sin()).collect();
    let data: Vec<u8> = x.iter().flat_map(|v| v.to_le_bytes()).collect();
    let mut b = Vec::new();
    b.extend_from_slice(b"RIFF");
    b.extend_from_slice(&(36 + data.len() as u32).to_le_bytes());
    b.extend_from_slice(b"WAVEfmt ");
    b.extend_from_slice(&16u32.to_le_bytes());
    b.extend_from_slice(&3u16.to_le_bytes()); // IEEE float
    b.extend_from_slice(&1u16.to_le_bytes());
    b.extend_from_slice(&16000u32.to_le_bytes());
    b.extend_from_slice(&(16000u32 * 8).to_le_bytes());
    b.extend_from_slice(&8u16.to_le_bytes());
    b.extend_from_slice(&64u16.to_le_bytes());
    b.extend_from_slice(b"data");
    b.extend_from_slice(&(data.len() as u32).to_le_bytes());
    b.extend_from_slice(&data);
    let a = decode_bytes(&b, Path::new("f64.wav")).expect("f64 wav");
    assert_eq!(a.samples.len(), x.len());
    assert!(
        a.samples
            .iter()
            .zip(&x)
            .all(|(g, w)| (f64::from(*g) - w).abs() < 1e-6)
    );
}
