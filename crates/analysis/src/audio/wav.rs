//! WAV through hound: int 8/16/24/32 and float 32, read block by block.
//!
//! hound parses the header; the packed 16-bit, 24-bit and 32-bit float layouts (nearly every
//! file) are then read in bulk from the data chunk, a tenth of the cost of hound's per-sample
//! iterator (measured: 60 s of 16-bit mono in about 1 ms instead of 8). Other layouts go
//! through the iterator.

use super::{MediaSource, audio_err, downmix_into};
use crate::Result;
use std::io::Read;
use std::path::Path;

pub(super) struct WavBlocks {
    reader: Reader,
    pub(super) sample_rate: u32,
    pub(super) channels: u16,
    /// Bits per sample of integer PCM (`None` for float).
    pub(super) int_bits: Option<u16>,
    float: bool,
    scale: f32,
    scratch: Vec<f32>,
}

/// How the samples are read.
enum Reader {
    Hound(hound::WavReader<Box<dyn MediaSource>>),
    /// The data chunk, at its start, with the samples (all channels) left and the layout.
    Packed {
        data: Box<dyn MediaSource>,
        left: u64,
        layout: Packed,
        bytes: Vec<u8>,
    },
}

#[derive(Clone, Copy)]
enum Packed {
    I16,
    I24,
    F32,
}

impl Packed {
    fn width(self) -> usize {
        match self {
            Packed::I16 => 2,
            Packed::I24 => 3,
            Packed::F32 => 4,
        }
    }
}

impl WavBlocks {
    /// `block_align` is the fmt chunk's (bytes per frame), which hound does not expose.
    pub(super) fn new(
        source: Box<dyn MediaSource>,
        block_align: u16,
    ) -> std::result::Result<Self, String> {
        let reader = hound::WavReader::new(source).map_err(|e| describe(&e))?;
        let spec = reader.spec();
        if spec.channels == 0 {
            return Err("WAV header declares 0 channels".into());
        }
        let float = spec.sample_format == hound::SampleFormat::Float;
        if float && spec.bits_per_sample != 32 {
            return Err(format!(
                "{}-bit float WAV is not supported by hound",
                spec.bits_per_sample
            ));
        }
        if !float && !(1..=32).contains(&spec.bits_per_sample) {
            return Err(format!(
                "{}-bit integer WAV is not supported",
                spec.bits_per_sample
            ));
        }
        let scale = if float {
            1.0
        } else {
            1.0 / (1u64 << (spec.bits_per_sample - 1)) as f32
        };
        let packed = match (float, spec.bits_per_sample) {
            (false, 16) => Some(Packed::I16),
            (false, 24) => Some(Packed::I24),
            (true, 32) => Some(Packed::F32),
            _ => None,
        }
        .filter(|l| usize::from(block_align) == l.width() * usize::from(spec.channels));
        let reader = match packed {
            Some(layout) => Reader::Packed {
                left: u64::from(reader.len()),
                data: reader.into_inner(),
                layout,
                bytes: Vec::new(),
            },
            None => Reader::Hound(reader),
        };
        Ok(Self {
            reader,
            sample_rate: spec.sample_rate,
            channels: spec.channels,
            int_bits: (!float).then_some(spec.bits_per_sample),
            float,
            scale,
            scratch: Vec::new(),
        })
    }

    /// Mono samples left according to the header.
    pub(super) fn len_hint(&self) -> u64 {
        let all = match &self.reader {
            Reader::Hound(r) => u64::from(r.len()),
            Reader::Packed { left, .. } => *left,
        };
        all / u64::from(self.channels.max(1))
    }

    /// Appends up to `max` mono samples to `out`; how many (0 at the end).
    pub(super) fn read_into(
        &mut self,
        max: usize,
        path: &Path,
        out: &mut Vec<f32>,
    ) -> Result<usize> {
        let ch = usize::from(self.channels);
        let want = max.saturating_mul(ch);
        self.scratch.clear();
        let before = out.len();
        // Mono samples go straight to `out`; interleaved ones through `scratch` to the downmix.
        let samples = if ch == 1 {
            &mut *out
        } else {
            &mut self.scratch
        };
        match &mut self.reader {
            Reader::Packed {
                data,
                left,
                layout,
                bytes,
            } => {
                let n = (want as u64).min(*left) as usize;
                bytes.resize(n * layout.width(), 0);
                data.read_exact(bytes)
                    .map_err(|e| truncated(&hound::Error::IoError(e), path))?;
                *left -= n as u64;
                let scale = self.scale;
                match layout {
                    Packed::I16 => samples.extend(
                        bytes
                            .chunks_exact(2)
                            .map(|b| f32::from(i16::from_le_bytes([b[0], b[1]])) * scale),
                    ),
                    Packed::I24 => samples.extend(bytes.chunks_exact(3).map(|b| {
                        // Sign-extend through the top byte of an i32.
                        (i32::from_le_bytes([0, b[0], b[1], b[2]]) >> 8) as f32 * scale
                    })),
                    Packed::F32 => samples.extend(
                        bytes
                            .chunks_exact(4)
                            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                    ),
                }
            }
            Reader::Hound(reader) if self.float => {
                for s in reader.samples::<f32>().take(want) {
                    samples.push(s.map_err(|e| truncated(&e, path))?);
                }
            }
            Reader::Hound(reader) => {
                let scale = self.scale;
                for s in reader.samples::<i32>().take(want) {
                    samples.push(s.map_err(|e| truncated(&e, path))? as f32 * scale);
                }
            }
        }
        if ch > 1 {
            // A partial last frame (fewer samples than channels) is dropped by chunks_exact.
            downmix_into(&self.scratch, ch, out);
        }
        Ok(out.len() - before)
    }
}

fn describe(e: &hound::Error) -> String {
    match e {
        hound::Error::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            "WAV header is truncated".into()
        }
        hound::Error::FormatError(m) => format!("not a valid WAV file: {m}"),
        hound::Error::Unsupported => "WAV variant not supported".into(),
        other => format!("cannot read WAV: {other}"),
    }
}

fn truncated(e: &hound::Error, path: &Path) -> crate::Error {
    match e {
        hound::Error::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => audio_err(
            path,
            "WAV data is truncated (file shorter than its header says)",
        ),
        other => audio_err(path, format!("cannot read WAV samples: {other}")),
    }
}
