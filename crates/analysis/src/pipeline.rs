//! The analysis pipeline: audio (+ optional alignment) → a finished [`Track`].
//!
//! Reads the audio, runs the acoustic analysis, and, when an alignment is given, reads it (reader
//! by content), repairs Julius's zero stripping if asked, and runs the timing model with the
//! acoustic track informing vowel openness. Keys are reduced when `max_error` is given.

use crate::acoustic::AcousticOptions;
use crate::align::Alignment;
use crate::align::{Format, check_duration, read_alignment};
use crate::am::aligner::{AlignOptions, align_features};
use crate::am::mfcc::Features;
use crate::am::model::AcousticModel;
use crate::am::phoneloop::{LoopOptions, decode_features};
use crate::am::{binhmm, kana, recognize};
use crate::calibration::Calibration;
use crate::julius;
use crate::keyframes::reduce;
use crate::phones::PhoneMap;
use crate::timing::{TimingOptions, shift_track, track_from_alignment, unknown_phones};
use crate::track::{Track, TrackSource};
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::Arc;

mod passes;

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
    /// Reduce to keys within this error (weights), e.g. 0.02.
    pub max_error: Option<f32>,
    /// Put back the time Julius's zero stripping (its default) deleted, when the alignment is
    /// Julius output: a `-palign` log, or a `.lab` on the kit's 10 ms + 12.5 ms grid. Other
    /// alignments are never touched. Default on.
    pub julius_fix: bool,
    /// Also subtract the kit's late bias (ms), e.g. [`julius::JULIUS_LATE_BIAS_MS`]. Off by
    /// default: on the corpus it moves boundaries closer to the truth but does not improve the
    /// frame metrics (see the crate's README).
    pub julius_bias_ms: Option<f64>,
    /// A per-character phone map laid over the built-in one.
    pub phone_map: Option<PathBuf>,
    /// The timing parameters (`fps` above takes precedence). `timing.lead_ms` (visual lead,
    /// default [`crate::timing::DEFAULT_LEAD_MS`]) and `timing.shift_ms` apply
    /// to the acoustic track alone too (no alignment, transcript or phone loop), as a plain
    /// shift ([`shift_track`]).
    pub timing: TimingOptions,
    /// What the audio says, in kana or romaji: aligned with the built-in acoustic model (instead
    /// of `alignment`).
    pub transcript: Option<TranscriptText>,
    /// Without an alignment or transcript, find the phones with the acoustic model's phone loop
    /// (speaker-independent; default on). Off: vowels from the spectrum against `calibration`
    /// (or the built-in voice) and closures from the level, as the streaming analyser does.
    pub phone_loop: bool,
    /// An acoustic model of your own (Julius `.binhmm` or HTK MMF; `None`: the bundled one).
    pub model: Option<Arc<AcousticModel>>,
    /// Bring the audio to a standard level first (its 95th-percentile frame at −20 dBFS, DC
    /// offset out; default on), so the level a line was recorded at does not matter. Off: the
    /// audio as recorded, as live input sees it (which cannot know a whole take's level in
    /// advance); with `phone_loop` off and no lead the track is then the streaming
    /// analyser's ([`crate::stream`]) frame for frame.
    pub normalise_level: bool,
    /// Take the room's late reverberation out of what the acoustic model hears
    /// ([`crate::am::dereverb`]; default off): lines recorded at a distance or in a live room
    /// otherwise lose their closures (on such lines it brings back 6–8 points of them); on dry
    /// ones it moves right vowels by up to 2 points either way. Costs a pass over the file.
    pub dereverb: bool,
}

/// A transcript and where it came from (a file name, or `--text`), for messages.
#[derive(Debug, Clone, PartialEq)]
pub struct TranscriptText {
    pub text: String,
    pub source: String,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        Self {
            fps: 30.0,
            calibration: None,
            calibration_path: None,
            alignment: None,
            tier: None,
            max_error: None,
            julius_fix: true,
            julius_bias_ms: None,
            phone_map: None,
            timing: TimingOptions::default(),
            transcript: None,
            phone_loop: true,
            model: None,
            normalise_level: true,
            dereverb: false,
        }
    }
}

/// Julius (and the segmentation-kit) only reads 16 kHz audio.
const JULIUS_RATE: u32 = 16_000;

