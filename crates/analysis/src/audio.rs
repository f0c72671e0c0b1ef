//! Audio input: any WAV (8/16/24/32-bit int, 32/64-bit float) or a symphonia-supported file,
//! downmixed to mono `f32`, checked for the things that break DSP (no samples, NaN/Inf, absurd
//! rates). Long files can be read block by block with [`AudioReader`] so memory stays bounded.

mod decode;
mod resample;
mod wav;

use crate::{Error, Result};
use std::io::{Read, Seek};
use std::path::{Path, PathBuf};

pub use resample::{StreamResampler, resample};

/// Lowest sample rate accepted. Below this no speech band survives.
pub const MIN_SAMPLE_RATE: u32 = 4000;
/// Highest sample rate accepted (768 kHz is the highest rate real converters offer).
pub const MAX_SAMPLE_RATE: u32 = 768_000;

/// Mono audio, samples nominally in `-1.0..=1.0` (clipping is kept as it is, not an error).
#[derive(Debug, Clone, PartialEq)]
pub struct Audio {
    pub samples: Vec<f32>,
    pub sample_rate: u32,
    /// Channels of the source before the downmix.
    pub source_channels: u16,
    /// Bits per sample when the source was integer PCM WAV read as it is (mono samples are then
    /// exactly `i / 2^(bits−1)`); `None` for float, compressed, downmixed-from or resampled audio.
    pub source_bits: Option<u16>,
}

impl Audio {
    /// Wraps mono samples. Non-finite samples are an error here: an [`Audio`] is always finite.
    pub fn new(samples: Vec<f32>, sample_rate: u32) -> Result<Self> {
        check_rate(sample_rate).map_err(Error::Parameter)?;
        if let Some(i) = samples.iter().position(|s| !sane_sample(*s)) {
            return Err(Error::Parameter(format!(
                "sample {i} is {}: {}",
                samples[i],
                insane_why(samples[i])
            )));
        }
        Ok(Self {
            samples,
            sample_rate,
            source_channels: 1,
            source_bits: None,
        })
    }

    /// Length in seconds.
    pub fn duration_s(&self) -> f64 {
        self.samples.len() as f64 / f64::from(self.sample_rate)
    }

    /// The same audio at another rate (identity when the rate already matches).
    pub fn resampled(&self, rate: u32) -> Result<Audio> {
        check_rate(rate).map_err(Error::Parameter)?;
        Ok(Audio {
            samples: resample(&self.samples, self.sample_rate, rate)?,
            sample_rate: rate,
            source_channels: self.source_channels,
            source_bits: None,
        })
    }
}

pub(crate) fn check_rate(rate: u32) -> std::result::Result<(), String> {
    if (MIN_SAMPLE_RATE..=MAX_SAMPLE_RATE).contains(&rate) {
        Ok(())
    } else {
        Err(format!(
            "sample rate {rate} Hz is outside {MIN_SAMPLE_RATE}..={MAX_SAMPLE_RATE} Hz"
        ))
    }
}

/// Reads a whole audio file as mono `f32`.
///
/// WAV goes through hound (int 8/16/24/32, float 32); everything else, and WAV variants hound
/// does not read (64-bit float, extensible headers it rejects), through symphonia. Errors name the
/// file: missing, empty, truncated, not audio, NaN/Inf samples, absurd sample rate.
pub fn read_audio(path: &Path) -> Result<Audio> {
    collect(AudioReader::open(path)?, path)
}

/// Decodes an in-memory file; `name` is used for messages and as the format hint.
pub fn decode_bytes(bytes: &[u8], name: &Path) -> Result<Audio> {
    collect(
        AudioReader::from_bytes(std::sync::Arc::from(bytes), name)?,
        name,
    )
}

fn collect(mut reader: AudioReader, name: &Path) -> Result<Audio> {
    // The header's length (never trusted beyond a cap: a corrupt one must not allocate GBs).
    let hint = reader.len_hint().unwrap_or(0).min(1 << 26) as usize;
    let mut samples = Vec::with_capacity(hint);
    while reader.read_into(1 << 13, &mut samples)? > 0 {}
    if samples.is_empty() {
        return Err(audio_err(name, "contains no audio samples"));
    }
    Ok(Audio {
        samples,
        sample_rate: reader.sample_rate(),
        source_channels: reader.channels(),
        source_bits: reader.int_bits().filter(|_| reader.channels() == 1),
    })
}

/// Shared bytes that a `Cursor` can read from.
struct ArcBytes(std::sync::Arc<[u8]>);
impl AsRef<[u8]> for ArcBytes {
    fn as_ref(&self) -> &[u8] {
        &self.0
    }
}

/// Largest sample magnitude taken (full scale is 1). Float files may exceed full scale a little
/// (an unclipped synthesiser peaks at 2–3); a thousand times is no recording, and such values
/// overflow the resampler's FFT (the fuzzer found 2.6e38 in a float WAV).
pub const MAX_SAMPLE: f32 = 1000.0;

fn sane_sample(s: f32) -> bool {
    s.is_finite() && s.abs() <= MAX_SAMPLE
}

