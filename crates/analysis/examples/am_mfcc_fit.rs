//! Does the front end match the one the bundled model was trained with? (Needs
//! `am::binhmm` from branch h-binhmm and the corpus in /work/shared: kept out of Cargo's example
//! discovery until h-binhmm is merged; then move it to `examples/am_mfcc_fit.rs`.)
//!
//! Results (17:00 UTC, release, shared 2-core machine):
//! - Julius log check: 42 segments, mean |ours − Julius| 0.00008, worst 0.00042 (log10 per
//!   frame); total −11034.820 = Julius's AM score.
//! - 60 s of audio: 21 ms batch, 26 ms streaming.
//! - variants (vowel acc / phone acc / mean ln L(truth) / |Δ n_score|): real 48.8 / 28.7 / −62.20
//!   / 0.0001; no pre-emphasis 48.2 / 26.8 / −63.18 / 0.76; no lifter 5.0 / 10.3 / −48.79 / 6.2;
//!   raw energy 49.9 / 28.6 / −62.48 / 0.31; no CMN 50.1 / 24.6 / −69.76 / 4.0; power spectrum
//!   25.1 / 17.2 / −112.9 / 26.5; delta window 1 45.9 / 26.2 / −69.84 / 3.5; 26 channels
//!   48.8 / 29.0 / −63.81 / 0.72.
//!
//! 1. Julius's own log for spk0_s01 (zero runs stripped as Julius does, batch CMN): recompute
//!    each aligned segment's Viterbi score with our features and compare with Julius's
//!    `n_score` (log10 per frame) and its total AM score.
//! 2. On every corpus sentence, per 10 ms frame: the phone whose best state has the highest
//!    log-likelihood, frame accuracy over vowels, and the mean log-likelihood of the truth phone's
//!    best state, for the real front end and for deliberately wrong variants.
//!
//! `cargo run --release -p kuchipaku-analysis --example am_mfcc_fit`

use kuchipaku_analysis::am::binhmm;
use kuchipaku_analysis::am::mfcc::{Features, Frontend, level_gain};
use kuchipaku_analysis::am::model::{AcousticModel, AnalysisConditions, Hmm};
use kuchipaku_analysis::audio::read_audio;
use std::path::Path;
use std::time::Instant;

const CORPUS: &str = "/work/shared/corpus";

fn read_lab(path: &Path) -> Vec<(f64, f64, String)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter_map(|l| {
            let mut it = l.split_whitespace();
            Some((
                it.next()?.parse().ok()?,
                it.next()?.parse().ok()?,
                it.next()?.to_string(),
            ))
        })
        .collect()
}

/// Julius's strip_zero: runs of ≥ 16 samples equal to 0 (or −32767) removed.
fn strip_zero(x: &[f32]) -> Vec<f32> {
    let mut out = Vec::with_capacity(x.len());
    let mut run = Vec::new();
    for &v in x {
        let q = (v * 32768.0).round();
        if q == 0.0 || q == -32767.0 {
            run.push(v);
        } else {
            if run.len() < 16 {
                out.extend_from_slice(&run);
            }
            run.clear();
            out.push(v);
        }
    }
    if run.len() < 16 {
        out.extend_from_slice(&run);
    }
    out
}

/// Best path through one phone's states over frames `f0..=f1` (log10): with entry and exit
/// transitions, and inside only (first state to last state).
fn segment_score(m: &AcousticModel, h: &Hmm, f: &Features, f0: usize, f1: usize) -> (f64, f64) {
    let ns = h.states.len();
    let ln10 = std::f64::consts::LN_10;
    let b = |t: usize, j: usize| f64::from(m.states[h.states[j]].log_likelihood(f.frame(t))) / ln10;
    let a = |i: usize, j: usize| f64::from(h.trans.get(i, j)) / ln10;
    let mut v: Vec<f64> = (0..ns).map(|j| a(0, j + 1) + b(f0, j)).collect();
    let mut v_noentry: Vec<f64> = (0..ns)
        .map(|j| if j == 0 { b(f0, 0) } else { f64::NEG_INFINITY })
        .collect();
    for t in f0 + 1..=f1 {
        let step = |v: &Vec<f64>| -> Vec<f64> {
            (0..ns)
                .map(|j| {
                    (0..ns)
                        .map(|i| v[i] + a(i + 1, j + 1))
                        .fold(f64::NEG_INFINITY, f64::max)
                        + b(t, j)
                })
                .collect()
        };
        v = step(&v);
        v_noentry = step(&v_noentry);
    }
    let with = (0..ns)
        .map(|j| v[j] + a(j + 1, ns + 1))
        .fold(f64::NEG_INFINITY, f64::max);
    let without = v_noentry[ns - 1];
    (with, without)
}