/// A track and what it was made from: the result of [`analyze_detailed`].
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    pub track: Track,
    /// The phones the track was timed from: the alignment file after its repairs, the
    /// transcript aligned by the acoustic model, or the phone loop's; `None` on the spectral
    /// path (no alignment, no transcript, phone loop off).
    pub phones: Option<Alignment>,
    /// Every warning of the run, one line each, in order (also sent to `log`): tolerated
    /// alignment problems, unknown phones, marks the transcript ignored, and the aligner's
    /// report of phones that do not fit the audio (which phone, where).
    pub warnings: Vec<String>,
}

/// Analyses `audio_path` into a track (see the module docs). Warnings (tolerated alignment
/// problems, unknown phones, a Julius alignment that looks shifted) go to the `log` crate;
/// [`analyze_detailed`] returns them too, with the phones.
pub fn analyze(audio_path: &Path, opts: &AnalyzeOptions) -> Result<Track> {
    analyze_detailed(audio_path, opts).map(|a| a.track)
}

/// [`analyze`], also returning the phones the track was timed from and the run's warnings: what
/// an editor shows beside the track.
pub fn analyze_detailed(audio_path: &Path, opts: &AnalyzeOptions) -> Result<Analysis> {
    if let Some(e) = opts.max_error
        && !(e.is_finite() && e >= 0.0)
    {
        return Err(Error::Parameter(format!("max_error must be ≥ 0, got {e}")));
    }
    // An alignment file is read first: Julius output needs the zero runs of the samples as read
    // (only Julius output: other formats never pay for the scan).
    let file_al = opts
        .alignment
        .as_ref()
        .map(|p| read_alignment_file(p, opts))
        .transpose()?;
    let model: Option<&AcousticModel> =
        if file_al.is_none() && (opts.transcript.is_some() || opts.phone_loop) {
            Some(match &opts.model {
                Some(m) => m,
                None => binhmm::bundled()?,
            })
        } else {
            None
        };
    let warp = if opts.transcript.is_some() {
        AlignOptions::default().vtln
    } else {
        LoopOptions::default().vtln
    };
    // The audio is read in passes, its DC offset removed and brought to a standard level, so
    // that a line recorded 40 dB quieter gives the same track (every threshold downstream is
    // then relative to the speech), and the whole signal is never held (`passes`).
    let acoustic_opts = AcousticOptions {
        fps: opts.fps,
        calibration: opts.calibration.clone(),
        ..AcousticOptions::default()
    };
    let read = passes::read(
        audio_path,
        &passes::Wanted {
            acoustic: &acoustic_opts,
            normalise_level: opts.normalise_level,
            zero_runs: matches!(&file_al, Some((_, true))),
            model: model.map(|m| (m, warp)),
            dereverb: opts.dereverb,
        },
    )?;
    let (acoustic, duration, runs) = (read.acoustic, read.duration_s, read.runs);
    let features = read.features.zip(model);
    let timing = timing_options(opts)?;
    let al = match (&opts.alignment, file_al, &opts.transcript) {
        (Some(path), Some(file), _) => Some(alignment_file(
            audio_path, path, file, duration, &timing, opts, runs,
        )?),
        (_, _, Some(t)) => Some(model_phones(features, duration, audio_path, Some(t))?),
        (_, _, None) if opts.phone_loop => {
            let mut al = model_phones(features, duration, audio_path, None)?;
            if opts.calibration.is_some() {
                fuse_calibrated_vowels(&mut al, &acoustic);
            }
            Some(al)
        }
        (_, _, None) => None,
    };
    let mut track = match &al {
        None => shift_track(&acoustic, opts.timing.shift_ms, opts.timing.lead_ms)?,
        Some(al) => track_from_alignment(al, Some(&acoustic), duration, &timing)?,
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
        alignment: match (&opts.alignment, &opts.transcript) {
            (Some(p), _) => Some(p.display().to_string()),
            (None, Some(t)) => Some(format!("{} (aligned by kuchipaku)", t.source)),
            (None, None) if opts.phone_loop => Some("phone loop (kuchipaku)".into()),
            (None, None) => None,
        },
    };
    let warnings = al.as_ref().map(|a| a.warnings.clone()).unwrap_or_default();
    Ok(Analysis {
        track,
        phones: al,
        warnings,
    })
}