fn insane_why(s: f32) -> &'static str {
    if s.is_finite() {
        "more than 1000 times full scale (not audio, or the wrong sample format)"
    } else {
        "not a finite number"
    }
}

pub(crate) fn audio_err(path: &Path, message: impl Into<String>) -> Error {
    Error::Audio {
        path: path.to_owned(),
        message: message.into(),
    }
}

/// Something that can be both read and seeked (a file or a cursor).
pub trait MediaSource: Read + Seek + Send + Sync {}
impl<T: Read + Seek + Send + Sync> MediaSource for T {}

enum Inner {
    Wav(wav::WavBlocks),
    Other(decode::Decoded),
}

/// Streaming reader: mono `f32` blocks from a file, without loading it whole.
pub struct AudioReader {
    inner: Inner,
    path: PathBuf,
    /// Samples already returned (mono frames), for error positions.
    position: u64,
}

impl AudioReader {
    /// Opens a file for block-wise reading.
    pub fn open(path: &Path) -> Result<Self> {
        let owned = path.to_owned();
        Self::open_with(
            move || {
                let f = std::fs::File::open(&owned)?;
                Ok(Box::new(std::io::BufReader::new(f)) as Box<dyn MediaSource>)
            },
            path,
        )
    }

    /// Reads from memory; `name` is used in messages and as the format hint.
    pub fn from_bytes(bytes: std::sync::Arc<[u8]>, name: &Path) -> Result<Self> {
        Self::open_with(
            move || {
                Ok(Box::new(std::io::Cursor::new(ArcBytes(bytes.clone()))) as Box<dyn MediaSource>)
            },
            name,
        )
    }

    /// `open` may be called twice: hound gets the first try at a RIFF/WAVE file, symphonia the
    /// second (hound cannot give its source back).
    fn open_with(
        open: impl Fn() -> std::io::Result<Box<dyn MediaSource>>,
        name: &Path,
    ) -> Result<Self> {
        let io = |source| Error::Io {
            path: name.to_owned(),
            source,
        };
        let mut source = open().map_err(io)?;
        let mut magic = [0u8; 12];
        let n = read_up_to(&mut source, &mut magic).map_err(io)?;
        if n == 0 {
            return Err(audio_err(name, "file is empty"));
        }
        let is_riff = n >= 12 && &magic[0..4] == b"RIFF" && &magic[8..12] == b"WAVE";
        let inner = if is_riff {
            // symphonia panics on some impossible headers (rate 0): refuse those first.
            let block_align =
                wav_header_sane(&mut open().map_err(io)?).map_err(|m| audio_err(name, m))?;
            match wav::WavBlocks::new(open().map_err(io)?, block_align) {
                Ok(w) => Inner::Wav(w),
                // hound rejects some valid WAVs (64-bit float, odd extensible headers):
                // symphonia reads those; report hound's reason if neither can.
                Err(hound_msg) => {
                    match decode::Decoded::new(open().map_err(io)?, name, decode::Container::Wav) {
                        Ok(d) => Inner::Other(d),
                        Err(_) => return Err(audio_err(name, hound_msg)),
                    }
                }
            }
        } else {
            let flac = n >= 4 && &magic[0..4] == b"fLaC";
            if flac {
                flac_header_sane(&mut open().map_err(io)?).map_err(|m| audio_err(name, m))?;
            }
            let kind = if flac {
                decode::Container::Flac
            } else {
                decode::Container::Other
            };
            Inner::Other(decode::Decoded::new(open().map_err(io)?, name, kind)?)
        };
        let r = Self {
            inner,
            path: name.to_owned(),
            position: 0,
        };
        check_rate(r.sample_rate()).map_err(|m| audio_err(name, m))?;
        Ok(r)
    }

    /// Sample rate of the file.
    pub fn sample_rate(&self) -> u32 {
        match &self.inner {
            Inner::Wav(w) => w.sample_rate,
            Inner::Other(d) => d.sample_rate,
        }
    }

    /// Mono samples the header announces, where it does (WAV).
    pub fn len_hint(&self) -> Option<u64> {
        match &self.inner {
            Inner::Wav(w) => Some(w.len_hint()),
            Inner::Other(_) => None,
        }
    }

    /// Bits per sample of an integer PCM WAV (`None` for float WAV and other formats).
    pub fn int_bits(&self) -> Option<u16> {
        match &self.inner {
            Inner::Wav(w) => w.int_bits,
            Inner::Other(_) => None,
        }
    }

    /// Channel count before the downmix.
    pub fn channels(&self) -> u16 {
        match &self.inner {
            Inner::Wav(w) => w.channels,
            Inner::Other(d) => d.channels,
        }
    }

    /// Up to `max` mono samples; `None` at the end of the file. A block is never empty.
    pub fn next_block(&mut self, max: usize) -> Result<Option<Vec<f32>>> {
        let mut block = Vec::new();
        Ok((self.read_into(max, &mut block)? > 0).then_some(block))
    }

