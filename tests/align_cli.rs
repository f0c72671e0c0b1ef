//! End-to-end tests of `kuchipaku align` and of `kuchipaku analyze` with a transcript, on the
//! development corpus (`tests/corpus`: synthetic speech with exact phone timings).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kuchipaku"))
}

fn corpus(sub: &str, name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/corpus")
        .join(sub)
        .join(name)
}

fn wav(id: &str) -> PathBuf {
    corpus("wav", &format!("{id}.wav"))
}

fn txt(id: &str) -> PathBuf {
    corpus("wav", &format!("{id}.txt"))
}

fn truth(id: &str) -> Vec<(f64, f64, String)> {
    parse_lab(&std::fs::read_to_string(corpus("truth", &format!("{id}.lab"))).expect("truth"))
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("the kuchipaku binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts a clean failure: exit code 2, one line naming each of `names`, no panic.
fn assert_clean_failure(o: &Output, names: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit code, stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    for n in names {
        assert!(err.contains(n), "message names {n}: {err}");
    }
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
}

/// `start end phone` rows.
fn parse_lab(text: &str) -> Vec<(f64, f64, String)> {
    text.lines()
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

/// The segments of any alignment file, as `kuchipaku phones` reads them.
fn phones_of(path: &Path) -> Vec<(f64, f64, String)> {
    let o = run(bin().arg("phones").arg(path));
    assert!(
        o.status.success(),
        "phones {}: {}",
        path.display(),
        stderr(&o)
    );
    parse_lab(&String::from_utf8_lossy(&o.stdout))
}

/// Checks an alignment against the truth: the same phones (pauses aside), and at least 90 % of
/// the phone boundaries within 30 ms.
fn assert_matches_truth(ours: &[(f64, f64, String)], truth: &[(f64, f64, String)], what: &str) {
    let spoken = |v: &[(f64, f64, String)]| -> Vec<(f64, f64, String)> {
        v.iter().filter(|s| s.2 != "sp").cloned().collect()
    };
    let (a, b) = (spoken(ours), spoken(truth));
    let names = |v: &[(f64, f64, String)]| v.iter().map(|s| s.2.clone()).collect::<Vec<_>>();
    assert_eq!(names(&a), names(&b), "{what}: phone sequence");
    // Each phone's start (but the first's) and end (but the last's): a pause present in one
    // alignment and not the other moves one of them.
    let mut diffs = Vec::new();
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        if k > 0 {
            diffs.push((x.0 - y.0).abs());
        }
        if k + 1 < a.len() {
            diffs.push((x.1 - y.1).abs());
        }
    }
    let within = diffs.iter().filter(|d| **d <= 0.030).count();
    assert!(
        within as f64 >= 0.9 * diffs.len() as f64,
        "{what}: {within} of {} boundaries within 30 ms",
        diffs.len()
    );
}

/// A 16 kHz mono 16-bit WAV of `seconds` of a buzzy 150 Hz tone.
fn write_tone(path: &Path, seconds: f64) {
    let rate = 16_000u32;
    let n = (seconds * f64::from(rate)) as u32;
    let mut data = Vec::with_capacity(n as usize * 2);
    for i in 0..n {
        let t = f64::from(i) / f64::from(rate);
        let v: f64 = (1..8)
            .map(|h| (2.0 * std::f64::consts::PI * 150.0 * f64::from(h) * t).sin() / f64::from(h))
            .sum();
        data.extend_from_slice(&((v * 6000.0) as i16).to_le_bytes());
    }
    let mut b = Vec::new();
    b.extend_from_slice(b"RIFF");
    b.extend_from_slice(&(36 + data.len() as u32).to_le_bytes());
    b.extend_from_slice(b"WAVEfmt ");
    b.extend_from_slice(&16u32.to_le_bytes());
    b.extend_from_slice(&1u16.to_le_bytes());
    b.extend_from_slice(&1u16.to_le_bytes());
    b.extend_from_slice(&rate.to_le_bytes());
    b.extend_from_slice(&(rate * 2).to_le_bytes());
    b.extend_from_slice(&2u16.to_le_bytes());
    b.extend_from_slice(&16u16.to_le_bytes());
    b.extend_from_slice(b"data");
    b.extend_from_slice(&(data.len() as u32).to_le_bytes());
    b.extend_from_slice(&data);
    std::fs::write(path, b).expect("write wav");
}

const ID: &str = "spk0_s01";

#[test]
fn align_writes_lab_textgrid_and_json_that_match_the_truth() {
    let dir = tempfile::tempdir().expect("tempdir");
    let truth = truth(ID);
    for ext in ["lab", "TextGrid", "json"] {
        let out = dir.path().join(format!("{ID}.{ext}"));
        let o = run(bin()
            .arg("align")
            .arg(wav(ID))
            .arg(txt(ID))
            .arg("-o")
            .arg(&out));
        assert!(o.status.success(), "{ext}: {}", stderr(&o));
        assert!(
            !stderr(&o).contains("warning"),
            "the right transcript fits: {}",
            stderr(&o)
        );
        let ours = if ext == "lab" {
            parse_lab(&std::fs::read_to_string(&out).expect("lab"))
        } else {
            phones_of(&out)
        };
        assert_matches_truth(&ours, &truth, ext);
        assert_eq!(ours[0].2, "silB");
        assert_eq!(ours.last().expect("phones").2, "silE");
    }
    // The JSON also holds the aligner's scores, phone by phone, beside the tier the readers take.
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join(format!("{ID}.json"))).expect("json"),
    )
    .expect("valid JSON");
    let entries = json["tiers"]["phones"]["entries"]
        .as_array()
        .expect("entries");
    let phones = json["phones"].as_array().expect("per-phone scores");
    assert_eq!(entries.len(), phones.len());
    let mut frames = 0;
    for (e, p) in entries.iter().zip(phones) {
        assert_eq!(e[2], p["phone"]);
        assert_eq!(e[0], p["start"]);
        assert!(
            p["log_likelihood"]
                .as_f64()
                .expect("log-likelihood")
                .is_finite()
        );
        let misfit = p["misfit_per_frame"].as_f64().expect("misfit");
        assert!((0.0..10.0).contains(&misfit), "{p}: fits");
        frames += p["frames"].as_u64().expect("frames");
    }
    let duration = truth.last().expect("truth").1;
    assert!(
        (frames as f64 * 0.01 - duration).abs() < 0.05,
        "{frames} frames of 10 ms for {duration} s"
    );
    let total = json["log_likelihood"].as_f64().expect("total");
    let sum: f64 = phones
        .iter()
        .map(|p| p["log_likelihood"].as_f64().unwrap_or(0.0))
        .sum();
    assert!(total < 0.0 && sum < 0.0, "{total} {sum}");
    assert!(json["warnings"].as_array().is_some_and(Vec::is_empty));
}