/// The timing options of a run: `opts.timing` at `opts.fps`, with the character's phone map.
fn timing_options(opts: &AnalyzeOptions) -> Result<TimingOptions> {
    let mut timing = opts.timing.clone();
    timing.fps = opts.fps;
    if let Some(map) = &opts.phone_map {
        timing.phones = PhoneMap::with_overrides(map)?;
    }
    Ok(timing)
}

/// The alignment-file half of [`analyze`] on an acoustic track already made: reads `alignment`
/// (reader by content), repairs and checks it as [`analyze`] does, and runs the timing model
/// with `acoustic` (the acoustic track of `audio_path` at `opts.fps`) informing vowel openness.
/// No key reduction, no `source`. An evaluation can run several alignments and timing options
/// over one acoustic analysis (`tests/corpus_eval.rs`).
pub fn track_with_alignment(
    audio_path: &Path,
    alignment: &Path,
    acoustic: &Track,
    opts: &AnalyzeOptions,
) -> Result<Track> {
    let timing = timing_options(opts)?;
    let duration = acoustic.duration_s;
    let file = read_alignment_file(alignment, opts)?;
    let al = alignment_file(audio_path, alignment, file, duration, &timing, opts, None)?;
    track_from_alignment(&al, Some(acoustic), duration, &timing)
}

/// Reads an alignment file (reader by content): the alignment, and whether it is Julius output
/// (whose zero-strip [`alignment_file`] repairs).
fn read_alignment_file(path: &Path, opts: &AnalyzeOptions) -> Result<(Alignment, bool)> {
    let al = read_alignment(path, opts.tier.as_deref())?;
    let is_julius = al.format == Format::JuliusPalign
        || al.format == Format::Lab && julius::looks_like_kit(&al);
    Ok((al, is_julius))
}

