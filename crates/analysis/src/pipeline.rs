//! The analysis pipeline: audio (+ optional alignment) → a finished [`Track`].
//!
//! Reads the audio, runs the acoustic analysis, and, when an alignment is given, reads it (reader
//! by content), repairs Julius's zero stripping if asked, and runs the timing model with the
//! acoustic track informing vowel openness. Keys are reduced when `max_error` is given.

use crate::acoustic::{AcousticOptions, analyze_acoustic};
use crate::align::{check_duration, read_alignment};
use crate::calibration::Calibration;
use crate::julius;
use crate::keyframes::reduce;
use crate::phones::PhoneMap;
use crate::timing::{DEFAULT_LEAD_MS, TimingOptions, track_from_alignment, unknown_phones};
use crate::track::{Track, TrackSource};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Options of [`analyze`].
#[derive(Debug, Clone)]
pub struct AnalyzeOptions {
    /// Animation frames per second (default 30).
    pub fps: f64,
    /// The speaker's calibration (`None`: the built-in default voice).
    pub calibration: Option<Calibration>,
    /// Path of the calibration, recorded in `track.source`.
    pub calibration_path: Option<PathBuf>,
    /// A phone alignment of the audio (any format [`crate::align`] reads).
    pub alignment: Option<PathBuf>,
    /// TextGrid tier / MLF entry to read from the alignment.
    pub tier: Option<String>,
    /// Visual lead in ms (default [`DEFAULT_LEAD_MS`]).
    pub lead_ms: f64,
    /// Reduce to keys within this error (weights), e.g. 0.02.
    pub max_error: Option<f32>,
    /// The alignment is Julius output made from this audio with zero stripping on (the kit's
    /// default): put the deleted time back.
    pub julius_fix: bool,
    /// Also subtract the kit's late bias (ms), e.g. [`julius::JULIUS_LATE_BIAS_MS`]. Off by
    /// default: on the corpus it moves boundaries closer to the truth but does not improve the
    /// frame metrics (see the crate's README).
    pub julius_bias_ms: Option<f64>,
    /// A per-character phone map laid over the built-in one.
    pub phone_map: Option<PathBuf>,
    /// The remaining timing parameters (`fps` and `lead_ms` above take precedence).
    pub timing: TimingOptions,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        Self {
            fps: 30.0,
            calibration: None,
            calibration_path: None,
            alignment: None,
            tier: None,
            lead_ms: DEFAULT_LEAD_MS,
            max_error: None,
            julius_fix: false,
            julius_bias_ms: None,
            phone_map: None,
            timing: TimingOptions::default(),
        }
    }
}

/// Analyses `audio_path` into a track (see the module docs). Warnings (tolerated alignment
/// problems, unknown phones, a Julius alignment that looks shifted) go to the `log` crate.
pub fn analyze(audio_path: &Path, opts: &AnalyzeOptions) -> Result<Track> {
    if let Some(e) = opts.max_error
        && !(e.is_finite() && e >= 0.0)
    {
        return Err(Error::Parameter(format!("max_error must be ≥ 0, got {e}")));
    }
    let audio = crate::audio::read_audio(audio_path)?;
    let duration = audio.duration_s();
    let acoustic = analyze_acoustic(
        &audio,
        &AcousticOptions {
            fps: opts.fps,
            calibration: opts.calibration.clone(),
            ..AcousticOptions::default()
        },
    )?;
    let mut track = match &opts.alignment {
        None => acoustic,
        Some(path) => {
            let mut al = read_alignment(path, opts.tier.as_deref())?;
            let mut timing = opts.timing.clone();
            timing.fps = opts.fps;
            timing.lead_ms = opts.lead_ms;
            if let Some(map) = &opts.phone_map {
                timing.phones = PhoneMap::with_overrides(map)?;
            }
            if opts.julius_fix {
                let (samples, rate) = julius::read_i16(audio_path)?;
                let rep = julius::repair_zero_strip(&mut al, &samples, rate);
                log::info!(
                    "{}: Julius zero-strip repair: {} runs, {} samples put back, times moved up to {:.1} ms",
                    path.display(),
                    rep.runs,
                    rep.samples_removed,
                    rep.max_shift_s * 1000.0
                );
            } else if al.format.is_julius()
                && julius::looks_like_kit(&al)
                && let Ok((samples, _)) = julius::read_i16(audio_path)
            {
                let runs = julius::find_zero_runs(&samples);
                if !runs.is_empty() {
                    al.warnings.push(format!(
                        "{}: looks like Julius segmentation-kit output, and the audio holds {} runs of zero samples that Julius deletes by default: later labels are early; use --julius-fix",
                        path.display(),
                        runs.len()
                    ));
                }
            }
            if let Some(b) = opts.julius_bias_ms {
                julius::correct_late_bias(&mut al, b);
            }
            check_duration(&mut al, duration, path)?;
            for (phone, line) in unknown_phones(&al, &timing.phones) {
                al.warnings.push(format!(
                    "{}:{line}: unknown phone `{phone}`: shown as a neutral mouth",
                    path.display()
                ));
            }
            for w in &al.warnings {
                log::warn!("{w}");
            }
            track_from_alignment(&al, Some(&acoustic), duration, &timing)?
        }
    };
    if let Some(e) = opts.max_error {
        track.keys = Some(reduce(&track, e));
    }
    track.source = TrackSource {
        audio: Some(audio_path.display().to_string()),
        calibration: opts
            .calibration_path
            .as_ref()
            .map(|p| p.display().to_string()),
        alignment: opts.alignment.as_ref().map(|p| p.display().to_string()),
    };
    Ok(track)
}
