//! A live take running: a background thread reads a [`Source`] (a microphone, or a file played
//! as if live), pushes each block through the streaming analyser and hands the block's mono
//! samples, its level and the frames that became final to the UI thread, which drains them
//! once per frame ([`LiveSession::drain`]).

use kuchipaku_analysis::acoustic::AcousticOptions;
use kuchipaku_analysis::stream::FrameWeights;
use kuchipaku_live::{DeviceSource, FileSource, LiveAnalyzer, LiveError, Pace, Source};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};

/// Audio handed over at once (s): `kuchipaku live`'s default, 10 ms of wait per sample.
pub const BLOCK_S: f64 = 0.010;

/// Where a take comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LiveInput {
    /// An ALSA capture device (`default`: the default input) of the library `library`, loaded
    /// when the take starts.
    Device { library: String, device: String },
    /// A file played as if it were captured live, at real-time pace (reproducible takes).
    File(PathBuf),
}

impl Default for LiveInput {
    /// The default input device.
    fn default() -> Self {
        Self::Device {
            library: kuchipaku_audio::LIBRARY.into(),
            device: kuchipaku_audio::DEVICE.into(),
        }
    }
}

impl LiveInput {
    /// A short name for the live panel.
    pub fn describe(&self) -> String {
        match self {
            Self::Device { device, .. } if device == kuchipaku_audio::DEVICE => {
                "the default input device".into()
            }
            Self::Device { device, .. } => format!("input device {device}"),
            Self::File(p) => format!(
                "{} (played as if live)",
                p.file_name().map_or_else(
                    || p.display().to_string(),
                    |n| n.to_string_lossy().into_owned()
                )
            ),
        }
    }

    /// Opens the input (on the take's thread: a capture device stays on the thread that
    /// opened it).
    pub fn open(&self) -> Result<Box<dyn Source>, LiveError> {
        Ok(match self {
            Self::Device { library, device } => Box::new(DeviceSource::open(
                library,
                &kuchipaku_audio::CaptureConfig {
                    device: device.clone(),
                    rate: None,
                    channels: None,
                    block_s: BLOCK_S,
                },
            )?),
            Self::File(p) => Box::new(FileSource::open(p, BLOCK_S, Pace::RealTime)?),
        })
    }
}

/// Peak and RMS level of one block, in dBFS (floored at [`Level::FLOOR_DB`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    pub peak_db: f32,
    pub rms_db: f32,
}

impl Level {
    /// Digital silence reads as this.
    pub const FLOOR_DB: f32 = -120.0;
    pub const SILENT: Self = Self {
        peak_db: Self::FLOOR_DB,
        rms_db: Self::FLOOR_DB,
    };

    /// The level of `samples` (any channel layout: every sample counts).
    pub fn of(samples: &[f32]) -> Self {
        if samples.is_empty() {
            return Self::SILENT;
        }
        let peak = samples.iter().fold(0f32, |m, s| m.max(s.abs()));
        let mean_sq = samples
            .iter()
            .map(|s| f64::from(*s) * f64::from(*s))
            .sum::<f64>()
            / samples.len() as f64;
        let db = |amplitude: f64| {
            if amplitude > 0.0 {
                ((20.0 * amplitude.log10()) as f32).max(Self::FLOOR_DB)
            } else {
                Self::FLOOR_DB
            }
        };
        Self {
            peak_db: db(f64::from(peak)),
            rms_db: db(mean_sq.sqrt()),
        }
    }
}

/// What the take's thread reports, in order: `Opened` (or straight `Ended` when the input
/// cannot be opened), a `Block` per block read, then one `Ended`.
#[derive(Debug, Clone, PartialEq)]
pub enum LiveEvent {
    /// The input is open; the analyser lags a frame's centre by `latency_s`.
    Opened {
        rate: u32,
        channels: usize,
        latency_s: f64,
    },
    /// One block: its samples averaged to mono, its level, and the frames that became final.
    Block {
        mono: Vec<f32>,
        level: Level,
        frames: Vec<FrameWeights>,
    },
    /// The input ended: at the end of a file, when stopped, or with `error` when it failed (a
    /// device that went away). `frames` are the analyser's last ones, so the frames sent cover
    /// all the audio sent either way.
    Ended {
        frames: Vec<FrameWeights>,
        error: Option<String>,
    },
}

/// Opens a take's input on its thread.
pub type Opener = Box<dyn FnOnce() -> Result<Box<dyn Source>, LiveError> + Send>;

/// A take's background thread and the channel it reports on. Dropping it asks the thread to
/// stop (it ends after the block it is reading).
pub struct LiveSession {
    events: Receiver<LiveEvent>,
    stop: Arc<AtomicBool>,
    ended: bool,
}

impl LiveSession {
    /// Starts a take from the input `open` gives, analysed with `opts`.
    pub fn start(open: Opener, opts: AcousticOptions) -> Self {
        let (tx, events) = channel();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let report = tx.clone();
        let spawned = std::thread::Builder::new()
            .name("kuchipaku-live".into())
            .spawn(move || record(open, &opts, &flag, &tx));
        if let Err(e) = spawned {
            let _ = report.send(LiveEvent::Ended {
                frames: Vec::new(),
                error: Some(format!("cannot start the input thread ({e})")),
            });
        }
        Self {
            events,
            stop,
            ended: false,
        }
    }

    /// Asks the take to end after the block being read; its `Ended` follows.
    pub fn stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// Whether `Ended` has been drained.
    pub fn has_ended(&self) -> bool {
        self.ended
    }