/// Applies the Julius repairs and checks (see [`analyze`]) to an alignment read from `path`
/// ([`read_alignment_file`]); `runs` are the audio's zero runs ([`zero_runs`]), found here from
/// `audio_path` when `None` and the file is Julius output.
fn alignment_file(
    audio_path: &Path,
    path: &Path,
    (mut al, is_julius): (Alignment, bool),
    duration: f64,
    timing: &TimingOptions,
    opts: &AnalyzeOptions,
    runs: Option<(Vec<julius::ZeroRun>, bool)>,
) -> Result<Alignment> {
    if is_julius {
        let (runs, exact) = match runs {
            Some(r) => r,
            None => passes::scan(audio_path, true)?.runs.unwrap_or_default(),
        };
        if runs.is_empty() {
            // Nothing was stripped: the labels are on the audio's timeline already.
        } else if opts.julius_fix {
            let rep = julius::repair_with_runs(&mut al, &runs, JULIUS_RATE);
            log::info!(
                "{}: Julius zero-strip repair: {} runs, {} samples put back, times moved up to {:.1} ms",
                path.display(),
                rep.runs,
                rep.samples_removed,
                rep.max_shift_s * 1000.0
            );
            if !exact {
                al.warnings.push(format!(
                    "{}: the audio is not the 16 kHz 16-bit WAV Julius read; zero runs were found on a 16-bit rendering of it, so the repair may be off by a few samples",
                    audio_path.display()
                ));
            }
        } else {
            al.warnings.push(format!(
                "{}: Julius output, and the audio holds {} runs of zero samples that Julius deletes by default: later labels are early (the Julius fix is off)",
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
    Ok(al)
}

/// Phones from the acoustic model: the transcript aligned, or the phone loop without one, on the
/// model's `features` of the audio (`duration` seconds).
fn model_phones(
    features: Option<(Features, &AcousticModel)>,
    duration: f64,
    audio_path: &Path,
    transcript: Option<&TranscriptText>,
) -> Result<Alignment> {
    let Some((f, model)) = features else {
        return Err(Error::Parameter(
            "internal: the acoustic model's features were not made".into(),
        ));
    };
    let source = audio_path.display().to_string();
    let phones = match transcript {
        Some(t) => {
            let tr = kana::parse(&t.text, &t.source)?;
            let mut aligned = align_features(
                model,
                &f.data,
                f.dim,
                duration,
                &recognize::words(&tr),
                &AlignOptions::default(),
                &source,
            )?;
            aligned.warnings.splice(0..0, tr.warnings);
            aligned
        }
        None => decode_features(
            model,
            &f.data,
            f.dim,
            duration,
            &LoopOptions::default(),
            &source,
        )?,
    };
    for w in &phones.warnings {
        log::warn!("{w}");
    }
    Ok(phones.to_alignment())
}

/// How much the phone loop's own vowel counts against the calibrated spectrum's mean weights
/// when they disagree (see [`fuse_calibrated_vowels`]).
const LOOP_VOWEL_PRIOR: f32 = 0.35;

/// With a speaker calibration, each vowel the phone loop found takes the vowel that the
/// calibrated spectral weights favour over its frames, the loop's own choice counting
/// [`LOOP_VOWEL_PRIOR`] extra: the loop's timing and closures, the calibration's vowel identity
/// where it is sure.
fn fuse_calibrated_vowels(al: &mut Alignment, acoustic: &Track) {
    const V: [&str; 5] = ["a", "i", "u", "e", "o"];
    for seg in &mut al.segments {
        let base = seg.phone.trim_end_matches(':');
        let Some(own) = V.iter().position(|v| *v == base) else {
            continue;
        };
        let long = seg.phone.ends_with(':');
        let (a, b) = (acoustic.frame_at(seg.start), acoustic.frame_at(seg.end));
        let frames =
            &acoustic.weights[a.min(acoustic.weights.len())..b.min(acoustic.weights.len())];
        if frames.is_empty() {
            continue;
        }
        let mut score = [0f32; 5];
        for f in frames {
            for (s, w) in score.iter_mut().zip(f.iter()) {
                *s += w / frames.len() as f32;
            }
        }
        score[own] += LOOP_VOWEL_PRIOR;
        let best = (0..5)
            .max_by(|&x, &y| score[x].total_cmp(&score[y]))
            .unwrap_or(own);
        if best != own {
            seg.phone = format!("{}{}", V[best], if long { ":" } else { "" });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_wav(path: &Path, samples: &[i16], channels: u16) {
        let spec = hound::WavSpec {
            channels,
            sample_rate: JULIUS_RATE,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let mut w = hound::WavWriter::create(path, spec).unwrap();
        for s in samples {
            w.write_sample(*s).unwrap();
        }
        w.finalize().unwrap();
    }

    /// The zero runs come from the pipeline's first pass over the audio, and equal what
    /// Julius's own 16-bit reader sees in the same file, to the sample; found block by block,
    /// the same runs as over the whole signal.
    #[test]
    fn zero_runs_from_the_one_read_equal_julius_reader() {
        let dir = std::env::temp_dir().join(format!("kp_zero_runs_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // A tone with digital silence, runs of −32767 and a mixed run.
        let mut s: Vec<i16> = (0..16000)
            .map(|i| ((i as f32 * 0.07).sin() * 9000.0) as i16 | 1)
            .collect();
        s[2000..2600].fill(0);
        s[5000..5100].fill(-32767);
        s[9000..9300].fill(0);
        s[9300..9500].fill(-32767);
        let mono = dir.join("mono.wav");
        write_wav(&mono, &s, 1);
        let (julius_view, rate) = julius::read_i16(&mono).unwrap();
        assert_eq!(rate, JULIUS_RATE);
        let want = julius::find_zero_runs(&julius_view);
        assert_eq!(want.len(), 3, "{want:?}");
        assert_eq!(
            passes::scan(&mono, true).unwrap().runs,
            Some((want.clone(), true))
        );
        let mut finder = julius::ZeroRunFinder::default();
        for block in julius_view.chunks(777) {
            finder.push(block);
        }
        assert_eq!(finder.finish(), want);

        // Stereo (both channels alike) is downmixed: the same runs, no longer exact.
        let stereo: Vec<i16> = s.iter().flat_map(|v| [*v, *v]).collect();
        let st = dir.join("stereo.wav");
        write_wav(&st, &stereo, 2);
        assert_eq!(passes::scan(&st, true).unwrap().runs, Some((want, false)));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
