//! End-to-end tests of the `kuchipaku` binary on the bundled sample: the stable flags, real
//! output, and clean failures on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kuchipaku"))
}

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

fn sample(name: &str) -> PathBuf {
    assets().join("sample").join(name)
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("the kuchipaku binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts a clean failure: exit code 2, one line naming `file`, no panic.
fn assert_clean_failure(o: &Output, file: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit code, stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert!(err.contains(file), "message names {file}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
}

/// `start end phone` rows of a `.lab` file.
fn read_lab(path: &Path) -> Vec<(f64, f64, String)> {
    std::fs::read_to_string(path)
        .expect("lab file")
        .lines()
        .filter_map(|l| {
            let mut it = l.split_whitespace();
            Some((
                it.next()?.parse().ok()?,
                it.next()?.parse().ok()?,
                it.next()?.to_owned(),
            ))
        })
        .collect()
}

/// A CSV of `analyze`: header and rows of numbers.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("csv output");
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().expect("number")).collect())
        .collect();
    (header, rows)
}

#[test]
fn help_lists_every_subcommand_with_examples() {
    let o = run(bin().arg("--help"));
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    for sub in [
        "analyze",
        "calibrate",
        "formants",
        "render",
        "export",
        "viewer",
        "phones",
        "julius-prep",
        "live",
    ] {
        assert!(help.contains(sub), "--help lists {sub}");
        let o = run(bin().args([sub, "--help"]));
        assert!(o.status.success(), "{sub} --help");
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains("Example"), "{sub} --help has an example");
    }
}

#[test]
fn viewer_live_flags_are_documented_and_exclusive() {
    let o = run(bin().args(["viewer", "--help"]));
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    for flag in ["--live ", "--live-input <FILE>", "--exit-after"] {
        assert!(help.contains(flag), "viewer --help lists {flag}: {help}");
    }
    let o = run(bin()
        .args(["viewer", "--live", "--live-input"])
        .arg(sample("spk1_s01.wav")));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "usage error: {err}");
    assert!(err.contains("cannot be used with"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn analyze_csv_follows_the_frame_rate_and_the_vowels() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.csv");
    let o = run(bin()
        .arg("analyze")
        .arg(sample("spk1_s01.wav"))
        .args(["--fps", "100", "--alignment"])
        .arg(sample("spk1_s01.truth.lab"))
        .arg("-o")
        .arg(&out));
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = read_csv(&out);
    assert_eq!(&header[..7], &["frame", "time", "a", "i", "u", "e", "o"]);
    let lab = read_lab(&sample("spk1_s01.truth.lab"));
    let duration = lab.last().expect("segments").1;
    assert!(
        (rows.len() as f64 - duration * 100.0).abs() <= 2.0,
        "{} frames for {duration} s",
        rows.len()
    );
    for (n, r) in rows.iter().enumerate() {
        assert_eq!(r[0] as usize, n);
        assert!(
            (r[1] - (n as f64 + 0.5) / 100.0).abs() < 1e-6,
            "frame centre"
        );
        assert!(
            r[2..].iter().all(|w| (0.0..=1.0).contains(w)),
            "weights in 0..1"
        );
    }
    // Centre 60 % of every vowel: its column is the largest of a..o.
    let (mut right, mut total) = (0, 0);
    for (s, e, p) in &lab {
        let Some(col) = ["a", "i", "u", "e", "o"]
            .iter()
            .position(|v| p.trim_end_matches(':') == *v)
        else {
            continue;
        };
        let (lo, hi) = (s + 0.2 * (e - s), e - 0.2 * (e - s));
        for r in rows.iter().filter(|r| r[1] >= lo && r[1] <= hi) {
            total += 1;
            let best = (0..5)
                .max_by(|&x, &y| r[2 + x].total_cmp(&r[2 + y]))
                .expect("five vowels");
            right += usize::from(best == col);
        }
    }
    assert!(total > 50);
    assert!(
        right as f64 >= 0.95 * total as f64,
        "{right}/{total} vowel frames"
    );
}

#[test]
fn calibrate_then_analyze_without_alignment() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cal = dir.path().join("speaker.json");
    let calib = |v: &str| sample(&format!("calib/spk1_vowel_{v}.wav"));
    let o = run(bin()
        .arg("calibrate")
        .arg("--a")
        .arg(calib("a"))
        .arg("--i")
        .arg(calib("i"))
        .arg("--u")
        .arg(calib("u"))
        .arg("--e")
        .arg(calib("e"))
        .arg("--o")
        .arg(calib("o"))
        .arg("-o")
        .arg(&cal));
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cal).expect("calibration")).expect("json");
    assert!(json.is_object());

    let out = dir.path().join("t.json");
    let o = run(bin()
        .arg("analyze")
        .arg(sample("spk1_s01.wav"))
        .arg("--calibration")
        .arg(&cal)
        .arg("-o")
        .arg(&out));
    assert!(o.status.success(), "{}", stderr(&o));
    let track: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("track")).expect("json");
    assert_eq!(track["fps"], 30.0);
    let weights = track["weights"].as_array().expect("weights");
    assert!(weights.len() > 100);
    let open = weights
        .iter()
        .filter(|r| r[0].as_f64().unwrap_or(0.0) > 0.5)
        .count();
    assert!(open > 5, "some frames are clearly あ");
}

