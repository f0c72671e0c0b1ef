//! Whole-corpus measurements of the timing model (not part of the default run).
//!
//! `KUCHIPAKU_SHARED=/work/shared cargo test -p kuchipaku-analysis --release --test corpus_eval -- --ignored --nocapture`
//!
//! Metrics, on frames whose centre lies in the central 60 % of a truth segment, at 100 fps with
//! the default timing options: vowel frames whose argmax among a i u e o is the truth vowel, and
//! m/b/p frames that are closed (max of a..o < 0.25).

use kuchipaku_analysis::align::{Alignment, read_alignment};
use kuchipaku_analysis::julius::{
    JULIUS_LATE_BIAS_MS, correct_late_bias, find_zero_runs, read_i16, repair_zero_strip,
    runs_from_log,
};
use kuchipaku_analysis::keyframes::reduce;
use kuchipaku_analysis::timing::{TimingOptions, track_from_alignment};
use kuchipaku_analysis::{CLOSED, Track};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn shared() -> Option<PathBuf> {
    std::env::var_os("KUCHIPAKU_SHARED").map(PathBuf::from)
}

fn vowel_of(p: &str) -> Option<usize> {
    match p.trim_end_matches(':') {
        "a" => Some(0),
        "i" => Some(1),
        "u" => Some(2),
        "e" => Some(3),
        "o" => Some(4),
        _ => None,
    }
}

fn is_closure(p: &str) -> bool {
    matches!(p, "m" | "my" | "b" | "by" | "p" | "py")
}

#[derive(Default, Clone, Copy)]
struct Score {
    vowel_ok: usize,
    vowel_n: usize,
    closed_ok: usize,
    closed_n: usize,
}

impl Score {
    fn add(&mut self, o: Score) {
        self.vowel_ok += o.vowel_ok;
        self.vowel_n += o.vowel_n;
        self.closed_ok += o.closed_ok;
        self.closed_n += o.closed_n;
    }
    fn show(&self) -> String {
        format!(
            "vowel {:6.2} % ({}/{})  closed {:6.2} % ({}/{})",
            100.0 * self.vowel_ok as f64 / self.vowel_n.max(1) as f64,
            self.vowel_ok,
            self.vowel_n,
            100.0 * self.closed_ok as f64 / self.closed_n.max(1) as f64,
            self.closed_ok,
            self.closed_n
        )
    }
}

fn score(track: &Track, truth: &Alignment) -> Score {
    let mut s = Score::default();
    let ci = track.shape_index(CLOSED).expect("closed column");
    for seg in &truth.segments {
        let l = seg.end - seg.start;
        let (a, b) = (seg.start + 0.2 * l, seg.end - 0.2 * l);
        let v = vowel_of(&seg.phone);
        let c = is_closure(&seg.phone);
        if v.is_none() && !c {
            continue;
        }
        for n in 0..track.len() {
            let t = track.time(n);
            if t < a || t > b {
                continue;
            }
            let row = &track.weights[n];
            let _ = ci;
            if let Some(v) = v {
                let arg = (0..5)
                    .max_by(|&x, &y| row[x].total_cmp(&row[y]))
                    .expect("five vowels");
                s.vowel_n += 1;
                s.vowel_ok += usize::from(arg == v && row[v] > 0.0);
            }
            if c {
                s.closed_n += 1;
                s.closed_ok += usize::from(row[..5].iter().all(|&w| w < 0.25));
            }
        }
    }
    s
}

fn run(al: &Alignment, duration: f64, fps: f64) -> Track {
    let opts = TimingOptions {
        fps,
        ..TimingOptions::default()
    };
    track_from_alignment(al, None, duration, &opts).expect("timing")
}

