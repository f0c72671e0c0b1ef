//! Repeats `analyze_formants` on 60 s of the sample speech, for `perf record` and quick timing.
//!
//! `cargo run --release -p kuchipaku-analysis --example profile_formants [-- RUNS]`

use kuchipaku_analysis::audio::{Audio, read_audio};
use kuchipaku_analysis::formant::{FormantOptions, analyze_formants, write_formants_csv};
use std::path::Path;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample");
    let mut s = Vec::new();
    for f in ["spk1_s01.wav", "spk1_s05.wav"] {
        s.extend(read_audio(&dir.join(f))?.samples);
    }
    let one = s.clone();
    while s.len() < 60 * 16000 {
        s.extend_from_slice(&one);
    }
    s.truncate(60 * 16000);
    let audio = Audio::new(s, 16000)?;
    let opts = FormantOptions::default();
    let mut times: Vec<f64> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            let _ = analyze_formants(&audio, &opts);
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    // KP_DUMP=path writes the frames, to compare two versions of the analyser.
    if let Ok(path) = std::env::var("KP_DUMP") {
        let frames = analyze_formants(&audio, &opts)?;
        write_formants_csv(&frames, std::fs::File::create(path)?)?;
    }
    println!(
        "analyze_formants: median {:.2} ms, min {:.2} ms",
        1e3 * times[runs / 2],
        1e3 * times[0],
    );
    Ok(())
}