#[test]
fn formants_csv_has_the_documented_columns() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("f.csv");
    let o = run(bin()
        .arg("formants")
        .arg(sample("spk1_s01.wav"))
        .args(["--step-ms", "10", "-o"])
        .arg(&out));
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).expect("csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,f1,f2,f3,b1,b2,b3,loudness_db"));
    let rows: Vec<&str> = lines.collect();
    assert!((rows.len() as i64 - 390).abs() < 10, "{} rows", rows.len());
    let with_f1 = rows
        .iter()
        .filter(|r| r.split(',').nth(1).is_some_and(|c| !c.is_empty()))
        .count();
    assert!(with_f1 > rows.len() / 3, "voiced frames have F1");
}

#[test]
fn bad_inputs_fail_cleanly_without_output() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.csv");
    let missing = dir.path().join("missing.wav");
    let o = run(bin().arg("analyze").arg(&missing).arg("-o").arg(&out));
    assert_clean_failure(&o, "missing.wav");

    let not_audio = dir.path().join("notes.wav");
    std::fs::write(&not_audio, "this is not audio").expect("write");
    let o = run(bin().arg("analyze").arg(&not_audio).arg("-o").arg(&out));
    assert_clean_failure(&o, "notes.wav");

    let empty = dir.path().join("empty.wav");
    let spec = hound_spec();
    hound_empty(&empty, spec);
    let o = run(bin().arg("analyze").arg(&empty).arg("-o").arg(&out));
    assert_clean_failure(&o, "empty.wav");
    let o = run(bin().arg("formants").arg(&empty).arg("-o").arg(&out));
    assert_clean_failure(&o, "empty.wav");
    assert!(!out.exists(), "no partial output");

    // A glTF without morph targets.
    let gltf = dir.path().join("plain.gltf");
    std::fs::write(
        &gltf,
        r#"{"asset":{"version":"2.0"},"meshes":[],"nodes":[],"scenes":[{"nodes":[]}],"scene":0}"#,
    )
    .expect("write");
    let track = dir.path().join("t.json");
    let o = run(bin()
        .arg("analyze")
        .arg(sample("spk1_s01.wav"))
        .arg("-o")
        .arg(&track));
    assert!(o.status.success(), "{}", stderr(&o));
    let png = dir.path().join("f.png");
    let o = run(bin()
        .args(["render", "--face"])
        .arg(&gltf)
        .arg("--track")
        .arg(&track)
        .args(["--frame", "3", "-o"])
        .arg(&png));
    assert_clean_failure(&o, "plain.gltf");
    assert!(!png.exists());
    let o = run(bin()
        .args(["export", "--face"])
        .arg(&gltf)
        .arg("--track")
        .arg(&track)
        .arg("-o")
        .arg(dir.path().join("a.glb")));
    assert_clean_failure(&o, "plain.gltf");
}

#[test]
fn batch_reports_a_bad_file_and_finishes_the_rest() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("in");
    std::fs::create_dir(&input).expect("mkdir");
    std::fs::copy(sample("spk1_s01.wav"), input.join("good1.wav")).expect("copy");
    std::fs::copy(sample("spk1_s05.wav"), input.join("good2.wav")).expect("copy");
    std::fs::write(input.join("broken.wav"), b"RIFF\x10\0\0\0WAVEjunk").expect("write");
    let out = dir.path().join("out");
    let o = run(bin()
        .arg("analyze")
        .arg(&input)
        .args(["--format", "csv", "-o"])
        .arg(&out));
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("broken.wav"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.join("good1.csv").is_file());
    assert!(out.join("good2.csv").is_file());
    assert!(!out.join("broken.csv").exists());
}