#[test]
#[ignore = "reads the shared corpus (set KUCHIPAKU_SHARED)"]
fn corpus_metrics() {
    let Some(root) = shared() else {
        eprintln!("KUCHIPAKU_SHARED not set: skipped");
        return;
    };
    let corpus = root.join("corpus");
    let mut names: Vec<String> = std::fs::read_dir(corpus.join("truth"))
        .expect("truth dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".lab") && !n.ends_with(".ojt.lab"))
        .map(|n| n.trim_end_matches(".lab").to_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), 64);
    let conds = [
        "truth",
        "julius face value",
        "julius repaired",
        "repaired + bias",
    ];
    let mut per: BTreeMap<(String, usize), Score> = BTreeMap::new();
    let mut keys_total = 0usize;
    let mut secs_total = 0.0;
    let mut max_err = 0.0f32;
    let mut greedy_total = 0usize;
    let mut keys05 = 0usize;
    // Signed boundary error (alignment − truth) per condition: sum, sum of |·|, count.
    let mut bound = [(0.0f64, 0.0f64, 0usize); 4];
    for name in &names {
        let spk = name[..4].to_owned();
        let wav = corpus.join("wav").join(format!("{name}.wav"));
        let (samples, sr) = read_i16(&wav).expect("wav");
        let duration = samples.len() as f64 / f64::from(sr);
        let truth =
            read_alignment(&corpus.join("truth").join(format!("{name}.lab")), None).expect("truth");
        let jul = read_alignment(
            &corpus.join("julius/default").join(format!("{name}.lab")),
            None,
        )
        .expect("julius");
        let mut rep = jul.clone();
        repair_zero_strip(&mut rep, &samples, sr);
        let mut bias = rep.clone();
        correct_late_bias(&mut bias, JULIUS_LATE_BIAS_MS);
        for (k, al) in [&truth, &jul, &rep, &bias].into_iter().enumerate() {
            if al.segments.len() == truth.segments.len() {
                for (a, b) in al.segments.iter().zip(&truth.segments).skip(1) {
                    let d = a.start - b.start;
                    bound[k].0 += d;
                    bound[k].1 += d.abs();
                    bound[k].2 += 1;
                }
            }
            let tr = run(al, duration, 100.0);
            let sc = score(&tr, &truth);
            per.entry((spk.clone(), k)).or_default().add(sc);
            per.entry(("all".into(), k)).or_default().add(sc);
        }
        // Keyframes at 30 fps from the truth alignment.
        let t30 = run(&truth, duration, 30.0);
        let kf = reduce(&t30, 0.02);
        let dev = kf.max_deviation(&t30);
        assert!(dev <= 0.02, "{name}: {dev}");
        max_err = max_err.max(dev);
        keys_total += kf.frames.len();
        greedy_total += kuchipaku_analysis::keyframes::reduce_greedy(&t30, 0.02)
            .frames
            .len();
        keys05 += reduce(&t30, 0.05).frames.len();
        secs_total += duration;
    }
    for (k, c) in conds.iter().enumerate() {
        let (sum, abs, n) = bound[k];
        println!(
            "== {c}  (boundaries: mean signed {:+.1} ms, mean abs {:.1} ms, n = {n})",
            1000.0 * sum / n.max(1) as f64,
            1000.0 * abs / n.max(1) as f64
        );
        for spk in ["spk0", "spk1", "spk2", "spk3", "all"] {
            println!("  {spk}: {}", per[&(spk.to_owned(), k)].show());
        }
    }
    println!(
        "keyframes @30 fps, max_error 0.02: {:.2} keys/s (joint over 6 shapes), max deviation {max_err:.4}",
        keys_total as f64 / secs_total
    );
    println!(
        "  greedy at 0.02: {:.2} keys/s; DP at 0.05: {:.2} keys/s (animation at 30 frames/s)",
        greedy_total as f64 / secs_total,
        keys05 as f64 / secs_total
    );
    let truth_all = per[&("all".to_owned(), 0)];
    assert!(truth_all.vowel_ok as f64 >= 0.98 * truth_all.vowel_n as f64);
    assert!(truth_all.closed_ok as f64 >= 0.98 * truth_all.closed_n as f64);
}