/// Julius's phoneme alignment of spk0_s01 against our features: Julius's `n_score` of a segment is
/// its inner Viterbi score plus the transition into it (previous phone's exit + this one's entry;
/// none for the first), per frame, log10. Returns the mean |ours − Julius|.
fn julius_log_check(m: &AcousticModel, cond: &AnalysisConditions, verbose: bool) -> f64 {
    let log =
        std::fs::read_to_string(format!("{CORPUS}/julius/example_spk0_s01.julius.log")).unwrap();
    let segs: Vec<(usize, usize, f64, String)> = log
        .lines()
        .filter(|l| l.starts_with('['))
        .filter_map(|l| {
            let l = l.replace(['[', ']'], " ");
            let mut it = l.split_whitespace();
            Some((
                it.next()?.parse().ok()?,
                it.next()?.parse().ok()?,
                it.next()?.parse().ok()?,
                it.next()?.to_string(),
            ))
        })
        .collect();
    let audio = read_audio(Path::new(&format!("{CORPUS}/wav/spk0_s01.wav"))).unwrap();
    let x = strip_zero(&audio.samples);
    let fe = Frontend::new(cond).unwrap();
    let f = fe.batch(&x);
    if verbose {
        println!(
            "Julius log check, spk0_s01: {} samples after stripping, {} frames (Julius: 63517, 395)",
            x.len(),
            f.len()
        );
    }
    let ln10 = std::f64::consts::LN_10;
    let mut total = 0.0;
    let mut worst: f64 = 0.0;
    let mut sum_abs = 0.0;
    let mut prev_exit = 0.0;
    for (k, (f0, f1, ns, name)) in segs.iter().enumerate() {
        let h = m.hmm(name).unwrap();
        let (_, inner) = segment_score(m, h, &f, *f0, *f1);
        let ns_states = h.states.len();
        let entry = f64::from(h.trans.get(0, 1)) / ln10;
        let exit = f64::from(h.trans.get(ns_states, ns_states + 1)) / ln10;
        let ours = if k == 0 {
            inner
        } else {
            inner + entry + prev_exit
        };
        prev_exit = exit;
        let n = (f1 - f0 + 1) as f64;
        total += ours;
        let d = ours / n - ns;
        worst = worst.max(d.abs());
        sum_abs += d.abs();
        if verbose && (k < 4 || k + 2 > segs.len()) {
            println!(
                "  [{f0:4} {f1:4}] {name:5} Julius {ns:10.5}  ours {:10.5}",
                ours / n
            );
        }
    }
    if verbose {
        println!(
            "  per-segment n_score: mean |ours − Julius| {:.5}, worst {:.5} (log10 per frame), {} segments",
            sum_abs / segs.len() as f64,
            worst,
            segs.len()
        );
        println!("  total: ours {total:.3}, Julius's AM score -11034.820");
    }
    sum_abs / segs.len() as f64
}

fn is_vowel(p: &str) -> bool {
    matches!(p.trim_end_matches(':'), "a" | "i" | "u" | "e" | "o")
}

struct Score {
    frames: usize,
    vowel_frames: usize,
    vowel_ok: usize,
    all_ok: usize,
    ll_truth: f64,
}

fn evaluate(m: &AcousticModel, cond: &AnalysisConditions, gain_mode: Gain) -> Score {
    let fe = Frontend::new(cond).unwrap();
    let mut s = Score {
        frames: 0,
        vowel_frames: 0,
        vowel_ok: 0,
        all_ok: 0,
        ll_truth: 0.0,
    };
    let mut names: Vec<_> = std::fs::read_dir(format!("{CORPUS}/wav"))
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "wav").then_some(p)
        })
        .collect();
    names.sort();
    for wav in names {
        let stem = wav.file_stem().unwrap().to_string_lossy().to_string();
        let lab = read_lab(Path::new(&format!("{CORPUS}/truth/{stem}.lab")));
        let audio = read_audio(&wav).unwrap();
        let mut x = audio.samples.clone();
        let g = match gain_mode {
            Gain::None => 1.0,
            Gain::Fixed(g) => g,
            Gain::Normalised => level_gain(&x),
            Gain::Stream => 1.0,
        };
        x.iter_mut().for_each(|v| *v *= g);
        let f = if matches!(gain_mode, Gain::Stream) {
            let mut st = fe.stream();
            let mut f = Features::new(fe.dim());
            for c in x.chunks(1600) {
                f.append(&st.push(c));
            }
            f.append(&st.finish());
            f
        } else {
            fe.batch(&x)
        };
        for t in 0..f.len() {
            let c = fe.frame_centre_s(t);
            let Some((_, _, truth)) = lab.iter().find(|(a, b, _)| *a <= c && c < *b) else {
                continue;
            };
            let v = f.frame(t);
            let mut best = (f32::NEG_INFINITY, "");
            let mut truth_ll = f32::NEG_INFINITY;
            for h in &m.hmms {
                let ll = h
                    .states
                    .iter()
                    .map(|&i| m.states[i].log_likelihood(v))
                    .fold(f32::NEG_INFINITY, f32::max);
                if ll > best.0 {
                    best = (ll, h.name.as_str());
                }
                if h.name == *truth {
                    truth_ll = ll;
                }
            }
            s.frames += 1;
            s.ll_truth += f64::from(truth_ll);
            let short = |p: &str| p.trim_end_matches(':').to_string();
            if best.1 == truth {
                s.all_ok += 1;
            }
            if is_vowel(truth) {
                s.vowel_frames += 1;
                if short(best.1) == short(truth) {
                    s.vowel_ok += 1;
                }
            }
        }
    }
    s
}

