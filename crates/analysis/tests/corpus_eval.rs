//! The dev corpus (`tests/corpus`, 64 sentences, 4 speakers) scored as
//! `shared/tools/score_lipsync.py` scores it, and the figures the README states asserted.
//!
//! `cargo test -p kuchipaku-analysis --test corpus_eval -- --nocapture` prints the table.
//! With `KUCHIPAKU_CORPUS_CSV=DIR` it also writes every scored track as the CSV the scorer reads
//! (`DIR/<condition>/<sentence>.csv`), so the Python scorer can be run on the same files:
//! `python3 score_lipsync.py --truth-dir tests/corpus/truth --pred-dir DIR/<condition>`.
//!
//! The scorer's definitions, ported here (its docstring is the reference): only frames whose
//! centre lies in the central 60 % of a truth segment count. A vowel frame is right when
//! argmax(a..o) is the truth vowel **and** sum(a..o) ≥ 0.2; a frame is closed when
//! max(a..o) < 0.25; closure recall is the share of m/b/p frames closed; "vowel frames closed"
//! is the share of vowel frames closed. Frames the prediction does not cover count as wrong for
//! every metric. The predictions are scored from their CSV text (4 decimals), as the scorer reads
//! them.

use kuchipaku_analysis::Track;
use kuchipaku_analysis::acoustic::{AcousticOptions, analyze_acoustic_file};
use kuchipaku_analysis::align::read_alignment;
use kuchipaku_analysis::julius::{read_i16, repair_zero_strip};
use kuchipaku_analysis::keyframes::reduce;
use kuchipaku_analysis::pipeline::{AnalyzeOptions, track_with_alignment};
use kuchipaku_analysis::timing::{DEFAULT_LEAD_MS, TimingOptions};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

mod common;
use common::score::*;

fn names() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(corpus().join("truth"))
        .expect("tests/corpus/truth")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".lab") && !n.ends_with(".ojt.lab"))
        .map(|n| n.trim_end_matches(".lab").to_owned())
        .collect();
    names.sort();
    names
}

/// Largest per-frame change of any shape, leaving out frames where `m_b_p` rises (closure
/// onsets, which may snap) and the frames next to a forced closure.
fn largest_step(track: &Track) -> f32 {
    let ci = track.shape_index("m_b_p").expect("closed column");
    track
        .weights
        .windows(2)
        .filter(|p| p[1][ci] <= p[0][ci] + 1e-6)
        .map(|p| {
            p[0].iter()
                .zip(&p[1])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max)
        })
        .fold(0.0, f32::max)
}

#[derive(Default)]
struct Keys {
    seconds: f64,
    joint: usize,
    joint_dev: [f32; 6],
    own: [usize; 6],
    own_dev: [f32; 6],
}

