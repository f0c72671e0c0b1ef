//! Everything hound does not read, through symphonia (FLAC, MP3, Ogg Vorbis, 64-bit float WAV…).

use super::{MediaSource, audio_err, downmix_into};
use crate::Result;
use std::collections::VecDeque;
use std::path::Path;
use std::sync::OnceLock;
use symphonia::core::audio::SampleBuffer;
use symphonia::core::codecs::{CODEC_TYPE_NULL, Decoder, DecoderOptions};
use symphonia::core::errors::Error as SymError;
use symphonia::core::formats::{FormatOptions, FormatReader};
use symphonia::core::io::{MediaSourceStream, ReadOnlySource};
use symphonia::core::meta::MetadataOptions;
use symphonia::core::probe::{Hint, Probe};
use symphonia::default::formats::{FlacReader, MpaReader, OggReader, WavReader};

/// Which container the caller has already recognised (and checked) at offset 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Container {
    /// `RIFF….WAVE` whose `fmt ` chunk was checked.
    Wav,
    /// `fLaC` whose metadata block sizes were checked.
    Flac,
    /// Anything else: MP3 or Ogg.
    Other,
}

/// A probe per container. symphonia 0.5's probe looks for format markers *anywhere* in the
/// stream, and its WAV and FLAC readers panic or allocate gigabytes on some headers (a rate of 0,
/// a picture block claiming 4 GiB). So WAV and FLAC are only probed for files that start with
/// their marker and passed our header checks; other files are probed for MP3 and Ogg only.
fn probe(kind: Container) -> &'static Probe {
    static WAV: OnceLock<Probe> = OnceLock::new();
    static FLAC: OnceLock<Probe> = OnceLock::new();
    static OTHER: OnceLock<Probe> = OnceLock::new();
    let (cell, init): (&OnceLock<Probe>, fn(&mut Probe)) = match kind {
        Container::Wav => (&WAV, |p| p.register_all::<WavReader>()),
        Container::Flac => (&FLAC, |p| p.register_all::<FlacReader>()),
        Container::Other => (&OTHER, |p| {
            p.register_all::<MpaReader>();
            p.register_all::<OggReader>();
        }),
    };
    cell.get_or_init(|| {
        let mut p = Probe::default();
        init(&mut p);
        p
    })
}

pub(super) struct Decoded {
    format: Box<dyn FormatReader>,
    decoder: Box<dyn Decoder>,
    track_id: u32,
    pub(super) sample_rate: u32,
    pub(super) channels: u16,
    pending: VecDeque<f32>,
    done: bool,
}

impl Decoded {
    pub(super) fn new(source: Box<dyn MediaSource>, name: &Path, kind: Container) -> Result<Self> {
        // A last line of defence: symphonia asserts on some malformed inputs instead of
        // returning an error; a bad file must never bring the program down.
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            Self::open(source, name, kind)
        }))
        .unwrap_or_else(|_| Err(audio_err(name, "malformed audio file (decoder gave up)")))
    }

    fn open(source: Box<dyn MediaSource>, name: &Path, kind: Container) -> Result<Self> {
        let mss = MediaSourceStream::new(Box::new(ReadOnlySource::new(source)), Default::default());
        let mut hint = Hint::new();
        if let Some(ext) = name.extension().and_then(|e| e.to_str()) {
            hint.with_extension(ext);
        }
        let probed = probe(kind)
            .format(
                &hint,
                mss,
                &FormatOptions::default(),
                &MetadataOptions::default(),
            )
            .map_err(|e| audio_err(name, format!("not a supported audio file ({e})")))?;
        let format = probed.format;
        let track = format
            .tracks()
            .iter()
            .find(|t| t.codec_params.codec != CODEC_TYPE_NULL)
            .ok_or_else(|| audio_err(name, "contains no audio track"))?;
        let params = track.codec_params.clone();
        let track_id = track.id;
        let sample_rate = params
            .sample_rate
            .ok_or_else(|| audio_err(name, "audio track has no sample rate"))?;
        let decoder = symphonia::default::get_codecs()
            .make(&params, &DecoderOptions::default())
            .map_err(|e| audio_err(name, format!("unsupported codec ({e})")))?;
        let channels = params.channels.map_or(1, |c| c.count()).clamp(1, 255) as u16;
        Ok(Self {
            format,
            decoder,
            track_id,
            sample_rate,
            channels,
            pending: VecDeque::new(),
            done: false,
        })
    }

    /// Appends up to `max` mono samples to `out`; how many (0 at the end).
    pub(super) fn read_into(
        &mut self,
        max: usize,
        path: &Path,
        out: &mut Vec<f32>,
    ) -> Result<usize> {
        while self.pending.len() < max && !self.done {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.decode_packet(path)))
                .unwrap_or_else(|_| {
                    Err(audio_err(path, "malformed audio data (decoder gave up)"))
                })?;
        }
        let n = max.min(self.pending.len());
        out.extend(self.pending.drain(..n));
        Ok(n)
    }

    fn decode_packet(&mut self, path: &Path) -> Result<()> {
        let packet = match self.format.next_packet() {
            Ok(p) => p,
            Err(SymError::IoError(e)) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
                self.done = true;
                return Ok(());
            }
            Err(SymError::ResetRequired) => {
                self.done = true;
                return Ok(());
            }
            Err(e) => return Err(audio_err(path, format!("cannot read audio: {e}"))),
        };
        if packet.track_id() != self.track_id {
            return Ok(());
        }
        let decoded = match self.decoder.decode(&packet) {
            Ok(d) => d,
            // A corrupt packet in a long file: skip it, as players do.
            Err(SymError::DecodeError(m)) => {
                log::warn!("{}: skipping undecodable packet: {m}", path.display());
                return Ok(());
            }
            Err(e) => return Err(audio_err(path, format!("cannot decode audio: {e}"))),
        };
        let spec = *decoded.spec();
        let ch = spec.channels.count().max(1);
        let mut buf = SampleBuffer::<f32>::new(decoded.capacity() as u64, spec);
        buf.copy_interleaved_ref(decoded);
        let mut mono = Vec::with_capacity(buf.samples().len() / ch);
        downmix_into(buf.samples(), ch, &mut mono);
        self.pending.extend(mono);
        Ok(())
    }
}
