//! The lip-sync scorer of `shared/tools/score_lipsync.py`, ported (its docstring is the
//! reference), shared by the corpus tests: only frames whose centre lies in the central 60 % of
//! a truth segment count; a vowel frame is right when argmax(a..o) is the truth vowel **and**
//! sum(a..o) ≥ 0.2; a frame is closed when max(a..o) < 0.25; frames the prediction does not
//! cover count as wrong for every metric.
#![allow(dead_code)]

use kuchipaku_analysis::Track;
use std::path::{Path, PathBuf};

pub const VOWELS: [&str; 5] = ["a", "i", "u", "e", "o"];
pub const CENTRAL: f64 = 0.6;
pub const OPEN_SUM: f64 = 0.2;
pub const CLOSED_MAX: f64 = 0.25;

pub fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/corpus")
}

/// `read_lab` of the scorer: "start end phone" lines, seconds.
pub fn read_lab(path: &Path) -> Vec<(f64, f64, String)> {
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
pub enum Class {
    Vowel(usize),
    Closure,
    Silence,
}

/// `seg_class` of the scorer.
pub fn seg_class(p: &str) -> Option<Class> {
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
pub struct Acc {
    /// conf[truth][predicted]: a i u e o, 5 = '-' (sum < 0.2), 6 = missing.
    pub conf: [[usize; 7]; 5],
    pub vow_closed: usize,
    pub clo: [usize; 2],
    pub sil: [usize; 2],
    pub missing: usize,
}

impl Acc {
    pub fn add(&mut self, o: &Acc) {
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
    pub fn vowel_frames(&self) -> usize {
        self.conf.iter().flatten().sum()
    }
    pub fn vowel(&self) -> f64 {
        let ok: usize = (0..5).map(|v| self.conf[v][v]).sum();
        100.0 * ok as f64 / self.vowel_frames() as f64
    }
    pub fn closure(&self) -> f64 {
        100.0 * self.clo[0] as f64 / self.clo[1] as f64
    }
    pub fn false_closed(&self) -> f64 {
        100.0 * self.vow_closed as f64 / self.vowel_frames() as f64
    }
    pub fn silence(&self) -> f64 {
        100.0 * self.sil[0] as f64 / self.sil[1] as f64
    }
    pub fn show(&self) -> String {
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
pub fn read_pred(csv: &str) -> (Vec<f64>, Vec<[f64; 5]>) {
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
pub fn arange(a: f64, b: f64, step: f64) -> Vec<f64> {
    let n = ((b - a) / step).ceil();
    if n.is_nan() || n <= 0.0 {
        return Vec::new();
    }
    (0..n as usize).map(|k| a + k as f64 * step).collect()
}

/// `fill_missing` of the scorer: NaN frames where the prediction does not cover `[0, t_end)`.
pub fn fill_missing(t: &mut Vec<f64>, w: &mut Vec<[f64; 5]>, t_end: f64, dt_default: f64) -> usize {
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
pub fn score_csv(truth: &[(f64, f64, String)], csv: &str, fps: f64) -> Acc {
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

pub fn csv_of(track: &Track) -> String {
    let mut out = Vec::new();
    track.write_csv(&mut out).expect("csv to memory");
    String::from_utf8(out).expect("utf8")
}

/// `lab_to_csv.py` (consonant policy `next`): the labels drawn as steps, as CSV text.
pub fn steps_csv(segs: &[(f64, f64, String)], fps: f64) -> String {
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