#[test]
fn corpus_figures() {
    let started = Instant::now();
    let root = corpus();
    let names = names();
    assert_eq!(names.len(), 64, "the dev corpus has 64 sentences");
    let dump = std::env::var_os("KUCHIPAKU_CORPUS_CSV").map(PathBuf::from);
    let results: Mutex<BTreeMap<String, Acc>> = Mutex::new(BTreeMap::new());
    let keys: Mutex<BTreeMap<String, Keys>> = Mutex::new(BTreeMap::new());
    let steps_max: Mutex<f32> = Mutex::new(0.0);
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(name) = names.get(i) else { break };
                    let spk = &name[..4];
                    let wav = root.join("wav").join(format!("{name}.wav"));
                    let truth_path = root.join("truth").join(format!("{name}.lab"));
                    let julius_path = root.join("julius/default").join(format!("{name}.lab"));
                    let truth = read_lab(&truth_path);
                    // The Julius labels repaired as the pipeline repairs them, for the steps.
                    let raw = read_lab(&julius_path);
                    let (samples, sr) = read_i16(&wav).expect("wav");
                    let mut rep = read_alignment(&julius_path, None).expect("julius");
                    repair_zero_strip(&mut rep, &samples, sr);
                    let rep: Vec<(f64, f64, String)> = rep
                        .segments
                        .iter()
                        .map(|s| (s.start, s.end, s.phone.clone()))
                        .collect();
                    let mut mine: Vec<(String, Acc, Option<String>)> = Vec::new();
                    for fps in [100.0, 30.0] {
                        let acoustic = analyze_acoustic_file(
                            &wav,
                            &AcousticOptions {
                                fps,
                                ..AcousticOptions::default()
                            },
                        )
                        .expect("acoustic");
                        for (label, al) in [("exact", &truth_path), ("julius", &julius_path)] {
                            for lead in [0.0, DEFAULT_LEAD_MS] {
                                let opts = AnalyzeOptions {
                                    fps,
                                    timing: TimingOptions {
                                        lead_ms: lead,
                                        ..TimingOptions::default()
                                    },
                                    ..AnalyzeOptions::default()
                                };
                                let track = track_with_alignment(&wav, al, &acoustic, &opts)
                                    .expect("timing");
                                let csv = csv_of(&track);
                                let cond = format!("{label}_{fps}fps_lead{lead}");
                                mine.push((cond.clone(), score_csv(&truth, &csv, fps), Some(csv)));
                                if fps == 100.0 {
                                    let mut m = steps_max.lock().expect("lock");
                                    *m = m.max(largest_step(&track));
                                }
                                if fps == 30.0 {
                                    let kf = reduce(&track, 0.02);
                                    let mut k = keys.lock().expect("lock");
                                    let e = k.entry(cond).or_default();
                                    e.seconds += track.duration_s;
                                    e.joint += kf.frames.len();
                                    let rec = kf.reconstruct(track.len());
                                    for c in 0..6 {
                                        let dev = rec
                                            .iter()
                                            .zip(&track.weights)
                                            .map(|(a, b)| (a[c] - b[c]).abs())
                                            .fold(0.0, f32::max);
                                        e.joint_dev[c] = e.joint_dev[c].max(dev);
                                        let mut one = track.clone();
                                        one.shapes = vec![track.shapes[c].clone()];
                                        one.weights =
                                            track.weights.iter().map(|r| vec![r[c]]).collect();
                                        let k1 = reduce(&one, 0.02);
                                        e.own[c] += k1.frames.len();
                                        e.own_dev[c] = e.own_dev[c].max(k1.max_deviation(&one));
                                    }
                                }
                            }
                        }
                        for (label, segs) in [
                            ("steps_exact", &truth),
                            ("steps_julius", &rep),
                            ("steps_julius_raw", &raw),
                        ] {
                            let csv = steps_csv(segs, fps);
                            let cond = format!("{label}_{fps}fps");
                            mine.push((cond, score_csv(&truth, &csv, fps), Some(csv)));
                        }
                    }
                    let mut r = results.lock().expect("lock");
                    for (cond, acc, csv) in mine {
                        if let (Some(dir), Some(csv)) = (&dump, csv) {
                            let d = dir.join(&cond);
                            std::fs::create_dir_all(&d).expect("dump dir");
                            std::fs::write(d.join(format!("{name}.csv")), csv).expect("dump");
                        }
                        r.entry(cond.clone()).or_default().add(&acc);
                        r.entry(format!("{cond} {spk}")).or_default().add(&acc);
                    }
                }
            });
        }
    });
    let r = results.into_inner().expect("lock");
    for (cond, acc) in &r {
        if !cond.contains(' ') {
            println!("{cond:28} {}", acc.show());
        }
    }
    for (cond, acc) in &r {
        if cond.contains(' ') {
            println!("  {cond:32} {}", acc.show());
        }
    }
    let k = keys.into_inner().expect("lock");
    let shapes = ["a", "i", "u", "e", "o", "m_b_p"];
    for (cond, e) in &k {
        println!(
            "keys {cond}, 30 fps, max error 0.02: joint {:.2} keys/s, max error per shape {:?}",
            e.joint as f64 / e.seconds,
            e.joint_dev
        );
        for (c, shape) in shapes.iter().enumerate() {
            println!(
                "    {:5} alone: {:5.2} keys/s, max error {:.4}",
                shape,
                e.own[c] as f64 / e.seconds,
                e.own_dev[c]
            );
        }
        assert!(e.joint_dev.iter().chain(&e.own_dev).all(|&d| d <= 0.02));
    }
    let steps = steps_max.into_inner().expect("lock");
    println!("largest per-frame change at 100 fps outside closure onsets: {steps:.3}");
    println!("corpus_eval: {:.1} s", started.elapsed().as_secs_f64());

    let get = |c: &str| r.get(c).copied().unwrap_or_else(|| panic!("no {c}"));
    // The figures README.md states (vowel, closure, vowel frames closed, %); CI fails when one
    // falls more than 2 points short. The floors (exact labels ≥ 98 / ≥ 98 / ≤ 2;
    // Julius above its own labels drawn as steps and ≤ 4 % closed) are asserted as well.
    let stated: [(&str, [f64; 3]); 8] = [
        ("exact_100fps_lead0", [100.0, 100.0, 0.0]),
        ("exact_30fps_lead0", [100.0, 100.0, 0.0]),
        ("exact_100fps_lead40", [100.0, 100.0, 0.0]),
        ("exact_30fps_lead40", [100.0, 100.0, 0.0]),
        ("julius_100fps_lead0", [93.6, 93.3, 2.8]),
        ("julius_30fps_lead0", [93.8, 92.3, 3.2]),
        ("julius_100fps_lead40", [94.5, 93.9, 2.0]),
        ("julius_30fps_lead40", [94.3, 93.1, 2.4]),
    ];
    for (cond, [v, c, fc]) in stated {
        let a = get(cond);
        assert!(a.vowel() >= v - 2.0, "{cond}: {}", a.show());
        assert!(a.closure() >= c - 2.0, "{cond}: {}", a.show());
        assert!(a.false_closed() <= fc + 2.0, "{cond}: {}", a.show());
        if cond.starts_with("exact") {
            assert!(
                a.vowel() >= 98.0 && a.closure() >= 98.0,
                "{cond}: {}",
                a.show()
            );
            assert!(a.false_closed() <= 2.0, "{cond}: {}", a.show());
        } else {
            let fps = if cond.contains("_30fps") { "30" } else { "100" };
            // The repaired labels drawn as steps, and the labels as they are (lab_to_csv.py).
            for steps in ["steps_julius", "steps_julius_raw"] {
                let steps = get(&format!("{steps}_{fps}fps"));
                let (me, them) = (a.show(), steps.show());
                assert!(a.vowel() > steps.vowel(), "{cond}: {me} / steps {them}");
                assert!(a.closure() > steps.closure(), "{cond}: {me} / steps {them}");
            }
            assert!(a.false_closed() <= 4.0, "{cond}: {}", a.show());
        }
    }
    // Smooth: outside closure onsets no shape moves more than this in one frame at 100 fps
    // (the fastest changes are lip releases and the edges of very short vowels).
    assert!(steps < 0.9, "largest step {steps}");
}