#[test]
fn align_text_with_kanji_fails_naming_the_character_and_position() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.lab");
    let o = run(bin()
        .arg("align")
        .arg(wav(ID))
        .args(["--text", "ままがぱんお食べる", "-o"])
        .arg(&out));
    assert_clean_failure(&o, &["--text", "character 7", "食", "kanji"]);
    assert!(!out.exists());
}

#[test]
fn align_empty_transcript_fails() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.lab");
    let o = run(bin()
        .arg("align")
        .arg(wav(ID))
        .args(["--text", "", "-o"])
        .arg(&out));
    assert_clean_failure(&o, &["--text", "empty"]);
    let empty = dir.path().join("blank.txt");
    std::fs::write(&empty, " \n 、。\n").expect("write");
    let o = run(bin()
        .arg("align")
        .arg(wav(ID))
        .arg(&empty)
        .arg("-o")
        .arg(&out));
    assert_clean_failure(&o, &["blank.txt", "empty"]);
    assert!(!out.exists());
}

#[test]
fn align_transcript_too_long_for_the_audio_fails() {
    let dir = tempfile::tempdir().expect("tempdir");
    let audio = dir.path().join("one_second.wav");
    write_tone(&audio, 1.0);
    let out = dir.path().join("x.TextGrid");
    // 100 morae of consonant + vowel: 200 phones.
    let text = "かきくけこ".repeat(20);
    let o = run(bin()
        .arg("align")
        .arg(&audio)
        .args(["--text", &text, "-o"])
        .arg(&out));
    assert_clean_failure(&o, &["one_second.wav", "too long", "200 phones"]);
    assert!(!out.exists());
}

#[test]
fn align_another_sentences_transcript_warns() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.lab");
    let o = run(bin()
        .arg("align")
        .arg(wav(ID))
        .arg(txt("spk0_s04"))
        .arg("-o")
        .arg(&out));
    let err = stderr(&o);
    assert!(!err.contains("panicked"), "{err}");
    // The alignment is still written (the caller decides), with the phones that do not fit
    // named one by one; the right transcript gives none (see above).
    assert!(o.status.success(), "{err}");
    assert!(out.is_file());
    let misfits = err
        .lines()
        .filter(|l| l.starts_with("kuchipaku: warning: ") && l.contains("does not fit the audio"))
        .count();
    assert!(misfits >= 5, "{misfits} phones reported: {err}");
}

