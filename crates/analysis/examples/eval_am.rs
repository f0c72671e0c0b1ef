//! The built-in aligner on a corpus: boundaries against the truth labels and against Julius's own
//! output with the same model (`julius/nostrip`), and the time it takes.
//!
//! `cargo run --release -p kuchipaku-analysis --example eval_am [-- CORPUS_DIR] [--offset-ms X] [--no-vtln] [--dereverb]`
//! (default corpus: `tests/corpus` of this repository).
//!
//! Boundaries are the ends of every segment but the last, compared where both label sequences
//! agree (Julius and the truth share the transcript's phones; the aligner's optional pauses may
//! differ, so sequences are matched phone by phone).

use kuchipaku_analysis::align::{Alignment, boundary_differences, read_alignment};
use kuchipaku_analysis::am::aligner::{AlignOptions, AlignWord, align_features};
use kuchipaku_analysis::am::{binhmm, kana, recognize};
use kuchipaku_analysis::audio::read_audio;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn labels(path: &Path) -> Alignment {
    read_alignment(path, None).unwrap_or_else(|e| panic!("{e}"))
}

fn stats(name: &str, d: &[f64]) {
    let mut a: Vec<f64> = d.iter().map(|x| x.abs() * 1000.0).collect();
    a.sort_by(f64::total_cmp);
    let n = a.len().max(1) as f64;
    let within = |ms: f64| 100.0 * a.iter().filter(|x| **x <= ms + 1e-6).count() as f64 / n;
    println!(
        "| {name} | {} | {:.1} | {:.1} | {:+.1} | {:.1} % | {:.1} % | {:.1} % |",
        a.len(),
        a.iter().sum::<f64>() / n,
        a.get(a.len() / 2).copied().unwrap_or(0.0),
        d.iter().sum::<f64>() * 1000.0 / n,
        within(10.0),
        within(20.0),
        within(50.0),
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut corpus = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/corpus"));
    let mut opts = AlignOptions::default();
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--offset-ms" => {
                i += 1;
                opts.offset_ms = args[i].parse()?;
            }
            "--no-vtln" => opts.vtln = false,
            "--dereverb" => opts.dereverb = true,
            "--pause-penalty" => {
                i += 1;
                opts.pause_penalty = args[i].parse()?;
            }
            a => corpus = PathBuf::from(a),
        }
        i += 1;
    }
    let model = binhmm::bundled()?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(corpus.join("wav"))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "wav"))
        .collect();
    files.sort();
    let (mut vs_truth, mut vs_julius) = (Vec::new(), Vec::new());
    let mut per_spk: std::collections::BTreeMap<String, (Vec<f64>, Vec<f64>)> = Default::default();
    let mut worst: Vec<(f64, String)> = Vec::new();
    let mut seconds = 0.0;
    let mut audio_s = 0.0;
    for wav in &files {
        let stem = wav
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        let Ok(text) = std::fs::read_to_string(wav.with_extension("txt")) else {
            continue;
        };
        let audio = read_audio(wav)?;
        audio_s += audio.duration_s();
        let t0 = Instant::now();
        let tr = kana::parse(&text, &stem)?;
        let words: Vec<AlignWord> = tr
            .words
            .iter()
            .map(|w| AlignWord {
                phones: w.phones.clone(),
                pause_before: w.pause_before(),
            })
            .collect();
        // As `kuchipaku align` does: level-normalised, warped to the voice (`--no-vtln`
        // turns the warp off, which is what Julius computes; `--dereverb` as `align --dereverb`).
        let feats = recognize::features(model, &audio, opts.vtln, opts.dereverb)?;
        let al = align_features(
            model,
            &feats.data,
            feats.dim,
            audio.duration_s(),
            &words,
            &opts,
            &stem,
        )?;
        seconds += t0.elapsed().as_secs_f64();
        let ours = al.to_alignment();
        let truth = labels(&corpus.join("truth").join(format!("{stem}.lab")));
        let jul = labels(&corpus.join("julius/nostrip").join(format!("{stem}.lab")));
        let dt = boundary_differences(&ours, &truth);
        // Julius's times carry its +12.5 ms convention; ours are offset by `offset_ms`.
        let dj: Vec<f64> = boundary_differences(&ours, &jul)
            .into_iter()
            .map(|d| d + (12.5 - opts.offset_ms) / 1000.0)
            .collect();
        let far = dj.iter().filter(|d| d.abs() > 0.0101).count() as f64 / dj.len().max(1) as f64;
        worst.push((far, stem.clone()));
        let spk = stem.split('_').next().unwrap_or("").to_string();
        let e = per_spk.entry(spk).or_default();
        e.0.extend(&dt);
        e.1.extend(&dj);
        vs_truth.extend(dt);
        vs_julius.extend(dj);
        for w in &al.warnings {
            eprintln!("warning: {w}");
        }
    }
    println!("| set | n | mean abs ms | median abs | mean signed | ≤10 ms | ≤20 ms | ≤50 ms |");
    println!("|---|---|---|---|---|---|---|---|");
    stats("vs truth, all", &vs_truth);
    for (s, (t, _)) in &per_spk {
        stats(&format!("vs truth, {s}"), t);
    }
    stats("vs Julius nostrip (kit time convention)", &vs_julius);
    for (s, (_, j)) in &per_spk {
        stats(&format!("vs Julius, {s}"), j);
    }
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    println!("worst sentences vs Julius (share of boundaries > 10 ms):");
    for (f, s) in worst.iter().take(6) {
        println!("  {s}: {:.1} %", f * 100.0);
    }
    println!(
        "aligned {audio_s:.1} s of audio in {seconds:.3} s ({:.0}× real time, one core)",
        audio_s / seconds
    );
    Ok(())
}
