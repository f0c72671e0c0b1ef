//! `analyze_formants_file` (the file read twice, block by block, forgotten behind the frames)
//! gives the frames of `read_audio` + `analyze_formants`, bit for bit, at every rate, depth and
//! channel count, with every option that changes how the signal is read.

use kuchipaku_analysis::audio::read_audio;
use kuchipaku_analysis::formant::{
    FormantFrame, FormantOptions, LpcMethod, analyze_formants, analyze_formants_file,
};
use std::path::{Path, PathBuf};

/// The bundled sample four times over (about 12 s: long enough that the reader forgets most
/// of it), then a burst louder than anything before it, so the silence gate's reference level
/// is only known at the very end.
fn speech() -> Vec<f64> {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample/spk1_s01.wav");
    let one = read_audio(&sample).expect("the bundled sample");
    let mut x: Vec<f64> = Vec::new();
    for _ in 0..4 {
        x.extend(one.samples.iter().map(|v| f64::from(*v) * 0.3));
    }
    x.extend((0..1600).map(|i| 0.9 * (i as f64 * 0.35).sin()));
    x
}

/// `x` (at 16 kHz) at `rate` by linear interpolation: any rate will do for the comparison.
fn at_rate(x: &[f64], rate: u32) -> Vec<f64> {
    let n = (x.len() as f64 * f64::from(rate) / 16_000.0) as usize;
    (0..n)
        .map(|k| {
            let t = k as f64 * 16_000.0 / f64::from(rate);
            let (i, f) = (t as usize, t.fract());
            let b = x.get(i + 1).copied().unwrap_or(0.0);
            x[i] * (1.0 - f) + b * f
        })
        .collect()
}

enum Format {
    Int(u16),
    Float,
}

fn write(dir: &Path, name: &str, x: &[f64], rate: u32, channels: u16, format: Format) -> PathBuf {
    let path = dir.join(name);
    let (bits, sample_format) = match format {
        Format::Int(b) => (b, hound::SampleFormat::Int),
        Format::Float => (32, hound::SampleFormat::Float),
    };
    let spec = hound::WavSpec {
        channels,
        sample_rate: rate,
        bits_per_sample: bits,
        sample_format,
    };
    let mut w = hound::WavWriter::create(&path, spec).expect("create");
    for v in x {
        for c in 0..channels {
            // The second channel quieter, so the downmix is not a copy.
            let v = if c == 0 { *v } else { 0.5 * v };
            match sample_format {
                hound::SampleFormat::Int => {
                    let full = f64::from((1i32 << (bits - 1)) - 1);
                    w.write_sample((v * full).round() as i32).expect("write")
                }
                hound::SampleFormat::Float => w.write_sample(v as f32).expect("write"),
            }
        }
    }
    w.finalize().expect("finalize");
    path
}

fn same(a: &[FormantFrame], b: &[FormantFrame], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: frame counts");
    let bits = |f: &FormantFrame| {
        let cell = |v: Option<f32>| v.map(f32::to_bits);
        (
            f.time.to_bits(),
            f.f.map(cell),
            f.b.map(cell),
            f.loudness_db.to_bits(),
        )
    };
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(bits(x), bits(y), "{what}: frame {i}: {x:?} vs {y:?}");
    }
}

#[test]
fn block_by_block_gives_the_frames_of_the_whole_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let x = speech();
    let files = [
        write(dir.path(), "16k.wav", &x, 16_000, 1, Format::Int(16)),
        // Downmixed, and resampled by the polyphase filter.
        write(
            dir.path(),
            "44k1.wav",
            &at_rate(&x, 44_100),
            44_100,
            2,
            Format::Int(16),
        ),
        write(
            dir.path(),
            "48k.wav",
            &at_rate(&x, 48_000),
            48_000,
            1,
            Format::Float,
        ),
        write(
            dir.path(),
            "8k.wav",
            &at_rate(&x, 8_000),
            8_000,
            1,
            Format::Int(24),
        ),
        // Already at the analysis rate (twice the 5 kHz ceiling): read as it is.
        write(
            dir.path(),
            "10k.wav",
            &at_rate(&x, 10_000),
            10_000,
            1,
            Format::Int(16),
        ),
        // Too far above it for the polyphase filter: read whole and resampled at once.
        write(
            dir.path(),
            "192k.wav",
            &at_rate(&x, 192_000),
            192_000,
            1,
            Format::Int(16),
        ),
        write(
            dir.path(),
            "short.wav",
            &x[..700],
            16_000,
            1,
            Format::Int(16),
        ),
    ];
    let options = [
        ("default", FormantOptions::default()),
        (
            "auto ceiling",
            FormantOptions {
                auto_ceiling: true,
                ..Default::default()
            },
        ),
        (
            "Burg, 5 ms",
            FormantOptions {
                method: LpcMethod::Burg,
                step_s: 0.005,
                ..Default::default()
            },
        ),
        (
            "FFT resampler, 33 ms",
            FormantOptions {
                fast_resample: false,
                step_s: 0.0333,
                ..Default::default()
            },
        ),
    ];
    for path in &files {
        let whole = read_audio(path).expect("read");
        for (name, opts) in &options {
            let want = analyze_formants(&whole, opts).expect("whole");
            let got = analyze_formants_file(path, opts).expect("blocks");
            let what = format!("{} with {name}", path.display());
            same(&got, &want, &what);
            assert!(
                path.ends_with("short.wav") || want.iter().any(|f| f.f[0].is_some()),
                "{what}: no formants at all"
            );
        }
    }
}

#[test]
fn bad_files_are_errors_that_name_them() {
    let dir = tempfile::tempdir().expect("tempdir");
    let empty = write(dir.path(), "empty.wav", &[], 16_000, 1, Format::Int(16));
    let missing = dir.path().join("missing.wav");
    let text = dir.path().join("notes.wav");
    std::fs::write(&text, "not audio").expect("write");
    let nan = write(
        dir.path(),
        "nan.wav",
        &[0.1, f64::NAN, 0.2],
        16_000,
        1,
        Format::Float,
    );
    for path in [&empty, &missing, &text, &nan] {
        let err = analyze_formants_file(path, &FormantOptions::default())
            .expect_err("an error")
            .to_string();
        let name = path.file_name().and_then(|n| n.to_str()).expect("name");
        assert!(err.contains(name), "{err}");
    }
    let bad = FormantOptions {
        step_s: 0.0,
        ..Default::default()
    };
    let ok = write(
        dir.path(),
        "ok.wav",
        &speech()[..4000],
        16_000,
        1,
        Format::Int(16),
    );
    assert!(analyze_formants_file(&ok, &bad).is_err());
}
