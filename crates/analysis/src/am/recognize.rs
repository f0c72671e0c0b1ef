//! Audio in, phones out: the model's front end on level-normalised audio, then forced alignment
//! of a transcript ([`align`]) or the phone loop ([`recognize`]).
//!
//! **Level.** The front end's cepstra do not depend on the input level (cepstral mean
//! normalisation removes it and the model drops absolute energy), except where the filterbank's
//! floor bites in quiet frames. So the audio is first brought to a standard level
//! ([`mfcc::level_gain`]): a line recorded at −40 dBFS gives the same phones as the same line
//! at −1 dBFS.

use super::aligner::{AlignOptions, AlignWord, PhoneAlignment, align_features};
use super::kana::Transcript;
use super::mfcc::{self, Features, Frontend};
use super::model::AcousticModel;
use super::phoneloop::{LoopOptions, decode_features};
use crate::Result;
use crate::audio::Audio;
use std::borrow::Cow;

/// The model's features for `audio` after level normalisation and resampling to the model's
/// rate.
/// `vtln` warps the front end to the voice ([`super::vtln`]); `dereverb` takes the room's late
/// reverberation out first ([`super::dereverb`]); both off, the features are Julius's.
pub fn features(
    model: &AcousticModel,
    audio: &Audio,
    vtln: bool,
    dereverb: bool,
) -> Result<Features> {
    let rate = model.conditions.sample_rate;
    // Audio at the model's rate is borrowed and copied only if its level changes: audio the
    // pipeline already normalised is read in place, with no copy of the whole signal.
    let mut samples = if audio.sample_rate == rate {
        Cow::Borrowed(&audio.samples[..])
    } else {
        Cow::Owned(audio.resampled(rate)?.samples)
    };
    normalise_level(&mut samples);
    if dereverb {
        samples = Cow::Owned(super::dereverb::dereverberate(&samples, rate));
    }

    let warp = if vtln {
        super::vtln::estimate(model, &samples)?
    } else {
        1.0
    };
    log::info!("vocal-tract-length warp {warp:.2}");
    Ok(Frontend::new(&model.conditions)?
        .with_warp(warp)?
        .batch(&samples))
}

/// Removes a DC offset (the signal's mean, when above −60 dBFS) and brings the speech to the
/// standard level ([`mfcc::level_gain`]). Idempotent: audio already normalised is left as it is,
/// and borrowed samples are copied only when a step changes them. Clipping is not a concern:
/// the analyses work on the float values.
pub fn normalise_level(samples: &mut Cow<'_, [f32]>) {
    let mut dc = DcMeter::default();
    dc.push(samples);
    let offset = Levelling {
        dc: dc.offset(),
        gain: None,
    };
    if offset.changes() {
        offset.apply(samples.to_mut());
    }
    let gain = Levelling {
        dc: None,
        gain: gain_step(mfcc::level_gain(samples)),
    };
    if gain.changes() {
        gain.apply(samples.to_mut());
    }
}

/// The two steps of [`normalise_level`] once measured: the offset taken out, then the gain
/// (`None`: the step changes nothing). Applied block by block, the same values as on the whole.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Levelling {
    pub dc: Option<f32>,
    pub gain: Option<f32>,
}

impl Levelling {
    /// Whether either step changes a sample.
    pub fn changes(&self) -> bool {
        self.dc.is_some() || self.gain.is_some()
    }

    /// The offset out, then the gain, in place.
    pub fn apply(&self, samples: &mut [f32]) {
        if let Some(m) = self.dc {
            samples.iter_mut().for_each(|s| *s -= m);
        }
        if let Some(g) = self.gain {
            samples.iter_mut().for_each(|s| *s *= g);
        }
    }
}

/// The gain step of a measured gain: none when it is 1 within 10⁻⁴.
pub fn gain_step(gain: f32) -> Option<f32> {
    ((gain - 1.0).abs() > 1e-4).then_some(gain)
}

/// The signal's mean, fed block by block, for [`Levelling::dc`].
#[derive(Debug, Clone, Copy, Default)]
pub struct DcMeter {
    sum: f64,
    n: usize,
}

impl DcMeter {
    pub fn push(&mut self, block: &[f32]) {
        // In order, one sample at a time: the same sum as over the whole signal.
        for s in block {
            self.sum += f64::from(*s);
        }
        self.n += block.len();
    }

    /// Samples pushed.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether nothing was pushed.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The offset to take out: the mean, when above −60 dBFS. Below that the front end's
    /// per-frame pre-emphasis removes it anyway, and Julius's features stay exactly Julius's.
    pub fn offset(&self) -> Option<f32> {
        if self.is_empty() {
            return None;
        }
        let mean = (self.sum / self.n as f64) as f32;
        (mean.abs() > 1e-3).then_some(mean)
    }
}

/// A warning for audio sampled below the acoustic model's rate (`source` names it): the band
/// between the two Nyquist frequencies is empty, where the model was trained on speech that
/// fills it. Measured on the corpus resampled, audio alone: 91.3 % right vowels at 16 kHz,
/// 87.2 % at 11.025 kHz, 70.7 % at 8 kHz.
pub fn narrow_band(source: &str, rate: u32, model_rate: u32) -> Option<String> {
    (rate < model_rate).then(|| {
        format!(
            "{source}: sampled at {rate} Hz, so nothing above {:.1} kHz: the acoustic model was trained on {} kHz speech and its phones are less reliable here (audio alone, the corpus at 8 kHz: 71 % right vowels against 91 %); use the original recording if there is one",
            f64::from(rate) / 2000.0,
            model_rate / 1000
        )
    })
}

/// The transcript's words as the aligner takes them.
pub fn words(transcript: &Transcript) -> Vec<AlignWord> {
    transcript
        .words
        .iter()
        .map(|w| AlignWord {
            phones: w.phones.clone(),
            pause_before: w.pause_before(),
        })
        .collect()
}

/// Forced alignment of `transcript` to `audio`; `source` names the audio in messages.
pub fn align(
    model: &AcousticModel,
    audio: &Audio,
    transcript: &Transcript,
    opts: &AlignOptions,
    source: &str,
) -> Result<PhoneAlignment> {
    let f = features(model, audio, opts.vtln, opts.dereverb)?;
    let mut phones = align_features(
        model,
        &f.data,
        f.dim,
        audio.duration_s(),
        &words(transcript),
        opts,
        source,
    )?;
    phones.warnings.splice(
        0..0,
        narrow_band(source, audio.sample_rate, model.conditions.sample_rate),
    );
    Ok(phones)
}

/// The phone loop on `audio` (no transcript, no calibration).
pub fn recognize(
    model: &AcousticModel,
    audio: &Audio,
    opts: &LoopOptions,
    source: &str,
) -> Result<PhoneAlignment> {
    let f = features(model, audio, opts.vtln, opts.dereverb)?;
    let mut phones = decode_features(model, &f.data, f.dim, audio.duration_s(), opts, source)?;
    phones.warnings.splice(
        0..0,
        narrow_band(source, audio.sample_rate, model.conditions.sample_rate),
    );
    Ok(phones)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn audio_below_the_models_rate_is_warned_of() {
        let w = narrow_band("line.wav", 8000, 16000).expect("a warning");
        assert!(
            w.starts_with("line.wav: sampled at 8000 Hz, so nothing above 4.0 kHz"),
            "{w}"
        );
        assert!(narrow_band("x.wav", 16000, 16000).is_none());
        assert!(narrow_band("x.wav", 44100, 16000).is_none());
    }
}
