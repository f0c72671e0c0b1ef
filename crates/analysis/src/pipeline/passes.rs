//! The audio file read in passes, block by block, so that an analysis holds its frames and the
//! model's features but never the whole signal (at 16 kHz that is 64 KB a second, at 48 kHz
//! 192 KB; the features are 10 KB).
//!
//! Each step that needs the whole signal before it can start (a mean, a level, the middle of the
//! recording) gets a pass of its own, and every pass applies the steps measured before it, so
//! the numbers are those of the whole signal in memory, to the bit:
//!
//! 1. the samples as read: their mean, their length and, for a Julius alignment, the zero runs
//!    Julius deletes;
//! 2. the offset out: the level ([`recognize::normalise_level`]'s two steps at the file's rate);
//! 3. levelled and resampled to the model's rate: the mean there, and 4. the level there (the
//!    model's own [`recognize::normalise_level`], which [`recognize::features`] applies to audio
//!    in memory); 4b. with `dereverb`, the room's filters ([`dereverb::Estimator`]) over the
//!    levelled model-rate signal, which passes 5 and 6 then hear through them;
//! 5. the middle of the recording at the model's rate, for the voice's warp ([`vtln`]);
//! 6. everything: the acoustic track at the file's rate and the model's static features.
//!
//! Passes 3–5 (and 4b) run only when the acoustic model is needed (a transcript or the phone
//! loop), and 2 only with the level normalised. Reading a WAV again costs little next to the
//! analyses (a few ms a minute); a compressed file is decoded once a pass.

use super::JULIUS_RATE;
use crate::Result;
use crate::acoustic::{AcousticBuilder, AcousticOptions};
use crate::am::mfcc::{Features, Frontend, LevelMeter};
use crate::am::model::AcousticModel;
use crate::am::recognize::{DcMeter, Levelling, gain_step, narrow_band};
use crate::am::{dereverb, vtln};
use crate::audio::{AudioReader, StreamResampler, audio_err};
use crate::julius::{ZeroRun, ZeroRunFinder};
use crate::track::Track;
use std::path::Path;

/// Samples asked of the reader at a time.
const BLOCK: usize = 1 << 13;
/// Internal block of the resamplers: [`crate::audio::resample`]'s, so the samples are the same.
const RESAMPLE_CHUNK_S: f64 = 0.02;

/// What the passes found.
pub(super) struct Read {
    pub acoustic: Track,
    /// The model's features, when a model was given.
    pub features: Option<Features>,
    /// The zero runs Julius deletes and whether they were found on the samples Julius reads (a
    /// 16 kHz 16-bit mono WAV), when asked for.
    pub runs: Option<(Vec<ZeroRun>, bool)>,
    pub duration_s: f64,
}

/// What to make of the file.
pub(super) struct Wanted<'a> {
    pub acoustic: &'a AcousticOptions,
    /// Bring the audio to the standard level first (`AnalyzeOptions::normalise_level`).
    pub normalise_level: bool,
    pub zero_runs: bool,
    /// The model's features, warped to the voice or not.
    pub model: Option<(&'a AcousticModel, bool)>,
    /// Dereverberate what the model hears ([`dereverb`]).
    pub dereverb: bool,
}

/// Pass 1: the samples as read.
pub(super) struct Scan {
    pub rate: u32,
    /// The samples' mean and how many there are.
    pub dc: DcMeter,
    /// See [`Read::runs`].
    pub runs: Option<(Vec<ZeroRun>, bool)>,
}

/// Pass 1 over `path`: its rate, length and mean, and with `zero_runs` the runs of zero samples
/// Julius deletes (found on a 16 kHz 16-bit rendering when the file is not one). An empty file
/// is an error.
pub(super) fn scan(path: &Path, zero_runs: bool) -> Result<Scan> {
    let mut reader = AudioReader::open(path)?;
    let rate = reader.sample_rate();
    let exact = rate == JULIUS_RATE && reader.int_bits() == Some(16) && reader.channels() == 1;
    let mut dc = DcMeter::default();
    let mut runs = zero_runs
        .then(|| -> Result<_> {
            Ok((
                ZeroRunFinder::default(),
                StreamResampler::with_chunk(rate, JULIUS_RATE, RESAMPLE_CHUNK_S)?,
            ))
        })
        .transpose()?;
    let mut block = Vec::new();
    loop {
        block.clear();
        if reader.read_into(BLOCK, &mut block)? == 0 {
            break;
        }
        dc.push(&block);
        if let Some((finder, rs)) = runs.as_mut() {
            finder.push(&as_i16(&rs.push(&block)?));
        }
    }
    if dc.is_empty() {
        return Err(audio_err(path, "contains no audio samples"));
    }
    let runs = match runs {
        Some((mut finder, rs)) => {
            finder.push(&as_i16(&rs.finish()?));
            Some((finder.finish(), exact))
        }
        None => None,
    };
    Ok(Scan { rate, dc, runs })
}

