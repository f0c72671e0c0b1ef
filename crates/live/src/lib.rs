//! Live input: audio blocks from a microphone (or a file played as if live) through the
//! streaming analyser, and each animation frame out as soon as it is final, to JSON lines or
//! to another app over the VMC protocol.
//!
//! Every source hands out the same thing, interleaved `f32` blocks at its own rate and channel
//! count ([`Source`]); [`run`] pushes them through a [`LiveAnalyzer`] (downmix + the streaming
//! analyser, which resamples) and gives each finished frame to the [`Sink`]s. A microphone, a
//! file and the latency measurement all go through that one loop, so what is tested with files
//! is what a microphone drives; only [`DeviceSource`] (a few lines around
//! `kuchipaku_audio::Capture`) needs a sound card.
//!
//! ```
//! use kuchipaku_analysis::acoustic::AcousticOptions;
//! use kuchipaku_live::{FileSource, JsonLines, LiveAnalyzer, Pace, Source};
//! // A game would open a `DeviceSource` here; a file is the same blocks, as fast as they go.
//! let wav = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/sample/spk1_s01.wav");
//! let mut source = FileSource::open(wav.as_ref(), 0.010, Pace::Fast)?;
//! let opts = AcousticOptions { fps: 60.0, ..AcousticOptions::default() };
//! let analyzer = LiveAnalyzer::new(source.rate(), source.channels(), opts)?;
//! let mut out = JsonLines::new(Vec::new());
//! let stats = kuchipaku_live::run(&mut source, analyzer, &mut [&mut out], None)?;
//! let lines = out.into_inner();
//! assert_eq!(stats.frames, lines.split(|&b| b == b'\n').filter(|l| !l.is_empty()).count());
//! # Ok::<(), kuchipaku_live::LiveError>(())
//! ```

mod analyzer;
mod error;
pub mod latency;
mod sink;
mod source;
pub mod vmc;

pub use analyzer::LiveAnalyzer;
pub use error::LiveError;
pub use sink::{FrameLine, JsonLines, Sink};
pub use source::{DeviceSource, FileSource, Pace, SignalSource, Source};
pub use vmc::{VmcMapping, VmcSender};

/// What a [`run`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunStats {
    /// Frames given to the sinks.
    pub frames: usize,
    /// Seconds of input analysed.
    pub seconds: f64,
}

/// Reads `source` to its end (or for `limit_s` seconds of input), pushes every block through
/// `analyzer` and hands each finished frame to every sink, with the input time at which it came
/// out. At the end of the input the last frames are flushed, so a file gives the whole track.
/// A source that fails mid-take (a device that went away) ends the run with its error after the
/// frames already out were delivered.
pub fn run(
    source: &mut dyn Source,
    mut analyzer: LiveAnalyzer,
    sinks: &mut [&mut dyn Sink],
    limit_s: Option<f64>,
) -> Result<RunStats, LiveError> {
    let mut block = Vec::new();
    let mut frames = 0;
    let limit = limit_s.map(|s| (s * f64::from(source.rate())).round() as u64);
    loop {
        if limit.is_some_and(|l| analyzer.frames_in() >= l) {
            break;
        }
        if !source.read(&mut block)? {
            break;
        }
        if let Some(l) = limit {
            let room = (l - analyzer.frames_in()) as usize * source.channels();
            block.truncate(room);
        }
        let out = analyzer.push(&block);
        let heard = analyzer.seconds_in();
        for f in &out {
            for s in sinks.iter_mut() {
                s.frame(f, heard)?;
            }
        }
        frames += out.len();
    }
    let seconds = analyzer.seconds_in();
    for f in &analyzer.finish() {
        for s in sinks.iter_mut() {
            s.frame(f, seconds)?;
        }
        frames += 1;
    }
    for s in sinks.iter_mut() {
        s.end()?;
    }
    Ok(RunStats { frames, seconds })
}

#[cfg(test)]
mod tests {
    use super::*;
    use kuchipaku_analysis::stream::FrameWeights;

    /// A device that delivers `blocks` blocks of a tone, then goes away.
    struct Vanishing {
        blocks: usize,
    }

    impl Source for Vanishing {
        fn rate(&self) -> u32 {
            16_000
        }
        fn channels(&self) -> usize {
            2
        }
        fn read(&mut self, block: &mut Vec<f32>) -> Result<bool, LiveError> {
            if self.blocks == 0 {
                return Err(LiveError::Device(kuchipaku_audio::Error::Stopped {
                    device: "hw:9".into(),
                    operation: "read",
                    message: "No such device".into(),
                }));
            }
            self.blocks -= 1;
            block.clear();
            block.extend((0..320).map(|i| 0.3 * (i as f32 * 0.2).sin()));
            Ok(true)
        }
    }

    #[derive(Default)]
    struct Keep(Vec<FrameWeights>, bool);

    impl Sink for Keep {
        fn frame(&mut self, f: &FrameWeights, _: f64) -> Result<(), LiveError> {
            self.0.push(*f);
            Ok(())
        }
        fn end(&mut self) -> Result<(), LiveError> {
            self.1 = true;
            Ok(())
        }
    }

    #[test]
    fn a_device_that_goes_away_ends_the_take_with_its_error_after_the_frames_so_far() {
        let opts = kuchipaku_analysis::acoustic::AcousticOptions::default();
        let analyzer = LiveAnalyzer::new(16_000, 2, opts).expect("analyser");
        let mut keep = Keep::default();
        let e = run(
            &mut Vanishing { blocks: 50 },
            analyzer,
            &mut [&mut keep],
            None,
        )
        .expect_err("the device went away");
        assert_eq!(
            e.to_string(),
            "ALSA device \"hw:9\" stopped: read failed (No such device)"
        );
        // 50 blocks of 10 ms at 60 fps: 30 frames, less the analyser's look-ahead.
        assert!((26..30).contains(&keep.0.len()), "{} frames", keep.0.len());
        assert!(keep.0.iter().enumerate().all(|(n, f)| f.frame == n));
    }

    #[test]
    fn a_limit_stops_after_that_much_input() {
        let opts = kuchipaku_analysis::acoustic::AcousticOptions::default();
        let analyzer = LiveAnalyzer::new(16_000, 2, opts).expect("analyser");
        let mut keep = Keep::default();
        let stats = run(
            &mut Vanishing { blocks: 500 },
            analyzer,
            &mut [&mut keep],
            Some(0.255),
        )
        .expect("stops before the device goes away");
        assert!((stats.seconds - 0.255).abs() < 1e-9, "{}", stats.seconds);
        // ceil(0.255 · 60) frames, all flushed at the end.
        assert_eq!(stats.frames, 16);
        assert_eq!(keep.0.len(), 16);
        assert!(keep.1, "the sinks were told the input ended");
    }
}
