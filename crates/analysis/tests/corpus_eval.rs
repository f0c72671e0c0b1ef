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
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

const VOWELS: [&str; 5] = ["a", "i", "u", "e", "o"];
const CENTRAL: f64 = 0.6;
const OPEN_SUM: f64 = 0.2;
const CLOSED_MAX: f64 = 0.25;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/corpus")
}

/// `read_lab` of the scorer: "start end phone" lines, seconds.
fn read_lab(path: &Path) -> Vec<(f64, f64, String)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (f.len() >= 3).then(|| {
                (
                    f[0].parse().expect("start"),
                    f[1].parse().expect("end"),
                    f[2].to_owned(),
                )
            })
        })
        .collect()
}

#[derive(Clone, Copy, PartialEq)]
enum Class {
    Vowel(usize),
    Closure,
    Silence,
}

/// `seg_class` of the scorer.
fn seg_class(p: &str) -> Option<Class> {
    let b = p.trim_end_matches(':');
    if let Some(v) = VOWELS.iter().position(|v| *v == b) {
        return Some(Class::Vowel(v));
    }
    if matches!(b, "m" | "b" | "p" | "my" | "by" | "py") {
        return Some(Class::Closure);
    }
    if matches!(p, "silB" | "silE" | "sp") {
        return Some(Class::Silence);
    }
    None
}

/// The scorer's counters (`Acc`), without the devoiced split.
#[derive(Default, Clone, Copy, Debug)]
struct Acc {
    /// conf[truth][predicted]: a i u e o, 5 = '-' (sum < 0.2), 6 = missing.
    conf: [[usize; 7]; 5],
    vow_closed: usize,
    clo: [usize; 2],
    sil: [usize; 2],
    missing: usize,
}

impl Acc {
    fn add(&mut self, o: &Acc) {
        for v in 0..5 {
            for c in 0..7 {
                self.conf[v][c] += o.conf[v][c];
            }
        }
        self.vow_closed += o.vow_closed;
        for k in 0..2 {
            self.clo[k] += o.clo[k];
            self.sil[k] += o.sil[k];
        }
        self.missing += o.missing;
    }
    fn vowel_frames(&self) -> usize {
        self.conf.iter().flatten().sum()
    }
    fn vowel(&self) -> f64 {
        let ok: usize = (0..5).map(|v| self.conf[v][v]).sum();
        100.0 * ok as f64 / self.vowel_frames() as f64
    }
    fn closure(&self) -> f64 {
        100.0 * self.clo[0] as f64 / self.clo[1] as f64
    }
    fn false_closed(&self) -> f64 {
        100.0 * self.vow_closed as f64 / self.vowel_frames() as f64
    }
    fn silence(&self) -> f64 {
        100.0 * self.sil[0] as f64 / self.sil[1] as f64
    }
    fn show(&self) -> String {
        format!(
            "vowel {:5.1} %  closure {:5.1} %  vowel frames closed {:4.1} %  silence closed {:5.1} %  ({} vowel, {} closure frames, {} missing)",
            self.vowel(),
            self.closure(),
            self.false_closed(),
            self.silence(),
            self.vowel_frames(),
            self.clo[1],
            self.missing
        )
    }
}

/// `read_pred` of the scorer on CSV text with `time` and `a..o` columns.
fn read_pred(csv: &str) -> (Vec<f64>, Vec<[f64; 5]>) {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::trim)
        .collect();
    let col = |n: &str| head.iter().position(|h| *h == n).expect("column");
    let tcol = col("time");
    let vcols: Vec<usize> = VOWELS.iter().map(|v| col(v)).collect();
    let mut rows: Vec<(f64, [f64; 5])> = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let mut w = [0.0; 5];
            for (k, &c) in vcols.iter().enumerate() {
                w[k] = f[c].trim().parse().unwrap_or(0.0);
            }
            (f[tcol].trim().parse().expect("time"), w)
        })
        .collect();
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    rows.into_iter().unzip()
}

/// `np.arange(a, b, step)`.
fn arange(a: f64, b: f64, step: f64) -> Vec<f64> {
    let n = ((b - a) / step).ceil();
    if n.is_nan() || n <= 0.0 {
        return Vec::new();
    }
    (0..n as usize).map(|k| a + k as f64 * step).collect()
}

