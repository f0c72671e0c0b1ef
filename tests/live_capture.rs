//! The capture code on a real ALSA stream without a sound card: ALSA's `file` plugin in front
//! of its `null` device reads what it "captures" from a raw file (`infile`), so `kuchipaku live
//! --device` runs every line a microphone runs — opening, the rate and channel request, blocking
//! reads, the downmix and the resampler — and must give the offline track of the same samples.
//! Skipped, with a note, where libasound is not installed (CI installs it).

use kuchipaku::analysis::Track;
use kuchipaku::analysis::audio::{read_audio, resample};
use kuchipaku::live::FrameLine;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kuchipaku"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// An ALSA configuration defining `pcm.kuchipaku_test`, which captures `infile`'s raw samples.
fn alsa_config(dir: &Path, infile: &Path) -> PathBuf {
    let conf = dir.join("asound.conf");
    std::fs::write(
        &conf,
        format!(
            "pcm.kuchipaku_test {{\n  type file\n  slave.pcm {{ type null }}\n  file \"/dev/null\"\n  \
             infile \"{}\"\n  format \"raw\"\n}}\n",
            infile.display()
        ),
    )
    .expect("write the ALSA configuration");
    conf
}

/// `None` (with a note) where libasound cannot be loaded.
fn live_from_device(conf: &Path, args: &[&str]) -> Option<Output> {
    let o = bin()
        .env("ALSA_CONFIG_PATH", conf)
        .args(["live", "--device", "kuchipaku_test"])
        .args(args)
        .output()
        .expect("the kuchipaku binary runs");
    if stderr(&o).contains("libasound.so.2 could not be loaded") {
        let why = format!(
            "skipped: {} (install libasound2 to run this test)",
            stderr(&o).trim()
        );
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "{why}, and CI must run it"
        );
        eprintln!("{why}");
        return None;
    }
    Some(o)
}

#[test]
fn stereo_at_44_1_khz_from_a_capture_device_gives_the_offline_track() {
    let dir = tempfile::tempdir().expect("tempdir");
    let speech =
        read_audio(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/sample/spk1_s01.wav"))
            .expect("the bundled sample");
    let rate = 44_100;
    let mut x = resample(&speech.samples, speech.sample_rate, rate).expect("resampled");
    x.resize(rate as usize * 3, 0.0);
    // Left the speech, right the same 6 dB down: the downmix is their mean.
    let q = |v: f32| (v * 32767.0).round().clamp(-32768.0, 32767.0) as i16;
    let frames: Vec<[i16; 2]> = x.iter().map(|&v| [q(v), q(0.5 * v)]).collect();
    let raw = dir.path().join("in.raw");
    std::fs::write(
        &raw,
        frames
            .iter()
            .flat_map(|f| f.iter().flat_map(|s| s.to_le_bytes()))
            .collect::<Vec<u8>>(),
    )
    .expect("write the raw input");
    // The same samples as a mono float WAV, for the offline analysis.
    let wav = dir.path().join("mono.wav");
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: rate,
        bits_per_sample: 32,
        sample_format: hound::SampleFormat::Float,
    };
    let mut w = hound::WavWriter::create(&wav, spec).expect("wav");
    for f in &frames {
        w.write_sample((f32::from(f[0]) / 32768.0 + f32::from(f[1]) / 32768.0) / 2.0)
            .expect("sample");
    }
    w.finalize().expect("wav written");

    let conf = alsa_config(dir.path(), &raw);
    let Some(o) = live_from_device(
        &conf,
        &[
            "--rate",
            "44100",
            "--channels",
            "2",
            "--seconds",
            "3",
            "--fps",
            "60",
            "-v",
        ],
    ) else {
        return;
    };
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("44100 Hz, 2 channel(s)"),
        "the device granted what was asked: {}",
        stderr(&o)
    );
    let live: Vec<FrameLine> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();

    let out = dir.path().join("offline.json");
    let a = bin()
        .arg("analyze")
        .arg(&wav)
        .args([
            "--no-phone-loop",
            "--lead-ms",
            "0",
            "--keep-level",
            "--fps",
            "60",
            "-o",
        ])
        .arg(&out)
        .output()
        .expect("analyze runs");
    assert!(a.status.success(), "{}", stderr(&a));
    let track = Track::from_json(&std::fs::read_to_string(&out).expect("track")).expect("track");
    assert_eq!(live.len(), track.len(), "frames");
    assert_eq!(live.len(), 180);
    for (n, (l, w)) in live.iter().zip(&track.weights).enumerate() {
        for (a, b) in l.weights().iter().zip(w) {
            assert!((a - b).abs() <= 1e-6, "frame {n}: {a} vs {b}");
        }
    }
    let open = live
        .iter()
        .filter(|l| l.weights()[..5].iter().any(|&w| w > 0.5))
        .count();
    assert!(open > 30, "the speech opens the mouth ({open} frames)");
}

/// A device whose hardware runs at 44.1 kHz only: ALSA's plug layer in front of it, with no
/// rate converter to offer any other rate.
fn only_44_1_khz(dir: &Path, infile: &Path) -> PathBuf {
    let conf = dir.join("asound44.conf");
    std::fs::write(
        &conf,
        format!(
            "pcm.kuchipaku_test {{\n  type plug\n  slave {{\n    pcm {{ type file slave.pcm {{ type null }} \
             file \"/dev/null\" infile \"{}\" format \"raw\" }}\n    rate 44100\n  }}\n  \
             rate_converter \"kuchipaku_no_converter\"\n}}\n",
            infile.display()
        ),
    )
    .expect("write the ALSA configuration");
    conf
}

#[test]
fn a_rate_the_device_refuses_is_a_clear_error_and_without_one_its_own_is_taken() {
    let dir = tempfile::tempdir().expect("tempdir");
    let raw = dir.path().join("in.raw");
    std::fs::write(&raw, [0u8; 64]).expect("write");
    let conf = only_44_1_khz(dir.path(), &raw);
    let Some(o) = live_from_device(&conf, &["--rate", "16000", "--seconds", "0.1"]) else {
        return;
    };
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(
        err.contains("ALSA device \"kuchipaku_test\" refused 16-bit mono at 16000 Hz"),
        "{err}"
    );
    let o = live_from_device(&conf, &["--seconds", "0.1", "-v"]).expect("loaded before");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("44100 Hz, 1 channel"), "{}", stderr(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).lines().count(),
        10,
        "0.1 s at 100 fps"
    );
}