/// Reads `path` in passes (see the module docs).
pub(super) fn read(path: &Path, want: &Wanted<'_>) -> Result<Read> {
    let Scan { rate, dc, runs } = scan(path, want.zero_runs)?;

    // 2. The level at the file's rate.
    let mut file = Levelling::default();
    if want.normalise_level {
        file.dc = dc.offset();
        let mut meter = LevelMeter::default();
        pass(path, file, None, |b, _| {
            meter.push(b);
            true
        })?;
        file.gain = gain_step(meter.gain());
    }

    // 3–5. The level and the middle at the model's rate; 6. everything.
    let mut acoustic = AcousticBuilder::new(rate, want.acoustic)?;
    let features = match want.model {
        None => {
            pass(path, file, None, |b, _| {
                acoustic.push(b);
                true
            })?;
            None
        }
        Some((model, warp)) => {
            let source = path.display().to_string();
            if let Some(w) = narrow_band(&source, rate, model.conditions.sample_rate) {
                log::warn!("{w}");
            }
            let to = (model.conditions.sample_rate, Levelling::default());
            let mut model_dc = DcMeter::default();
            pass(path, file, Some(to), |_, m| {
                model_dc.push(m);
                true
            })?;
            let mut level = Levelling {
                dc: model_dc.offset(),
                gain: None,
            };
            let mut meter = LevelMeter::default();
            pass(path, file, Some((to.0, level)), |_, m| {
                meter.push(m);
                true
            })?;
            level.gain = gain_step(meter.gain());
            // 4b. The room's filters, on the levelled signal the model hears.
            let filters = if want.dereverb {
                let mut est = dereverb::Estimator::new(to.0);
                pass(path, file, Some((to.0, level)), |_, m| {
                    est.push(m);
                    true
                })?;
                Some(est.finish())
            } else {
                None
            };
            let warp = if warp {
                let excerpt = middle(path, file, (to.0, level), model_dc.len(), filters.as_ref())?;
                vtln::estimate(model, &excerpt)?
            } else {
                1.0
            };
            log::info!("vocal-tract-length warp {warp:.2}");
            let fe = Frontend::new(&model.conditions)?.with_warp(warp)?;
            let mut statics = fe.statics_builder();
            let mut room = filters.as_ref().map(dereverb::Filters::stream);
            pass(path, file, Some((to.0, level)), |b, m| {
                acoustic.push(b);
                match room.as_mut() {
                    Some(r) => statics.push(&r.push(m)),
                    None => statics.push(m),
                }
                true
            })?;
            if let Some(r) = room {
                statics.push(&r.finish());
            }
            let st = statics.finish();
            Some(fe.finish(st))
        }
    };
    Ok(Read {
        acoustic: acoustic.finish(),
        features,
        runs,
        duration_s: dc.len() as f64 / f64::from(rate),
    })
}

/// The part of the model-rate signal that [`vtln::estimate`] searches ([`vtln::excerpt`]),
/// read up to its end and no further (dereverberated with `room`'s filters when given).
fn middle(
    path: &Path,
    file: Levelling,
    to: (u32, Levelling),
    model_len: usize,
    room: Option<&dereverb::Filters>,
) -> Result<Vec<f32>> {
    let std::ops::Range { start, end } = vtln::excerpt(model_len, to.0);
    let mut out = Vec::with_capacity(end - start);
    let mut at = 0usize;
    let mut take = |m: &[f32]| {
        let (from, to) = (start.max(at), end.min(at + m.len()));
        if from < to {
            out.extend_from_slice(&m[from - at..to - at]);
        }
        at += m.len();
        at < end
    };
    let mut stream = room.map(dereverb::Filters::stream);
    pass(path, file, Some(to), |_, m| match stream.as_mut() {
        Some(d) => take(&d.push(m)),
        None => take(m),
    })?;
    if let Some(d) = stream {
        take(&d.finish());
    }
    Ok(out)
}

