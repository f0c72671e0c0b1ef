//! Sound in: one interleaved 16-bit stream from an ALSA device, read block by block by the
//! caller's thread.
//!
//! The device keeps the rate and channel count it can give: [`CaptureConfig`] names what to
//! try, [`Capture::rate`] and [`Capture::channels`] say what was granted, and the caller
//! downmixes and resamples (kuchipaku's analysis does both). What a [`Capture`] hands out is
//! exactly what the device captured, as `f32` in −1..1, so everything behind it can be tested
//! with the same blocks from a file.

use crate::api::{Handle, SND_PCM_STREAM_CAPTURE};
use crate::{DEVICE, Error, Result};

/// Rates tried in turn when the caller does not name one: 16 kHz first, the rate speech
/// analysis runs at (the sound server, or ALSA's plug layer, converts from the hardware's rate
/// with less delay than a resampler behind the capture adds), then what hardware offers.
pub const PREFERRED_RATES: [u32; 6] = [16_000, 48_000, 44_100, 32_000, 96_000, 8_000];
/// Channel counts tried in turn when the caller does not name one (a hardware device may only
/// offer its own count).
pub const PREFERRED_CHANNELS: [usize; 4] = [1, 2, 4, 8];

/// What to capture from.
#[derive(Debug, Clone, PartialEq)]
pub struct CaptureConfig {
    /// An ALSA PCM name: `default` (the sound server or dmix/dsnoop), `hw:1,0`, `plughw:1`…
    pub device: String,
    /// Sample rate (Hz); `None`: the first of [`PREFERRED_RATES`] the device takes.
    pub rate: Option<u32>,
    /// Channels; `None`: the first of [`PREFERRED_CHANNELS`] the device takes.
    pub channels: Option<usize>,
    /// Length of one block handed to the caller (s): what a sample waits at most before the
    /// caller sees it. The device's period is asked to match.
    pub block_s: f64,
}

impl Default for CaptureConfig {
    fn default() -> Self {
        Self {
            device: DEVICE.to_owned(),
            rate: None,
            channels: None,
            block_s: 0.010,
        }
    }
}

/// An open capture stream (see the module docs).
pub struct Capture {
    handle: Handle,
    rate: u32,
    block: usize,
    raw: Vec<i16>,
}

impl Capture {
    /// Opens `config.device` of the ALSA library `library` (usually [`crate::LIBRARY`]).
    pub fn open(library: &str, config: &CaptureConfig) -> Result<Self> {
        let mut handle = Handle::open(library, &config.device, SND_PCM_STREAM_CAPTURE)?;
        let block_s = config.block_s.clamp(0.001, 1.0);
        // A period of one block, four periods of buffer: the device wakes the reader once per
        // block and can hold three more while the reader is late.
        let latency_us = (block_s * 4e6).round() as u32;
        let rates: Vec<u32> = config.rate.map_or(PREFERRED_RATES.to_vec(), |r| vec![r]);
        let channels: Vec<usize> = config
            .channels
            .map_or(PREFERRED_CHANNELS.to_vec(), |c| vec![c]);
        let mut first_refusal = None;
        let mut granted = None;
        'search: for &c in &channels {
            for &r in &rates {
                match handle.set_params(c, r, latency_us) {
                    Ok(()) => {
                        granted = Some(r);
                        break 'search;
                    }
                    Err(e) => {
                        log::debug!("{e}");
                        first_refusal.get_or_insert(e);
                    }
                }
            }
        }
        let Some(rate) = granted else {
            return Err(first_refusal.unwrap_or_else(|| Error::DeviceName(config.device.clone())));
        };
        let block = ((f64::from(rate) * block_s).round() as usize).max(1);
        if let Some((buffer, period)) = handle.buffer_and_period() {
            log::info!(
                "capturing from ALSA \"{}\": {rate} Hz, {} channel(s), blocks of {block} \
                 frames (device period {period}, buffer {buffer})",
                config.device,
                handle.channels
            );
        }
        Ok(Self {
            raw: vec![0; block * handle.channels],
            handle,
            rate,
            block,
        })
    }

    /// The rate the device granted (Hz).
    pub fn rate(&self) -> u32 {
        self.rate
    }

    /// The channel count the device granted.
    pub fn channels(&self) -> usize {
        self.handle.channels
    }

    /// Frames in one block.
    pub fn block_frames(&self) -> usize {
        self.block
    }

    /// Blocks until the next block has been captured, then puts it in `out` (interleaved,
    /// `block_frames() × channels()` samples in −1..1). An overrun (the caller was late) is
    /// recovered from and the stream goes on; a device that went away is
    /// [`Error::Stopped`].
    pub fn read(&mut self, out: &mut Vec<f32>) -> Result<()> {
        self.handle.api.quiet_errors();
        self.handle.read(&mut self.raw)?;
        out.clear();
        out.extend(self.raw.iter().map(|&s| f32::from(s) / 32768.0));
        Ok(())
    }
}
