//! Live input's latency per setting and its CPU cost, printed as the README's tables.
//!
//! `cargo run --release -p kuchipaku-live --example live_bench`
//!
//! Latency: `kuchipaku_live::latency` (silence → vowel and vowel → silence, eight events per
//! setting at different phases of the frame and block grids; the figure is input time in →
//! weight out past half-way, see that module). CPU: 60 s of the bundled sample at 48 kHz stereo
//! in 10 ms blocks through the same loop at 60 and 100 fps, as fast as it goes, one core, median
//! of 5.

use kuchipaku_analysis::acoustic::AcousticOptions;
use kuchipaku_analysis::audio::{read_audio, resample};
use kuchipaku_analysis::stream::FrameWeights;
use kuchipaku_live::latency::{self, Figures, Setting};
use kuchipaku_live::{self as live, LiveAnalyzer, LiveError, SignalSource, Sink};
use std::path::Path;
use std::time::Instant;

struct Count(usize);

impl Sink for Count {
    fn frame(&mut self, _: &FrameWeights, _: f64) -> Result<(), LiveError> {
        self.0 += 1;
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let vowel = read_audio(&root.join("../../assets/sample/calib/spk1_vowel_a.wav"))?;
    let opts = AcousticOptions::default();
    println!(
        "| fps | block | device | onset mean / max | release mean / max | analyser (frame centre) |"
    );
    println!("|---:|---:|---|---:|---:|---:|");
    let d = Setting::default();
    let mut settings = Vec::new();
    for fps in [30.0, 60.0, 100.0] {
        for block_s in [0.005, 0.010, 0.020] {
            settings.push(Setting { fps, block_s, ..d });
        }
    }
    for (fps, rate, channels) in [(60.0, 48_000, 2), (100.0, 48_000, 2), (100.0, 44_100, 1)] {
        settings.push(Setting {
            fps,
            rate,
            channels,
            ..d
        });
    }
    for s in &settings {
        let f = latency::measure(s, &vowel, &opts)?;
        let ms = |v: f64| v * 1000.0;
        println!(
            "| {} | {:.0} ms | {} kHz × {} | {:.1} / {:.1} ms | {:.1} / {:.1} ms | {:.1} ms |{}",
            s.fps,
            ms(s.block_s),
            f64::from(s.rate) / 1000.0,
            s.channels,
            ms(Figures::mean(&f.onset_s)),
            ms(f.onset_s.iter().copied().fold(0.0, f64::max)),
            ms(Figures::mean(&f.release_s)),
            ms(f.release_s.iter().copied().fold(0.0, f64::max)),
            ms(f.algorithmic_s),
            if *s == d { " ← default" } else { "" }
        );
    }

    let speech = read_audio(&root.join("../../assets/sample/spk1_s01.wav"))?;
    let at48 = resample(&speech.samples, speech.sample_rate, 48_000)?;
    let seconds = 60.0;
    let n = (48_000.0 * seconds) as usize;
    let stereo: Vec<f32> = at48.iter().cycle().take(n).flat_map(|&s| [s, s]).collect();
    for fps in [60.0, 100.0] {
        let mut times = Vec::new();
        for _ in 0..5 {
            let mut source = SignalSource::new(stereo.clone(), 48_000, 2, 480);
            let analyzer = LiveAnalyzer::new(
                48_000,
                2,
                AcousticOptions {
                    fps,
                    ..AcousticOptions::default()
                },
            )?;
            let mut count = Count(0);
            let t = Instant::now();
            live::run(&mut source, analyzer, &mut [&mut count], None)?;
            times.push(t.elapsed().as_secs_f64());
            assert_eq!(count.0, (seconds * fps) as usize);
        }
        times.sort_by(f64::total_cmp);
        let t = times[2];
        println!(
            "CPU at {fps} fps: 60 s of 48 kHz stereo in 10 ms blocks took {t:.3} s, {:.2} % of one \
             core ({:.1} µs per block)",
            t / seconds * 100.0,
            t / 6000.0 * 1e6
        );
    }
    Ok(())
}