    /// The events reported since the last call, without waiting. A thread that vanished
    /// without saying goodbye (it cannot, short of a bug) reads as an `Ended` with an error.
    pub fn drain(&mut self) -> Vec<LiveEvent> {
        let mut out = Vec::new();
        while !self.ended {
            match self.events.try_recv() {
                Ok(e) => {
                    self.ended = matches!(e, LiveEvent::Ended { .. });
                    out.push(e);
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    self.ended = true;
                    out.push(LiveEvent::Ended {
                        frames: Vec::new(),
                        error: Some("the live input thread stopped unexpectedly".into()),
                    });
                }
            }
        }
        out
    }
}

impl Drop for LiveSession {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The take's thread: input → analyser → channel, until the input ends, fails or is stopped.
fn record(open: Opener, opts: &AcousticOptions, stop: &AtomicBool, tx: &Sender<LiveEvent>) {
    let ended = |error: String| LiveEvent::Ended {
        frames: Vec::new(),
        error: Some(error),
    };
    let mut source = match open() {
        Ok(s) => s,
        Err(e) => {
            let _ = tx.send(ended(e.to_string()));
            return;
        }
    };
    let channels = source.channels();
    let mut analyzer = match LiveAnalyzer::new(source.rate(), channels, opts.clone()) {
        Ok(a) => a,
        Err(e) => {
            let _ = tx.send(ended(e.to_string()));
            return;
        }
    };
    let opened = LiveEvent::Opened {
        rate: source.rate(),
        channels,
        latency_s: analyzer.latency_s(),
    };
    if tx.send(opened).is_err() {
        return;
    }
    let mut block = Vec::new();
    let error = loop {
        if stop.load(Ordering::SeqCst) {
            break None;
        }
        match source.read(&mut block) {
            Ok(true) => {}
            Ok(false) => break None,
            Err(e) => break Some(e.to_string()),
        }
        let frames = analyzer.push(&block);
        let mono = downmix(&block, channels);
        let level = Level::of(&block);
        if tx
            .send(LiveEvent::Block {
                mono,
                level,
                frames,
            })
            .is_err()
        {
            // The viewer went away.
            return;
        }
    };
    let _ = tx.send(LiveEvent::Ended {
        frames: analyzer.finish(),
        error,
    });
}

/// Interleaved → mono by averaging the channels, as the analyser and the file readers do (a
/// partial last frame is dropped, as the analyser drops it).
fn downmix(block: &[f32], channels: usize) -> Vec<f32> {
    if channels <= 1 {
        return block.to_vec();
    }
    let c = channels as f32;
    block
        .chunks_exact(channels)
        .map(|f| f.iter().sum::<f32>() / c)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use kuchipaku_live::SignalSource;

    #[test]
    fn levels_in_dbfs() {
        let full = Level::of(&[1.0, -1.0, 1.0, -1.0]);
        assert!(full.peak_db.abs() < 1e-6 && full.rms_db.abs() < 1e-6);
        let half = Level::of(&[0.5, 0.0, -0.5, 0.0]);
        assert!((half.peak_db - -6.0206).abs() < 1e-3, "{half:?}");
        assert!((half.rms_db - -9.0309).abs() < 1e-3, "{half:?}");
        assert_eq!(Level::of(&[0.0; 8]), Level::SILENT);
        assert_eq!(Level::of(&[]), Level::SILENT);
    }

    fn wait_for_end(s: &mut LiveSession) -> Vec<LiveEvent> {
        let mut all = Vec::new();
        for _ in 0..2000 {
            all.extend(s.drain());
            if s.has_ended() {
                return all;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        panic!("the take did not end");
    }

    #[test]
    fn a_stereo_source_is_downmixed_and_every_frame_is_sent() {
        // 0.5 s of a stereo tone at 16 kHz, left and right differing.
        let samples: Vec<f32> = (0..8000)
            .flat_map(|i| {
                let v = 0.4 * (i as f32 * 0.05).sin();
                [v, 0.5 * v]
            })
            .collect();
        let src = SignalSource::new(samples, 16_000, 2, 160);
        let opts = AcousticOptions {
            fps: 60.0,
            ..AcousticOptions::default()
        };
        let mut s = LiveSession::start(Box::new(move || Ok(Box::new(src) as _)), opts);
        let events = wait_for_end(&mut s);
        assert!(matches!(
            events[0],
            LiveEvent::Opened {
                rate: 16_000,
                channels: 2,
                ..
            }
        ));
        let mut mono = Vec::new();
        let mut frames = Vec::new();
        for e in &events {
            match e {
                LiveEvent::Block {
                    mono: m, frames: f, ..
                } => {
                    mono.extend_from_slice(m);
                    frames.extend_from_slice(f);
                }
                LiveEvent::Ended { frames: f, error } => {
                    assert_eq!(error, &None);
                    frames.extend_from_slice(f);
                }
                LiveEvent::Opened { .. } => {}
            }
        }
        assert_eq!(mono.len(), 8000);
        assert!((mono[10] - 0.75 * 0.4 * 0.5f32.sin()).abs() < 1e-6);
        // ceil(0.5 s · 60 fps) frames, numbered in order.
        assert_eq!(frames.len(), 30);
        assert!(frames.iter().enumerate().all(|(n, f)| f.frame == n));
    }

    #[test]
    fn an_input_that_cannot_open_ends_at_once_with_its_message() {
        let input = LiveInput::Device {
            library: "libkuchipaku-no-such-library.so.9".into(),
            device: "default".into(),
        };
        let mut s = LiveSession::start(Box::new(move || input.open()), AcousticOptions::default());
        let events = wait_for_end(&mut s);
        assert_eq!(events.len(), 1);
        let LiveEvent::Ended { error: Some(e), .. } = &events[0] else {
            panic!("{events:?}");
        };
        assert!(e.contains("libkuchipaku-no-such-library"), "{e}");
    }
}