    /// Appends up to `max` mono samples to `out` (no block of its own to allocate and copy);
    /// how many, 0 at the end of the file.
    pub fn read_into(&mut self, max: usize, out: &mut Vec<f32>) -> Result<usize> {
        let max = max.max(1);
        let from = out.len();
        let read = match &mut self.inner {
            Inner::Wav(w) => w.read_into(max, &self.path, out),
            Inner::Other(d) => d.read_into(max, &self.path, out),
        };
        // On an error, nothing of the block is kept.
        let n = read.inspect_err(|_| out.truncate(from))?;
        // Integer PCM is finite and within full scale by construction.
        if self.int_bits().is_none()
            && let Some(i) = out[from..].iter().position(|s| !sane_sample(*s))
        {
            let bad = out[from + i];
            out.truncate(from);
            let t = (self.position + i as u64) as f64 / f64::from(self.sample_rate());
            return Err(audio_err(
                &self.path,
                format!("sample at {t:.4} s is {bad}: {}", insane_why(bad)),
            ));
        }
        self.position += n as u64;
        Ok(n)
    }
}

/// Checks the `fmt ` chunk of a RIFF/WAVE file for a usable rate and channel count.
/// Returns the fmt chunk's block alignment (bytes per frame of all channels).
fn wav_header_sane(r: &mut Box<dyn MediaSource>) -> std::result::Result<u16, String> {
    let mut head = [0u8; 12];
    read_up_to(r, &mut head).map_err(|e| e.to_string())?;
    // Walk chunks up to `fmt ` (at most a few, each skipped by its size).
    for _ in 0..64 {
        let mut ch = [0u8; 8];
        if read_up_to(r, &mut ch).map_err(|e| e.to_string())? < 8 {
            return Err("WAV header is truncated (no fmt chunk)".into());
        }
        let size = u32::from_le_bytes([ch[4], ch[5], ch[6], ch[7]]);
        if &ch[0..4] == b"fmt " {
            let mut f = [0u8; 16];
            if read_up_to(r, &mut f).map_err(|e| e.to_string())? < 16 {
                return Err("WAV fmt chunk is truncated".into());
            }
            let channels = u16::from_le_bytes([f[2], f[3]]);
            let rate = u32::from_le_bytes([f[4], f[5], f[6], f[7]]);
            if channels == 0 {
                return Err("WAV header declares 0 channels".into());
            }
            check_rate(rate)?;
            return Ok(u16::from_le_bytes([f[12], f[13]]));
        }
        let skip = i64::from(size) + i64::from(size & 1);
        r.seek(std::io::SeekFrom::Current(skip))
            .map_err(|e| e.to_string())?;
    }
    Err("WAV file has no fmt chunk".into())
}

/// Walks FLAC metadata blocks and checks every length field of picture blocks against the
/// block: symphonia 0.5 allocates a picture's claimed size (up to 4 GiB) before reading it.
fn flac_header_sane(r: &mut Box<dyn MediaSource>) -> std::result::Result<(), String> {
    let mut magic = [0u8; 4];
    read_up_to(r, &mut magic).map_err(|e| e.to_string())?;
    for _ in 0..1024 {
        let mut h = [0u8; 4];
        if read_up_to(r, &mut h).map_err(|e| e.to_string())? < 4 {
            return Err("FLAC metadata is truncated".into());
        }
        let last = h[0] & 0x80 != 0;
        let kind = h[0] & 0x7f;
        let len = u32::from_be_bytes([0, h[1], h[2], h[3]]) as usize;
        if kind == 6 {
            let mut block = vec![0u8; len];
            if read_up_to(r, &mut block).map_err(|e| e.to_string())? < len {
                return Err("FLAC picture block is truncated".into());
            }
            let be = |o: usize| -> Option<usize> {
                block
                    .get(o..o + 4)
                    .map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as usize)
            };
            // type, mime length + mime, description length + text, 4 numbers, data length + data.
            let bad = || "FLAC picture block is malformed".to_string();
            let mut o = 4;
            let mime = be(o).ok_or_else(bad)?;
            o = o.checked_add(4 + mime).ok_or_else(bad)?;
            let desc = be(o).ok_or_else(bad)?;
            o = o
                .checked_add(4 + desc)
                .ok_or_else(bad)?
                .checked_add(16)
                .ok_or_else(bad)?;
            let data = be(o).ok_or_else(bad)?;
            if o.checked_add(4 + data).is_none_or(|end| end > len) {
                return Err(bad());
            }
        } else {
            r.seek(std::io::SeekFrom::Current(len as i64))
                .map_err(|e| e.to_string())?;
        }
        if last {
            return Ok(());
        }
    }
    Err("FLAC file has too many metadata blocks".into())
}

fn read_up_to<R: Read>(r: &mut R, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// Averages interleaved frames into mono.
pub(crate) fn downmix_into(interleaved: &[f32], channels: usize, out: &mut Vec<f32>) {
    if channels <= 1 {
        out.extend_from_slice(interleaved);
        return;
    }
    let inv = 1.0 / channels as f32;
    out.extend(
        interleaved
            .chunks_exact(channels)
            .map(|f| f.iter().sum::<f32>() * inv),
    );
}