#[derive(Clone, Copy)]
enum Gain {
    None,
    Fixed(f32),
    Normalised,
    Stream,
}

fn main() {
    let m = binhmm::load(Path::new("assets/models/hmmdefs_monof_mix16_gid.binhmm")).unwrap();
    let cond = m.conditions.clone();
    println!("model conditions: {cond:?}");
    assert_eq!(
        cond,
        AnalysisConditions::default(),
        "model header = Julius defaults"
    );
    julius_log_check(&m, &cond, true);

    // Speed: 60 s of corpus speech.
    let fe = Frontend::new(&cond).unwrap();
    let mut long = Vec::new();
    for i in 0..20 {
        let a = read_audio(Path::new(&format!(
            "{CORPUS}/wav/spk{}_s0{}.wav",
            i % 4,
            1 + i % 9
        )))
        .unwrap();
        long.extend(a.samples);
    }
    long.truncate(60 * 16000);
    let mut dt = std::time::Duration::MAX;
    let mut f = Features::new(25);
    for _ in 0..5 {
        let t0 = Instant::now();
        f = fe.batch(&long);
        dt = dt.min(t0.elapsed());
    }
    let t0 = Instant::now();
    let st = fe.statics(&long);
    println!(
        "  statics alone: {} frames in {:.1} ms",
        st.len(),
        t0.elapsed().as_secs_f64() * 1e3
    );
    println!(
        "speed: {} s of audio → {} frames in {:.1} ms",
        long.len() / 16000,
        f.len(),
        dt.as_secs_f64() * 1e3
    );
    let t0 = Instant::now();
    let mut st = fe.stream();
    let mut n = 0;
    for c in long.chunks(1600) {
        n += st.push(c).len();
    }
    n += st.finish().len();
    println!(
        "stream: {n} frames in {:.1} ms",
        t0.elapsed().as_secs_f64() * 1e3
    );

    // The corpus cepstral mean (level-normalised), the stream's default CMN prior.
    let mut means: Vec<Vec<f32>> = Vec::new();
    for e in std::fs::read_dir(format!("{CORPUS}/wav")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "wav") {
            let a = read_audio(&p).unwrap();
            let g = level_gain(&a.samples);
            let x: Vec<f32> = a.samples.iter().map(|v| v * g).collect();
            means.push(fe.cepstral_mean(&x));
        }
    }
    let k = means.len() as f32;
    let avg: Vec<f32> = (0..12)
        .map(|d| means.iter().map(|m| m[d]).sum::<f32>() / k)
        .collect();
    let sd: Vec<f32> = (0..12)
        .map(|d| (means.iter().map(|m| (m[d] - avg[d]).powi(2)).sum::<f32>() / k).sqrt())
        .collect();
    println!("corpus cepstral mean ({} files): {avg:?}", means.len());
    println!("  spread (sd over files): {sd:?}");

    // Level dependence: features at a lower level vs at the corpus level, speech vs pauses.
    println!("level dependence (mean |Δ| over c1..c12 after CMN, and over Δc, ΔE), corpus files:");
    for gain in [0.5f32, 0.1, 0.01, 0.001, 1e-4] {
        let (mut ds, mut ns, mut dq, mut nq, mut dd, mut nd) =
            (0f64, 0usize, 0f64, 0usize, 0f64, 0usize);
        for i in 0..16 {
            let stem = format!(
                "spk{}_s{:02}",
                i % 4,
                [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 17, 22][i]
            );
            let a = read_audio(Path::new(&format!("{CORPUS}/wav/{stem}.wav"))).unwrap();
            let lab = read_lab(Path::new(&format!("{CORPUS}/truth/{stem}.lab")));
            let q: Vec<f32> = a.samples.iter().map(|v| v * gain).collect();
            let (f1, f2) = if std::env::var_os("STATICS").is_some() {
                (fe.statics(&a.samples), fe.statics(&q))
            } else {
                (fe.batch(&a.samples), fe.batch(&q))
            };
            for t in 0..f1.len() {
                let c = fe.frame_centre_s(t);
                let sil = lab
                    .iter()
                    .find(|(a, b, _)| *a <= c && c < *b)
                    .is_none_or(|(_, _, p)| p.starts_with("sil") || p == "sp");
                let d: f64 = (0..12)
                    .map(|d| f64::from((f1.frame(t)[d] - f2.frame(t)[d]).abs()))
                    .sum::<f64>()
                    / 12.0;
                let e: f64 = (12..f1.dim)
                    .map(|d| f64::from((f1.frame(t)[d] - f2.frame(t)[d]).abs()))
                    .sum::<f64>()
                    / (f1.dim - 12) as f64;
                if sil {
                    dq += d;
                    nq += 1;
                } else {
                    ds += d;
                    ns += 1;
                    dd += e;
                    nd += 1;
                }
            }
        }
        println!(
            "  gain {gain:>7}: speech frames {:.4}, pause frames {:.4}; deltas in speech {:.4}",
            ds / ns as f64,
            dq / nq as f64,
            dd / nd as f64
        );
    }

    // Streaming vs batch on the corpus: CMN dims by time since the start of each file.
    let mut by_sec = [(0f64, 0usize); 7];
    for e in std::fs::read_dir(format!("{CORPUS}/wav")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "wav") {
            continue;
        }
        let a = read_audio(&p).unwrap();
        let b = fe.batch(&a.samples);
        let mut st = fe.stream();
        let mut g = st.push(&a.samples);
        g.append(&st.finish());
        for t in 0..b.len() {
            let sec = (t / 100).min(6);
            for d in 0..12 {
                by_sec[sec].0 += f64::from((g.frame(t)[d] - b.frame(t)[d]).abs());
            }
            by_sec[sec].1 += 12;
            assert_eq!(&g.frame(t)[12..], &b.frame(t)[12..]);
        }
    }
    let v: Vec<String> = by_sec
        .iter()
        .map(|(s, n)| format!("{:.3}", s / (*n).max(1) as f64))
        .collect();
    println!("stream − batch, mean |Δ| over c1..c12 in second 1, 2, …: {v:?} (deltas identical)");

    let mut variants: Vec<(&str, AnalysisConditions, Gain)> =
        vec![("real front end", cond.clone(), Gain::None)];
    let mut c = cond.clone();
    c.preemph = 0.0;
    variants.push(("no pre-emphasis", c, Gain::None));
    let mut c = cond.clone();
    c.lifter = 0;
    variants.push(("no lifter", c, Gain::None));
    let mut c = cond.clone();
    c.raw_energy = true;
    variants.push(("raw energy (before window)", c, Gain::None));
    let mut c = cond.clone();
    c.kind.cmn = false;
    variants.push(("no CMN", c, Gain::None));
    let mut c = cond.clone();
    c.use_power = true;
    variants.push(("power spectrum", c, Gain::None));
    let mut c = cond.clone();
    c.delta_window = 1;
    variants.push(("delta window 1", c, Gain::None));
    let mut c = cond.clone();
    c.fbank = 26;
    variants.push(("26 channels", c, Gain::None));
    variants.push((
        "real, level ×0.01 (−40 dB)",
        cond.clone(),
        Gain::Fixed(0.01),
    ));
    variants.push((
        "real, level ×0.001 (−60 dB)",
        cond.clone(),
        Gain::Fixed(0.001),
    ));
    variants.push(("real, level_gain", cond.clone(), Gain::Normalised));
    variants.push(("real, streaming (MAP-CMN)", cond.clone(), Gain::Stream));
    println!(
        "{:32} {:>8} {:>10} {:>10} {:>16} {:>14}",
        "variant", "frames", "vowel acc", "phone acc", "mean ln L(truth)", "|Δ n_score|"
    );
    for (name, c, g) in variants {
        let s = evaluate(&m, &c, g);
        let jl = if matches!(g, Gain::None) {
            julius_log_check(&m, &c, false)
        } else {
            f64::NAN
        };
        println!(
            "{name:32} {:>8} {:>9.1}% {:>9.1}% {:>16.2} {:>14.4}",
            s.frames,
            100.0 * s.vowel_ok as f64 / s.vowel_frames as f64,
            100.0 * s.all_ok as f64 / s.frames as f64,
            s.ll_truth / s.frames as f64,
            jl
        );
    }
}
