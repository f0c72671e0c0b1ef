//! The acoustic metrics on `$KUCHIPAKU_SHARED/corpus`: each speaker calibrated with its own
//! five short vowels, every sentence analysed at 100 fps with default options, no alignment.
//!
//! `cargo run --release -p kuchipaku-analysis --example eval_corpus [-- spk0 spk1] [--confusion]`
//!
//! * vowel: frames in the centre 60 % of each vowel segment (`a:` counts as `a`) whose argmax
//!   among a i u e o is right and whose sum is ≥ 0.2;
//! * closure: frames in the centre 60 % of m b p my by py with max(a…o) < 0.25;
//! * wrongly closed: vowel frames with max(a…o) < 0.25.

use kuchipaku_analysis::acoustic::{AcousticOptions, analyze_acoustic};
use kuchipaku_analysis::audio::read_audio;
use kuchipaku_analysis::calibration::Calibration;
use std::path::PathBuf;

#[derive(Default, Clone, Copy)]
struct Counts {
    vowel: usize,
    vowel_ok: usize,
    vowel_closed: usize,
    closure: usize,
    closure_ok: usize,
    confusion: [[usize; 6]; 5],
}

impl Counts {
    fn add(&mut self, o: &Counts) {
        self.vowel += o.vowel;
        self.vowel_ok += o.vowel_ok;
        self.vowel_closed += o.vowel_closed;
        self.closure += o.closure;
        self.closure_ok += o.closure_ok;
        for i in 0..5 {
            for j in 0..6 {
                self.confusion[i][j] += o.confusion[i][j];
            }
        }
    }
    fn row(&self, name: &str) -> String {
        let pct = |a: usize, b: usize| 100.0 * a as f64 / b.max(1) as f64;
        format!(
            "| {name} | {} | {:.1} % | {} | {:.1} % | {:.1} % |",
            self.vowel,
            pct(self.vowel_ok, self.vowel),
            self.closure,
            pct(self.closure_ok, self.closure),
            pct(self.vowel_closed, self.vowel)
        )
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let shared =
        PathBuf::from(std::env::var("KUCHIPAKU_SHARED").unwrap_or_else(|_| "/work/shared".into()));
    let corpus = shared.join("corpus");
    let args: Vec<String> = std::env::args().skip(1).collect();
    let confusion = args.iter().any(|a| a == "--confusion");
    // `--fps N` measures at another frame rate (the numbers are at 100).
    let fps: f64 = args
        .iter()
        .position(|a| a == "--fps")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(100.0);
    let mut speakers: Vec<String> = args
        .iter()
        .filter(|a| a.starts_with("spk"))
        .cloned()
        .collect();
    if speakers.is_empty() {
        speakers = (0..4).map(|i| format!("spk{i}")).collect();
    }
    let vowels = ["a", "i", "u", "e", "o"];
    let closures = ["m", "b", "p", "my", "by", "py"];
    let mut total = Counts::default();
    let mut rows = Vec::new();
    for spk in &speakers {
        let p: Vec<PathBuf> = vowels
            .iter()
            .map(|v| corpus.join(format!("calib/{spk}_vowel_{v}.wav")))
            .collect();
        let cal = Calibration::from_recordings([&p[0], &p[1], &p[2], &p[3], &p[4]])?;
        let mut opts = AcousticOptions {
            fps,
            calibration: Some(cal),
            ..AcousticOptions::default()
        };
        // Experiment knobs (development only): KP_BIAS, KP_DECAY.
        let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f32>().ok());
        if let Some(v) = env("KP_BIAS") {
            opts.closure.bias = v;
        }
        if let Some(v) = env("KP_DECAY") {
            opts.closure.level_decay_db_per_s = v;
        }
        let mut c = Counts::default();
        let mut names: Vec<PathBuf> = std::fs::read_dir(corpus.join("wav"))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.extension().is_some_and(|e| e == "wav")
                    && p.file_stem()
                        .is_some_and(|s| s.to_string_lossy().starts_with(&format!("{spk}_")))
            })
            .collect();
        names.sort();
        for wav in names {
            let stem = wav
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let lab = std::fs::read_to_string(corpus.join(format!("truth/{stem}.lab")))?;
            let track = analyze_acoustic(&read_audio(&wav)?, &opts)?;
            for line in lab.lines() {
                let f: Vec<&str> = line.split_whitespace().collect();
                if f.len() < 3 {
                    continue;
                }
                let (s, e): (f64, f64) = (f[0].parse()?, f[1].parse()?);
                let ph = f[2].trim_end_matches(':');
                let (lo, hi) = (s + 0.2 * (e - s), e - 0.2 * (e - s));
                let vi = vowels.iter().position(|v| *v == ph);
                let is_closure = closures.contains(&ph);
                if vi.is_none() && !is_closure {
                    continue;
                }
                for n in 0..track.len() {
                    let t = track.time(n);
                    if t < lo || t > hi {
                        continue;
                    }
                    let w = &track.weights[n][..5];
                    let max = w.iter().copied().fold(0.0f32, f32::max);
                    let arg = w
                        .iter()
                        .enumerate()
                        .fold(0, |b, (i, v)| if *v > w[b] { i } else { b });
                    let sum: f32 = w.iter().sum();
                    if let Some(v) = vi {
                        c.vowel += 1;
                        if arg == v && sum >= 0.2 {
                            c.vowel_ok += 1;
                        }
                        if max < 0.25 {
                            c.vowel_closed += 1;
                            c.confusion[v][5] += 1;
                        } else {
                            c.confusion[v][arg] += 1;
                        }
                    } else {
                        c.closure += 1;
                        if max < 0.25 {
                            c.closure_ok += 1;
                        }
                    }
                }
            }
        }
        rows.push(c.row(spk));
        if confusion {
            for (v, r) in vowels.iter().zip(&c.confusion) {
                rows.push(format!("    {v}: {r:?} (a i u e o closed)"));
            }
        }
        total.add(&c);
    }
    println!(
        "| speaker | vowel frames | right vowel (≥ 85 %) | closure frames | closed (≥ 70 %) | vowel wrongly closed (≤ 5 %) |"
    );
    println!("|---|---|---|---|---|---|");
    for r in rows {
        println!("{r}");
    }
    println!("{}", total.row("all"));
    Ok(())
}