/// The Julius zero-strip repair on the shared corpus's quirk cases (not in the repo: 1 s of
/// leading zeros, 0.5 s of zeros in a pause). `KUCHIPAKU_SHARED=../shared cargo test -p
/// kuchipaku-analysis --test corpus_eval -- --ignored --nocapture`.
#[test]
#[ignore = "reads the shared corpus's quirk cases (set KUCHIPAKU_SHARED)"]
fn quirk_cases_repaired() {
    use kuchipaku_analysis::julius::{find_zero_runs, runs_from_log};
    use kuchipaku_analysis::timing::track_from_alignment;
    let root = PathBuf::from(std::env::var_os("KUCHIPAKU_SHARED").expect("KUCHIPAKU_SHARED"));
    let log = std::fs::read_to_string(root.join("corpus/julius/example_spk0_s01.julius.log"))
        .expect("log");
    let (samples, _) = read_i16(&root.join("corpus/wav/spk0_s01.wav")).expect("wav");
    assert_eq!(find_zero_runs(&samples), runs_from_log(&log));
    for case in ["zeros_head_1s", "zeros_mid_500ms_in_pause"] {
        let dir = root.join("corpus/quirks").join(case);
        let (samples, sr) = read_i16(&dir.join(format!("{case}.wav"))).expect("wav");
        let duration = samples.len() as f64 / f64::from(sr);
        let truth_path = dir.join(format!("{case}.truth.lab"));
        let truth = read_alignment(&truth_path, None).expect("truth");
        let jul =
            read_alignment(&dir.join(format!("{case}.julius_default.lab")), None).expect("julius");
        let msgs = std::fs::read_to_string(dir.join(format!("{case}.julius_default.messages.txt")))
            .expect("messages");
        assert_eq!(find_zero_runs(&samples), runs_from_log(&msgs), "{case}");
        let mut rep = jul.clone();
        let report = repair_zero_strip(&mut rep, &samples, sr);
        let opts = TimingOptions {
            fps: 100.0,
            lead_ms: 0.0,
            ..TimingOptions::default()
        };
        let labels = read_lab(&truth_path);
        let score = |al| {
            let t = track_from_alignment(al, None, duration, &opts).expect("timing");
            score_csv(&labels, &csv_of(&t), 100.0)
        };
        let (face, fixed) = (score(&jul), score(&rep));
        let mean_err = |al: &kuchipaku_analysis::align::Alignment| {
            al.segments
                .iter()
                .zip(&truth.segments)
                .map(|(a, b)| (a.start - b.start).abs())
                .sum::<f64>()
                / al.segments.len() as f64
                * 1000.0
        };
        println!(
            "{case}: {} runs, {} samples put back; mean |start error| {:.1} ms → {:.1} ms\n  face value: {}\n  repaired:   {}",
            report.runs,
            report.samples_removed,
            mean_err(&jul),
            mean_err(&rep),
            face.show(),
            fixed.show()
        );
        assert!(fixed.vowel() >= face.vowel() && fixed.closure() >= face.closure());
        assert!(mean_err(&rep) < 30.0);
    }
}