#[test]
fn align_folder_skips_audio_without_transcript() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("in");
    std::fs::create_dir(&input).expect("mkdir");
    for (id, name) in [(ID, "first"), ("spk1_s05", "second")] {
        std::fs::copy(wav(id), input.join(format!("{name}.wav"))).expect("copy");
        std::fs::copy(txt(id), input.join(format!("{name}.txt"))).expect("copy");
    }
    std::fs::copy(wav("spk2_s03"), input.join("untold.wav")).expect("copy");
    let out = dir.path().join("out");
    let o = run(bin()
        .arg("align")
        .arg(&input)
        .args(["--format", "json", "-o"])
        .arg(&out));
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.lines()
            .any(|l| l.contains("untold.wav") && l.contains("skipped")),
        "{err}"
    );
    assert_matches_truth(&phones_of(&out.join("first.json")), &truth(ID), "first");
    assert_matches_truth(
        &phones_of(&out.join("second.json")),
        &truth("spk1_s05"),
        "second",
    );
    assert!(!out.join("untold.json").exists());
}

#[test]
fn align_folder_reports_a_bad_file_and_finishes_the_rest() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("in");
    std::fs::create_dir(&input).expect("mkdir");
    std::fs::copy(wav(ID), input.join("good.wav")).expect("copy");
    std::fs::copy(txt(ID), input.join("good.txt")).expect("copy");
    std::fs::write(input.join("broken.wav"), b"RIFF\x10\0\0\0WAVEjunk").expect("write");
    std::fs::copy(txt(ID), input.join("broken.txt")).expect("copy");
    let out = dir.path().join("out");
    let o = run(bin().arg("align").arg(&input).arg("-o").arg(&out));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        err.lines().filter(|l| l.contains("broken.wav")).count(),
        1,
        "{err}"
    );
    assert!(out.join("good.lab").is_file());
    assert!(!out.join("broken.lab").exists());
}

#[test]
fn analyze_with_text_closes_the_lips_on_the_first_m() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("t.json");
    let text = std::fs::read_to_string(txt(ID)).expect("transcript");
    let o = run(bin()
        .arg("analyze")
        .arg(wav(ID))
        .args(["--fps", "100", "--text", text.trim(), "-o"])
        .arg(&out));
    assert!(o.status.success(), "{}", stderr(&o));
    let track: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("track")).expect("json");
    assert_eq!(
        track["source"]["alignment"],
        "--text (aligned by kuchipaku)"
    );
    let col = track["shapes"]
        .as_array()
        .expect("shapes")
        .iter()
        .position(|s| s == "m_b_p")
        .expect("m_b_p column");
    let (s, e, _) = truth(ID)
        .into_iter()
        .find(|x| x.2 == "m")
        .expect("an m in the truth");
    let weights = track["weights"].as_array().expect("weights");
    let closed = weights.iter().enumerate().any(|(n, row)| {
        let t = (n as f64 + 0.5) / 100.0;
        t >= s && t <= e && row[col].as_f64().unwrap_or(0.0) >= 0.9
    });
    assert!(closed, "lips closed inside the first m ({s}-{e} s)");
}

#[test]
fn analyze_refuses_alignment_with_text() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("t.json");
    let o = run(bin()
        .arg("analyze")
        .arg(wav(ID))
        .arg("--alignment")
        .arg(corpus("truth", &format!("{ID}.lab")))
        .args(["--text", "まま", "-o"])
        .arg(&out));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--text") && err.contains("--alignment"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn truncated_model_fails_naming_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let model = dir.path().join("cut.binhmm");
    let full = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models/hmmdefs_monof_mix16_gid.binhmm"),
    )
    .expect("bundled model");
    std::fs::write(&model, &full[..full.len() / 3]).expect("write");
    let out = dir.path().join("x.lab");
    let o = run(bin()
        .arg("align")
        .arg(wav(ID))
        .arg(txt(ID))
        .arg("--model")
        .arg(&model)
        .arg("-o")
        .arg(&out));
    assert_clean_failure(&o, &["cut.binhmm", "truncated"]);
    assert!(!out.exists());
    let track = dir.path().join("t.json");
    let o = run(bin()
        .arg("analyze")
        .arg(wav(ID))
        .arg("--model")
        .arg(&model)
        .arg("-o")
        .arg(&track));
    assert_clean_failure(&o, &["cut.binhmm", "truncated"]);
    assert!(!track.exists());
}

