//! Side-by-side speed: kuchipaku `formants` (10 ms step) and `analyze` (60 fps) against Praat's
//! `To Formant (burg)` through parselmouth (`pip install praat-parselmouth`), on the same 60 s of
//! speech, one core each. Prints × real time (median of 5 runs).
//!
//! `cargo run --release -p kuchipaku-analysis --example bench_vs_praat [-- FILE.wav ...]`
//! (the files are concatenated and repeated or cut to 60 s; default: the bundled sentences)

use kuchipaku_analysis::acoustic::{AcousticOptions, analyze_acoustic};
use kuchipaku_analysis::audio::{Audio, read_audio};
use kuchipaku_analysis::formant::{FormantOptions, analyze_formants};
use std::path::Path;
use std::time::Instant;

const PRAAT: &str = r#"
import sys, time, parselmouth
s = parselmouth.Sound(sys.argv[1])
runs = []
for _ in range(5):
    t = time.perf_counter()
    s.to_formant_burg(time_step=0.01, max_number_of_formants=5, maximum_formant=5500, window_length=0.025, pre_emphasis_from=50)
    runs.append(time.perf_counter() - t)
runs.sort()
print(runs[2])
"#;

fn median_time(mut f: impl FnMut()) -> f64 {
    let mut v: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample");
    let mut s = Vec::new();
    // `-- FILE.wav ...`: your own speech (16 kHz mono is read as is), else the bundled sentences.
    let files: Vec<std::path::PathBuf> = match std::env::args().skip(1).collect::<Vec<_>>() {
        a if a.is_empty() => ["spk1_s01.wav", "spk1_s05.wav"]
            .iter()
            .map(|f| dir.join(f))
            .collect(),
        a => a.into_iter().map(Into::into).collect(),
    };
    for f in &files {
        s.extend(read_audio(f)?.resampled(16000)?.samples);
    }
    let one = s.clone();
    while s.len() < 60 * 16000 {
        s.extend_from_slice(&one);
    }
    s.truncate(60 * 16000);
    let audio = Audio::new(s, 16000)?;
    let tmp = std::env::temp_dir().join(format!("kuchipaku_bench_{}.wav", std::process::id()));
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: 16000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(&tmp, spec)?;
    for v in &audio.samples {
        w.write_sample((v * 32767.0) as i16)?;
    }
    w.finalize()?;
    let fo = FormantOptions::default();
    let t_formants = median_time(|| {
        let _ = analyze_formants(&audio, &fo);
    });
    let ao = AcousticOptions {
        fps: 60.0,
        ..Default::default()
    };
    let t_analyze = median_time(|| {
        let _ = analyze_acoustic(&audio, &ao);
    });
    let praat = std::process::Command::new("python3")
        .args(["-c", PRAAT, &tmp.to_string_lossy()])
        .env("OMP_NUM_THREADS", "1")
        .output();
    let _ = std::fs::remove_file(&tmp);
    let dur = audio.duration_s();
    println!("| what (60 s of speech, one core) | seconds | × real time |");
    println!("|---|---|---|");
    println!(
        "| kuchipaku formants, 10 ms step | {t_formants:.4} | {:.0} |",
        dur / t_formants
    );
    println!(
        "| kuchipaku analyze, 60 fps | {t_analyze:.4} | {:.0} |",
        dur / t_analyze
    );
    match praat {
        Ok(o) if o.status.success() => {
            let t: f64 = String::from_utf8_lossy(&o.stdout).trim().parse()?;
            println!(
                "| Praat To Formant (burg), parselmouth | {t:.4} | {:.0} |",
                dur / t
            );
            println!("\nformants speed-up over Praat: {:.1}×", t / t_formants);
        }
        _ => println!("| Praat (parselmouth not available) | – | – |"),
    }
    Ok(())
}