#[test]
fn phones_prints_the_segments() {
    let o = run(bin().arg("phones").arg(sample("spk1_s01.julius.lab")));
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let first = text.lines().next().expect("a segment");
    let cols: Vec<&str> = first.split_whitespace().collect();
    assert_eq!(cols.len(), 3, "{first}");
    assert_eq!(cols[2], "silB");
    assert!(text.lines().any(|l| l.ends_with(" m")));
}

fn hound_spec() -> (u16, u32, u16) {
    (1, 16000, 16)
}

/// A valid WAV header with no samples.
fn hound_empty(path: &Path, (channels, rate, bits): (u16, u32, u16)) {
    let block = channels * bits / 8;
    let mut b = Vec::new();
    b.extend_from_slice(b"RIFF");
    b.extend_from_slice(&36u32.to_le_bytes());
    b.extend_from_slice(b"WAVEfmt ");
    b.extend_from_slice(&16u32.to_le_bytes());
    b.extend_from_slice(&1u16.to_le_bytes());
    b.extend_from_slice(&channels.to_le_bytes());
    b.extend_from_slice(&rate.to_le_bytes());
    b.extend_from_slice(&(rate * u32::from(block)).to_le_bytes());
    b.extend_from_slice(&block.to_le_bytes());
    b.extend_from_slice(&bits.to_le_bytes());
    b.extend_from_slice(b"data");
    b.extend_from_slice(&0u32.to_le_bytes());
    std::fs::write(path, b).expect("write wav");
}

/// `src` (16-bit mono WAV) at half its rate: each pair of samples averaged (a crude low-pass
/// is enough here: what is checked is the rate).
fn half_rate_wav(src: &Path, dst: &Path) {
    let mut r = hound::WavReader::open(src).expect("read wav");
    let spec = hound::WavSpec {
        sample_rate: r.spec().sample_rate / 2,
        ..r.spec()
    };
    let x: Vec<i32> = r
        .samples::<i16>()
        .map(|v| i32::from(v.expect("sample")))
        .collect();
    let mut w = hound::WavWriter::create(dst, spec).expect("write wav");
    for p in x.chunks_exact(2) {
        w.write_sample(((p[0] + p[1]) / 2) as i16).expect("sample");
    }
    w.finalize().expect("wav");
}

/// The line of `err` that contains `needle`, asserted to be a warning.
fn warning_with<'a>(err: &'a str, needle: &str) -> &'a str {
    let line = err
        .lines()
        .find(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("no warning contains {needle:?}: {err:?}"));
    assert!(line.starts_with("kuchipaku: warning: "), "{line}");
    line
}

#[test]
fn analyze_warns_that_8_khz_audio_lacks_the_models_band() {
    let dir = tempfile::tempdir().expect("tempdir");
    let wav = dir.path().join("phone.wav");
    half_rate_wav(&sample("spk1_s01.wav"), &wav);
    let out = dir.path().join("x.json");
    let o = run(bin().arg("analyze").arg(&wav).arg("-o").arg(&out));
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    let line = warning_with(&err, "sampled at 8000 Hz");
    assert!(line.contains("phone.wav"), "names the file: {line}");
    assert!(out.is_file());
}

#[test]
fn analyze_warns_about_an_unknown_phone_by_name() {
    let dir = tempfile::tempdir().expect("tempdir");
    let lab = dir.path().join("odd.lab");
    let truth = std::fs::read_to_string(sample("spk1_s01.truth.lab")).expect("lab");
    // The second segment (`m`) becomes a phone no table knows.
    let odd: Vec<String> = truth
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 1 {
                l.replace(" m", " qx9")
            } else {
                l.to_owned()
            }
        })
        .collect();
    std::fs::write(&lab, odd.join("\n") + "\n").expect("write lab");
    let out = dir.path().join("x.json");
    let o = run(bin()
        .arg("analyze")
        .arg(sample("spk1_s01.wav"))
        .arg("--alignment")
        .arg(&lab)
        .arg("-o")
        .arg(&out));
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    let line = warning_with(&err, "`qx9`");
    assert!(
        line.contains("odd.lab:2"),
        "names the file and line: {line}"
    );
    assert!(out.is_file());
    // RUST_LOG=error silences warnings; the default shows them.
    let o = run(bin()
        .env("RUST_LOG", "error")
        .arg("analyze")
        .arg(sample("spk1_s01.wav"))
        .arg("--alignment")
        .arg(&lab)
        .arg("-o")
        .arg(&out));
    assert!(o.status.success());
    assert!(!stderr(&o).contains("qx9"), "{}", stderr(&o));
}
