//! Formant accuracy on `$KUCHIPAKU_SHARED/synthvowels` against `truth.csv`, in the README's
//! protocol (per clip the median of each formant over the frames inside the steady part).
//!
//! `cargo run --release -p kuchipaku-analysis --example eval_synth [-- --dir D] [--fixed] [--verbose]`

use kuchipaku_analysis::audio::read_audio;
use kuchipaku_analysis::formant::{FormantOptions, analyze_formants};
use std::path::PathBuf;

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    // `--dir D`: another set made the same way (`scripts/synth_vowels.py`).
    let dir = match args.iter().position(|a| a == "--dir") {
        Some(i) => PathBuf::from(args.get(i + 1).ok_or("--dir needs a folder")?),
        None => {
            PathBuf::from(std::env::var("KUCHIPAKU_SHARED").unwrap_or_else(|_| "../shared".into()))
                .join("synthvowels")
        }
    };
    let verbose = args.iter().any(|a| a == "--verbose");
    let mut opts = FormantOptions::default();
    if args.iter().any(|a| a == "--fixed") {
        opts.auto_ceiling = false;
    }
    if args.iter().any(|a| a == "--autocorr") {
        opts.method = kuchipaku_analysis::formant::LpcMethod::Autocorrelation;
    }
    // Experiment knobs: KP_CEIL, KP_NF, KP_WIN, KP_MISS, KP_BW.
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(v) = env("KP_CEIL") {
        opts.max_formant_hz = v;
    }
    if let Some(v) = env("KP_NF") {
        opts.n_formants = v;
    }
    if let Some(v) = env("KP_WIN") {
        opts.window_s = v;
    }
    if let Some(v) = env("KP_MISS") {
        opts.tracker.missing_cost = v;
    }
    if let Some(v) = env("KP_LAG") {
        opts.lag_window_hz = v;
    }
    if let Some(v) = env("KP_FASTRS") {
        opts.fast_resample = v != 0.0;
    }
    if let Some(v) = env("KP_BW") {
        opts.max_bandwidth_hz = v;
    }
    let text = std::fs::read_to_string(dir.join("truth.csv"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or(0);
    let (cf, cf0, ct0, ct1) = (col("file"), col("f0"), col("steady_t0"), col("steady_t1"));
    let cfk = [col("F1"), col("F2"), col("F3")];
    // subsets: all, <170, 170..300, >=300
    let mut errs: Vec<[Vec<f64>; 3]> = vec![
        Default::default(),
        Default::default(),
        Default::default(),
        Default::default(),
    ];
    let mut empty = 0usize;
    let mut steady_frames = 0usize;
    for line in lines {
        let r: Vec<&str> = line.split(',').collect();
        let f0: f64 = r[cf0].parse()?;
        let (t0, t1): (f64, f64) = (r[ct0].parse()?, r[ct1].parse()?);
        let audio = read_audio(&dir.join(r[cf]))?;
        let frames = analyze_formants(&audio, &opts)?;
        let sub = if f0 < 170.0 {
            1
        } else if f0 < 300.0 {
            2
        } else {
            3
        };
        let mut line_out = format!("{} f0 {f0:.0}", r[cf]);
        for k in 0..3 {
            let truth: f64 = r[cfk[k]].parse()?;
            let mut v: Vec<f64> = frames
                .iter()
                .filter(|f| f.time >= t0 && f.time <= t1)
                .filter_map(|f| f.f[k].map(f64::from))
                .collect();
            let est = median(&mut v).unwrap_or(0.0);
            let e = (est - truth).abs();
            errs[0][k].push(e);
            errs[sub][k].push(e);
            line_out += &format!("  F{} {est:.0}/{truth:.0}", k + 1);
        }
        for f in frames.iter().filter(|f| f.time >= t0 && f.time <= t1) {
            steady_frames += 1;
            if f.f[0].is_none() || f.f[1].is_none() {
                empty += 1;
                if verbose {
                    println!("empty: {} at {:.3} s", r[cf], f.time);
                }
            }
        }
        if verbose {
            println!("{line_out}");
        }
    }
    println!("| subset | n | F1 median abs err (Hz) | F2 | F3 |");
    println!("|---|---|---|---|---|");
    for (name, e) in ["all", "f0 < 170", "170 <= f0 < 300", "f0 >= 300"]
        .iter()
        .zip(errs.iter_mut())
    {
        let n = e[0].len();
        let m: Vec<f64> = e
            .iter_mut()
            .map(|v| median(v).unwrap_or(f64::NAN))
            .collect();
        println!("| {name} | {n} | {:.1} | {:.1} | {:.1} |", m[0], m[1], m[2]);
    }
    println!("steady-part frames with F1 or F2 empty: {empty} of {steady_frames}");
    Ok(())
}