#[test]
fn align_help_has_an_example() {
    let o = run(bin().args(["align", "--help"]));
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("Example"), "{text}");
    let o = run(bin().arg("--help"));
    assert!(String::from_utf8_lossy(&o.stdout).contains("align"));
}

#[test]
fn analyze_folder_uses_transcripts_only_when_asked() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("in");
    std::fs::create_dir(&input).expect("mkdir");
    std::fs::copy(wav(ID), input.join("line.wav")).expect("copy");
    std::fs::copy(txt(ID), input.join("line.txt")).expect("copy");
    let source_of = |out: &Path| -> String {
        let track: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("line.json")).expect("track"))
                .expect("json");
        track["source"]["alignment"]
            .as_str()
            .unwrap_or_default()
            .to_owned()
    };
    // A transcript beside the audio is not used silently: the phone loop runs.
    let plain = dir.path().join("plain");
    let o = run(bin().arg("analyze").arg(&input).arg("-o").arg(&plain));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(source_of(&plain), "phone loop (kuchipaku)");
    let aligned = dir.path().join("aligned");
    let o = run(bin()
        .arg("analyze")
        .arg(&input)
        .arg("--transcript")
        .arg(&input)
        .arg("-o")
        .arg(&aligned));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        source_of(&aligned).ends_with("line.txt (aligned by kuchipaku)"),
        "{}",
        source_of(&aligned)
    );
    // One --text for a folder is refused before any work.
    let o = run(bin()
        .arg("analyze")
        .arg(&input)
        .args(["--text", "まま", "-o"])
        .arg(dir.path().join("never")));
    assert_clean_failure(&o, &["--text"]);
    assert!(!dir.path().join("never").exists());
}

#[test]
fn analyze_with_a_model_file_and_without_the_phone_loop() {
    let dir = tempfile::tempdir().expect("tempdir");
    let model = dir.path().join("mine.binhmm");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models/hmmdefs_monof_mix16_gid.binhmm"),
        &model,
    )
    .expect("copy model");
    let alignment_of = |out: &Path| -> serde_json::Value {
        let track: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out).expect("track")).expect("json");
        track["source"]["alignment"].clone()
    };
    let with_model = dir.path().join("m.json");
    let o = run(bin()
        .arg("analyze")
        .arg(wav(ID))
        .arg("--model")
        .arg(&model)
        .arg("--transcript")
        .arg(txt(ID))
        .arg("-o")
        .arg(&with_model));
    assert!(o.status.success(), "{}", stderr(&o));
    let source = alignment_of(&with_model);
    assert!(
        source
            .as_str()
            .is_some_and(|s| s.ends_with(&format!("{ID}.txt (aligned by kuchipaku)"))),
        "{source}"
    );
    let spectral = dir.path().join("s.json");
    let o = run(bin()
        .arg("analyze")
        .arg(wav(ID))
        .arg("--no-phone-loop")
        .arg("-o")
        .arg(&spectral));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(alignment_of(&spectral).is_null(), "no phones used");
}

/// `--dereverb` takes effect on both commands: `align` with it still matches the truth on a dry
/// line, and `analyze` with it writes a full track that differs from the one without.
#[test]
fn dereverb_flag_reaches_align_and_analyze() {
    let dir = tempfile::tempdir().expect("tempdir");
    let lab = dir.path().join("d.lab");
    let o = run(bin()
        .arg("align")
        .arg(wav(ID))
        .arg(txt(ID))
        .arg("--dereverb")
        .arg("-o")
        .arg(&lab));
    assert!(o.status.success(), "{}", stderr(&o));
    let ours = parse_lab(&std::fs::read_to_string(&lab).expect("lab"));
    assert_matches_truth(&ours, &truth(ID), "align --dereverb");
    let track = |extra: &[&str], name: &str| -> serde_json::Value {
        let out = dir.path().join(name);
        let o = run(bin()
            .arg("analyze")
            .arg(wav(ID))
            .args(extra)
            .arg("-o")
            .arg(&out));
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        serde_json::from_str(&std::fs::read_to_string(&out).expect("track")).expect("JSON")
    };
    let (plain, dry) = (track(&[], "plain.json"), track(&["--dereverb"], "dry.json"));
    let frames = |t: &serde_json::Value| t["weights"].as_array().map(Vec::len);
    assert!(frames(&plain).is_some_and(|n| n > 0), "a track with frames");
    assert_eq!(frames(&plain), frames(&dry));
    assert_ne!(
        plain["weights"], dry["weights"],
        "--dereverb changes what the model hears"
    );
}