fn quirk(root: &Path, case: &str) {
    let dir = root.join("corpus/quirks").join(case);
    let (samples, sr) = read_i16(&dir.join(format!("{case}.wav"))).expect("wav");
    let duration = samples.len() as f64 / f64::from(sr);
    let truth = read_alignment(&dir.join(format!("{case}.truth.lab")), None).expect("truth");
    let jul =
        read_alignment(&dir.join(format!("{case}.julius_default.lab")), None).expect("julius");
    // The runs found in the audio are exactly the ones Julius says it stripped.
    let msgs = std::fs::read_to_string(dir.join(format!("{case}.julius_default.messages.txt")))
        .expect("messages");
    assert_eq!(find_zero_runs(&samples), runs_from_log(&msgs), "{case}");
    let mut rep = jul.clone();
    let report = repair_zero_strip(&mut rep, &samples, sr);
    let face = score(&run(&jul, duration, 100.0), &truth);
    let fixed = score(&run(&rep, duration, 100.0), &truth);
    let mean_err = |al: &Alignment| {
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
    assert!(fixed.vowel_ok >= face.vowel_ok && fixed.closed_ok >= face.closed_ok);
}

#[test]
#[ignore = "reads the shared corpus (set KUCHIPAKU_SHARED)"]
fn quirk_cases_repaired() {
    let Some(root) = shared() else {
        return;
    };
    let log = std::fs::read_to_string(root.join("corpus/julius/example_spk0_s01.julius.log"))
        .expect("log");
    let (samples, _) = read_i16(&root.join("corpus/wav/spk0_s01.wav")).expect("wav");
    assert_eq!(find_zero_runs(&samples), runs_from_log(&log));
    quirk(&root, "zeros_head_1s");
    quirk(&root, "zeros_mid_500ms_in_pause");
}

/// The same metrics through the whole pipeline: acoustic analysis informing openness.
#[test]
#[ignore = "reads the shared corpus (set KUCHIPAKU_SHARED)"]
fn corpus_metrics_with_acoustics() {
    use kuchipaku_analysis::pipeline::{AnalyzeOptions, analyze};
    let Some(root) = shared() else {
        return;
    };
    let corpus = root.join("corpus");
    let mut per: BTreeMap<(String, usize), Score> = BTreeMap::new();
    for spk in 0..4 {
        for s in [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 17, 22] {
            let name = format!("spk{spk}_s{s:02}");
            let wav = corpus.join("wav").join(format!("{name}.wav"));
            let truth_path = corpus.join("truth").join(format!("{name}.lab"));
            let truth = read_alignment(&truth_path, None).expect("truth");
            let conds = [
                (truth_path.clone(), false),
                (
                    corpus.join("julius/default").join(format!("{name}.lab")),
                    false,
                ),
                (
                    corpus.join("julius/default").join(format!("{name}.lab")),
                    true,
                ),
            ];
            for (k, (al, fix)) in conds.into_iter().enumerate() {
                let opts = AnalyzeOptions {
                    fps: 100.0,
                    alignment: Some(al),
                    julius_fix: fix,
                    ..AnalyzeOptions::default()
                };
                let tr = analyze(&wav, &opts).expect("analyze");
                let sc = score(&tr, &truth);
                per.entry((format!("spk{spk}"), k)).or_default().add(sc);
                per.entry(("all".into(), k)).or_default().add(sc);
            }
        }
    }
    for (k, c) in ["truth", "julius face value", "julius --julius-fix"]
        .iter()
        .enumerate()
    {
        println!("== with acoustics: {c}");
        for spk in ["spk0", "spk1", "spk2", "spk3", "all"] {
            println!("  {spk}: {}", per[&(spk.to_owned(), k)].show());
        }
    }
    let t = per[&("all".to_owned(), 0)];
    assert!(t.vowel_ok as f64 >= 0.98 * t.vowel_n as f64);
    assert!(t.closed_ok as f64 >= 0.98 * t.closed_n as f64);
}
