//! WAV through hound: int 8/16/24/32 and float 32, read block by block.

use super::{MediaSource, audio_err, downmix_into};
use crate::Result;
use std::path::Path;

pub(super) struct WavBlocks {
    reader: hound::WavReader<Box<dyn MediaSource>>,
    pub(super) sample_rate: u32,
    pub(super) channels: u16,
    float: bool,
    scale: f32,
    scratch: Vec<f32>,
}

impl WavBlocks {
    pub(super) fn new(source: Box<dyn MediaSource>) -> std::result::Result<Self, String> {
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
        Ok(Self {
            reader,
            sample_rate: spec.sample_rate,
            channels: spec.channels,
            float,
            scale,
            scratch: Vec::new(),
        })
    }

    pub(super) fn next_block(&mut self, max: usize, path: &Path) -> Result<Option<Vec<f32>>> {
        let ch = usize::from(self.channels);
        let want = max.saturating_mul(ch);
        self.scratch.clear();
        if self.float {
            for s in self.reader.samples::<f32>().take(want) {
                self.scratch.push(s.map_err(|e| truncated(&e, path))?);
            }
        } else {
            let scale = self.scale;
            for s in self.reader.samples::<i32>().take(want) {
                self.scratch
                    .push(s.map_err(|e| truncated(&e, path))? as f32 * scale);
            }
        }
        if self.scratch.is_empty() {
            return Ok(None);
        }
        // A partial last frame (fewer samples than channels) is dropped by chunks_exact.
        let mut out = Vec::with_capacity(self.scratch.len() / ch + 1);
        downmix_into(&self.scratch, ch, &mut out);
        if out.is_empty() {
            Ok(None)
        } else {
            Ok(Some(out))
        }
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