/// `fill_missing` of the scorer: NaN frames where the prediction does not cover `[0, t_end)`.
fn fill_missing(t: &mut Vec<f64>, w: &mut Vec<[f64; 5]>, t_end: f64, dt_default: f64) -> usize {
    let dt = if t.len() >= 2 {
        let mut d: Vec<f64> = t.windows(2).map(|p| p[1] - p[0]).collect();
        d.sort_by(f64::total_cmp);
        let m = if d.len() % 2 == 1 {
            d[d.len() / 2]
        } else {
            0.5 * (d[d.len() / 2 - 1] + d[d.len() / 2])
        };
        if m > 0.0 { m } else { dt_default }
    } else {
        dt_default
    };
    let mut add = Vec::new();
    if t.is_empty() {
        add = arange(dt / 2.0, t_end, dt);
    } else {
        add.extend(arange(t[0] - dt, 0.0, -dt));
        for p in t.windows(2) {
            if p[1] - p[0] > 1.5 * dt {
                add.extend(arange(p[0] + dt, p[1] - dt / 2.0, dt));
            }
        }
        add.extend(arange(t[t.len() - 1] + dt, t_end, dt));
    }
    let n = add.len();
    if n > 0 {
        let mut rows: Vec<(f64, [f64; 5])> = t.drain(..).zip(w.drain(..)).collect();
        rows.extend(add.into_iter().map(|x| (x, [f64::NAN; 5])));
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (a, b): (Vec<f64>, Vec<[f64; 5]>) = rows.into_iter().unzip();
        *t = a;
        *w = b;
    }
    n
}

/// `score_file` of the scorer (prediction frames at `fps`).
fn score_csv(truth: &[(f64, f64, String)], csv: &str, fps: f64) -> Acc {
    let t_end = truth.last().expect("segments").1;
    let (mut ts, mut ws) = read_pred(csv);
    fill_missing(&mut ts, &mut ws, t_end, 1.0 / fps);
    let marg = (1.0 - CENTRAL) / 2.0;
    let mut acc = Acc::default();
    for (&t, w) in ts.iter().zip(&ws) {
        // searchsorted(starts, t, 'right') - 1
        let j = truth.partition_point(|s| s.0 <= t);
        if j == 0 || t >= t_end {
            continue;
        }
        let (s, e, p) = &truth[j - 1];
        let (s, e) = (*s, *e);
        if !(t >= s && t < e) {
            continue;
        }
        let d = e - s;
        if !(s + marg * d <= t && t <= e - marg * d) {
            continue;
        }
        let Some(c) = seg_class(p) else { continue };
        let miss = w.iter().any(|x| x.is_nan());
        acc.missing += usize::from(miss);
        let max = w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let closed = !miss && max < CLOSED_MAX;
        match c {
            Class::Vowel(v) => {
                let pc = if miss {
                    6
                } else if w.iter().sum::<f64>() < OPEN_SUM {
                    5
                } else {
                    // np.argmax: the first maximum.
                    (0..5).fold(0, |b, k| if w[k] > w[b] { k } else { b })
                };
                acc.conf[v][pc] += 1;
                acc.vow_closed += usize::from(closed || miss);
            }
            Class::Closure => {
                acc.clo[0] += usize::from(closed);
                acc.clo[1] += 1;
            }
            Class::Silence => {
                acc.sil[0] += usize::from(closed);
                acc.sil[1] += 1;
            }
        }
    }
    acc
}

fn csv_of(track: &Track) -> String {
    let mut out = Vec::new();
    track.write_csv(&mut out).expect("csv to memory");
    String::from_utf8(out).expect("utf8")
}

/// `lab_to_csv.py` (consonant policy `next`): the labels drawn as steps, as CSV text.
fn steps_csv(segs: &[(f64, f64, String)], fps: f64) -> String {
    let n = segs.len();
    let weights: Vec<[f64; 5]> = (0..n)
        .map(|k| {
            let p = segs[k].2.as_str();
            let mut w = [0.0; 5];
            match seg_class(p) {
                Some(Class::Vowel(v)) => w[v] = 1.0,
                Some(_) => {}
                None if matches!(p, "sil" | "pau") => {}
                None => {
                    for (j, seg) in segs.iter().enumerate().take(n.min(k + 4)).skip(k + 1) {
                        let q = seg.2.as_str();
                        match seg_class(q) {
                            Some(Class::Vowel(v)) => {
                                w[v] = 0.5;
                                break;
                            }
                            Some(_) => break,
                            None if matches!(q, "sil" | "pau") || j - k > 2 => break,
                            None => {}
                        }
                    }
                }
            }
            w
        })
        .collect();
    let end = segs[n - 1].1;
    let mut out = String::from("frame,time,a,i,u,e,o,phone\n");
    let (mut j, mut k) = (0usize, 0usize);
    loop {
        let t = (k as f64 + 0.5) / fps;
        if t >= end {
            break;
        }
        while j + 1 < n && t >= segs[j].1 {
            j += 1;
        }
        let w = weights[j].map(|x| {
            if x == 0.0 {
                "0"
            } else if x == 1.0 {
                "1"
            } else {
                "0.5"
            }
        });
        out.push_str(&format!("{k},{t:.5},{},{}\n", w.join(","), segs[j].2));
        k += 1;
    }
    out
}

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