/// One pass over `path`: `f` gets each block levelled by `file`, and, with `to` (the model's
/// rate and the levelling there), that block resampled to the model's rate and levelled (the
/// resampler's tail comes last, with an empty file block). `f` returns whether to go on.
fn pass(
    path: &Path,
    file: Levelling,
    to: Option<(u32, Levelling)>,
    mut f: impl FnMut(&[f32], &[f32]) -> bool,
) -> Result<()> {
    let mut reader = AudioReader::open(path)?;
    let rate = reader.sample_rate();
    let mut rs = match to {
        Some((r, _)) if r != rate => Some(StreamResampler::with_chunk(rate, r, RESAMPLE_CHUNK_S)?),
        _ => None,
    };
    let mut block = Vec::new();
    loop {
        block.clear();
        if reader.read_into(BLOCK, &mut block)? == 0 {
            break;
        }
        file.apply(&mut block);
        let go = match (to, rs.as_mut()) {
            (None, _) => f(&block, &[]),
            (Some((_, level)), None) if level.changes() => {
                let mut m = block.clone();
                level.apply(&mut m);
                f(&block, &m)
            }
            (Some(_), None) => f(&block, &block),
            (Some((_, level)), Some(rs)) => {
                let mut m = rs.push(&block)?;
                level.apply(&mut m);
                f(&block, &m)
            }
        };
        if !go {
            return Ok(());
        }
    }
    if let (Some((_, level)), Some(rs)) = (to, rs) {
        let mut m = rs.finish()?;
        level.apply(&mut m);
        f(&[], &m);
    }
    Ok(())
}

/// Samples on Julius's 16-bit scale.
fn as_i16(x: &[f32]) -> Vec<i16> {
    x.iter()
        .map(|v| (f64::from(*v) * 32768.0).round().clamp(-32768.0, 32767.0) as i16)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::am::{binhmm, recognize};
    use std::borrow::Cow;

    /// 11 s of a buzzy vowel-like tone with pauses and noise, 44.1 kHz stereo 16-bit, quiet and
    /// with a DC offset: every step of the passes does something to it.
    fn write_test_wav(path: &Path) {
        let rate = 44_100u32;
        let spec = hound::WavSpec {
            channels: 2,
            sample_rate: rate,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let mut w = hound::WavWriter::create(path, spec).expect("wav");
        let mut seed = 1u32;
        for i in 0..(11 * rate) {
            let t = f64::from(i) / f64::from(rate);
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let noise = (f64::from(seed >> 8) / f64::from(1u32 << 24) - 0.5) * 2e-4;
            let voiced = (t % 1.0) < 0.7;
            let f0 = 120.0 + 20.0 * (t * 0.7).sin();
            let mut v = 0.0;
            if voiced {
                for h in 1..30 {
                    let hf = f64::from(h);
                    let amp = 1.0 / hf * (1.0 + (hf * f0 / 700.0 - 1.0).abs()).recip();
                    v += amp * (2.0 * std::f64::consts::PI * hf * f0 * t).sin();
                }
            }
            let x = 0.003 * v + noise + 0.004;
            let s = (x * 32767.0).round() as i16;
            w.write_sample(s).expect("sample");
            w.write_sample(s).expect("sample");
        }
        w.finalize().expect("wav");
    }

    /// The passes give the numbers of the whole signal in memory, to the bit: the acoustic
    /// track, the model's features (levelled twice, resampled, warped) and the length.
    #[test]
    fn the_passes_equal_the_whole_signal() {
        let dir = std::env::temp_dir().join(format!("kp_passes_{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("quiet.wav");
        write_test_wav(&path);
        let model = binhmm::bundled().expect("model");
        let opts = AcousticOptions {
            fps: 100.0,
            ..AcousticOptions::default()
        };
        let read = read(
            &path,
            &Wanted {
                acoustic: &opts,
                normalise_level: true,
                zero_runs: false,
                model: Some((model, true)),
                dereverb: true,
            },
        )
        .expect("passes");

        let mut audio = crate::audio::read_audio(&path).expect("audio");
        let mut s = Cow::Owned(std::mem::take(&mut audio.samples));
        recognize::normalise_level(&mut s);
        audio.samples = s.into_owned();
        let acoustic = crate::acoustic::analyze_acoustic(&audio, &opts).expect("acoustic");
        let features = recognize::features(model, &audio, true, true).expect("features");

        assert_eq!(read.duration_s, audio.duration_s());
        assert_eq!(read.acoustic, acoustic);
        let f = read.features.expect("features");
        assert_eq!((f.dim, f.len()), (features.dim, features.len()));
        assert!(f.len() > 1000);
        assert!(
            f.data
                .iter()
                .zip(&features.data)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
