//! Speaker calibration from the five vowels あいうえお: the speaker's mean cepstrum per vowel,
//! the within-vowel variance, level and formants, and the formant ceiling that suits the voice.
//! Saved as versioned, human-readable JSON.

use crate::audio::{Audio, read_audio};
use crate::features::{
    ANALYSIS_RATE, FeatureExtractor, HIGH_SPLIT_HZ, N_CEPS, WINDOW_S, window_len,
};
use crate::formant::{FormantOptions, analyze_formants_ceiling};
use crate::{Error, Result, VOWELS};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Version of the calibration JSON written by this crate.
pub const CALIBRATION_VERSION: u32 = 1;
/// Step of the calibration analysis (s).
const STEP_S: f64 = 0.005;
/// A clip whose loudest frame is below this has no usable vowel.
const SILENT_DB: f32 = -55.0;

/// What was learned from one vowel recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VowelProfile {
    /// `a`, `i`, `u`, `e` or `o`.
    pub vowel: String,
    /// The recording it came from, as given.
    pub source: String,
    /// Mean mel cepstrum c1…c12 over the steady part.
    pub mfcc_mean: Vec<f32>,
    /// Frames (5 ms step) in the steady part.
    pub frames: usize,
    /// Mean RMS level of the steady part (dBFS).
    pub loudness_db: f32,
    /// Mean share of energy above the calibration's `high_split_hz` in the steady part (dB);
    /// nasal murmurs are far below.
    #[serde(default)]
    pub high_ratio_db: f32,
    /// Median F1–F3 (Hz) of the steady part at the chosen ceiling, for people and checks.
    pub formants_hz: [Option<f32>; 3],
    /// Start and end of the steady part in the recording (s).
    pub steady_s: [f64; 2],
}

/// A speaker's calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    pub version: u32,
    /// Sample rate and window of the features (must match this crate's analysis).
    pub analysis_rate: u32,
    pub window_s: f64,
    /// The five vowels, in `a i u e o` order.
    pub vowels: Vec<VowelProfile>,
    /// Pooled within-vowel variance of each cepstral coefficient.
    pub mfcc_var: Vec<f32>,
    /// Mean level of the five vowels (dBFS): the starting speech level.
    pub level_db: f32,
    /// Formant ceiling (Hz) that gave the steadiest tracks on these recordings.
    pub formant_ceiling_hz: f64,
    /// Where the high band of the murmur test started when this was made (Hz): the analysis
    /// of this speaker's speech uses the same. Files from before the field was written used
    /// 1 kHz.
    #[serde(default = "legacy_high_split_hz")]
    pub high_split_hz: f64,
}

fn legacy_high_split_hz() -> f64 {
    1000.0
}

struct Clip {
    frames: Vec<[f32; N_CEPS]>,
    loudness: f32,
    high_ratio: f32,
    steady: [f64; 2],
}

fn cal_err(path: &Path, m: impl Into<String>) -> Error {
    Error::Calibration {
        path: path.to_owned(),
        message: m.into(),
    }
}

/// The steady vowel of a clip: the longest run of frames within 15 dB of the peak, its centre 70 %.
fn steady_part(audio: &Audio, path: &Path) -> Result<Clip> {
    let x = audio.resampled(ANALYSIS_RATE)?;
    let n = window_len();
    let hop = (STEP_S * f64::from(ANALYSIS_RATE)).round() as usize;
    let mut ex = FeatureExtractor::new();
    let mut feats = Vec::new();
    let mut start = 0;
    while start + n <= x.samples.len() {
        feats.push(ex.features(&x.samples[start..start + n]));
        start += hop;
    }
    let peak = feats
        .iter()
        .map(|f| f.loudness_db)
        .fold(-120.0f32, f32::max);
    if feats.is_empty() {
        return Err(cal_err(path, "recording is too short for a vowel"));
    }
    if peak < SILENT_DB {
        return Err(cal_err(
            path,
            format!("recording is silent (peak level {peak:.1} dBFS)"),
        ));
    }
    let (mut best, mut run_start) = ((0usize, 0usize), None);
    for (i, f) in feats
        .iter()
        .enumerate()
        .chain(std::iter::once((feats.len(), &feats[0])))
    {
        let loud = i < feats.len() && f.loudness_db >= peak - 15.0;
        match (loud, run_start) {
            (true, None) => run_start = Some(i),
            (false, Some(s)) => {
                if i - s > best.1 - best.0 {
                    best = (s, i);
                }
                run_start = None;
            }
            _ => {}
        }
    }
    let len = best.1 - best.0;
    let (a, b) = (best.0 + len * 3 / 20, best.1 - len * 3 / 20);
    if b <= a + 2 {
        return Err(cal_err(
            path,
            format!(
                "no steady vowel found (loud part {:.0} ms)",
                len as f64 * STEP_S * 1000.0
            ),
        ));
    }
    let part = &feats[a..b];
    let t = |i: usize| (i * hop + n / 2) as f64 / f64::from(ANALYSIS_RATE);
    Ok(Clip {
        frames: part.iter().map(|f| f.mfcc).collect(),
        loudness: part.iter().map(|f| f.loudness_db).sum::<f32>() / part.len() as f32,
        high_ratio: part.iter().map(|f| f.high_ratio_db).sum::<f32>() / part.len() as f32,
        steady: [t(a), t(b - 1)],
    })
}

fn median(mut v: Vec<f32>) -> Option<f32> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f32::total_cmp);
    Some(v[v.len() / 2])
}

impl Calibration {
    /// Learns a speaker from recordings of `a i u e o`, in that order.
    ///
    /// Fails, naming the file, when a recording is unreadable, silent or has no steady vowel, and
    /// when two recordings are so alike that they cannot be different vowels or one is plainly
    /// not the vowel it claims (its nearest calibrated vowel is another one by its formants).
    pub fn from_recordings(paths: [&Path; 5]) -> Result<Calibration> {
        let mut audios = Vec::with_capacity(5);
        let mut clips = Vec::with_capacity(5);
        for p in paths {
            let a = read_audio(p)?;
            clips.push(steady_part(&a, p)?);
            audios.push(a);
        }
        let means: Vec<Vec<f32>> = clips
            .iter()
            .map(|c| {
                (0..N_CEPS)
                    .map(|k| c.frames.iter().map(|f| f[k]).sum::<f32>() / c.frames.len() as f32)
                    .collect()
            })
            .collect();
        let mut var = vec![0f32; N_CEPS];
        let mut count = 0usize;
        for (c, m) in clips.iter().zip(&means) {
            for f in &c.frames {
                for k in 0..N_CEPS {
                    var[k] += (f[k] - m[k]).powi(2);
                }
                count += 1;
            }
        }
        // The within-vowel spread of isolated vowels is far smaller than in running speech;
        // a floor at a fraction of the between-vowel spread keeps posteriors soft.
        let grand: Vec<f32> = (0..N_CEPS)
            .map(|k| means.iter().map(|m| m[k]).sum::<f32>() / 5.0)
            .collect();
        for k in 0..N_CEPS {
            let between = means.iter().map(|m| (m[k] - grand[k]).powi(2)).sum::<f32>() / 5.0;
            var[k] = (var[k] / count.max(1) as f32).max(0.25 * between).max(1e-3);
        }
        // Two recordings of the same vowel: their means are within the within-vowel spread.
        for i in 0..5 {
            for j in i + 1..5 {
                let d2: f32 = (0..N_CEPS)
                    .map(|k| (means[i][k] - means[j][k]).powi(2) / var[k])
                    .sum::<f32>()
                    / N_CEPS as f32;
                if d2 < 0.5 {
                    return Err(cal_err(
                        paths[j],
                        format!(
                            "sounds like the same vowel as {} (/{}/), expected /{}/",
                            paths[i].display(),
                            VOWELS[i],
                            VOWELS[j]
                        ),
                    ));
                }
            }
        }
        let (ceiling, formants) = calibration_formants(&audios, &clips)?;
        let high: Vec<f32> = clips.iter().map(|c| c.high_ratio).collect();
        check_formant_order(&formants, &high, &paths)?;
        let vowels = (0..5)
            .map(|i| VowelProfile {
                vowel: VOWELS[i].to_owned(),
                source: paths[i].display().to_string(),
                mfcc_mean: means[i].clone(),
                frames: clips[i].frames.len(),
                loudness_db: clips[i].loudness,
                high_ratio_db: clips[i].high_ratio,
                formants_hz: formants[i],
                steady_s: clips[i].steady,
            })
            .collect();
        Ok(Calibration {
            version: CALIBRATION_VERSION,
            analysis_rate: ANALYSIS_RATE,
            window_s: WINDOW_S,
            vowels,
            mfcc_var: var,
            level_db: clips.iter().map(|c| c.loudness).sum::<f32>() / 5.0,
            formant_ceiling_hz: ceiling,
            high_split_hz: HIGH_SPLIT_HZ,
        })
    }

    /// The built-in calibration used when none is given: the lead's sample speaker (`spk1`,
    /// a lowered Mei TTS voice, CC-BY 3.0 © Nagoya Institute of Technology), made by
    /// `cargo run -p kuchipaku-analysis --example make_default_calibration`.
    pub fn default_speaker() -> Result<Self> {
        let c: Calibration = serde_json::from_str(include_str!("calibration/default_speaker.json"))
            .map_err(|e| cal_err(Path::new("<built-in calibration>"), e.to_string()))?;
        c.validate()
            .map_err(|m| cal_err(Path::new("<built-in calibration>"), m))?;
        Ok(c)
    }

    /// The lowest high-band share of the five vowels (dB): the reference for murmur detection.
    pub fn min_high_ratio_db(&self) -> f32 {
        self.vowels
            .iter()
            .map(|v| v.high_ratio_db)
            .fold(f32::INFINITY, f32::min)
    }

    /// Reads a calibration JSON, checking version and shape.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })?;
        let c: Calibration = serde_json::from_str(&text)
            .map_err(|e| cal_err(path, format!("not a kuchipaku calibration: {e}")))?;
        if c.version > CALIBRATION_VERSION {
            return Err(cal_err(
                path,
                format!(
                    "calibration version {} is newer than this kuchipaku understands",
                    c.version
                ),
            ));
        }
        c.validate().map_err(|m| cal_err(path, m))?;
        Ok(c)
    }

    fn validate(&self) -> std::result::Result<(), String> {
        if !(self.high_split_hz.is_finite() && (200.0..=2500.0).contains(&self.high_split_hz)) {
            return Err(format!(
                "high_split_hz {} is outside 200..=2500 Hz",
                self.high_split_hz
            ));
        }
        if self.analysis_rate != ANALYSIS_RATE || (self.window_s - WINDOW_S).abs() > 1e-9 {
            return Err(format!(
                "made for {} Hz / {} s analysis, this version uses {ANALYSIS_RATE} Hz / {WINDOW_S} s: calibrate again",
                self.analysis_rate, self.window_s
            ));
        }
        let names: Vec<&str> = self.vowels.iter().map(|v| v.vowel.as_str()).collect();
        if names != VOWELS {
            return Err(format!(
                "vowels must be a i u e o in order, found {names:?}"
            ));
        }
        if self.vowels.iter().any(|v| v.mfcc_mean.len() != N_CEPS) || self.mfcc_var.len() != N_CEPS
        {
            return Err(format!("expected {N_CEPS} cepstral coefficients per vowel"));
        }
        let finite = self
            .vowels
            .iter()
            .flat_map(|v| v.mfcc_mean.iter())
            .chain(&self.mfcc_var)
            .all(|v| v.is_finite());
        if !finite || self.mfcc_var.iter().any(|v| *v <= 0.0) || !self.level_db.is_finite() {
            return Err("contains non-finite or non-positive values".into());
        }
        Ok(())
    }

    /// Writes the JSON atomically: to a temporary file beside `path`, fsync, rename.
    pub fn save(&self, path: &Path) -> Result<()> {
        let io = |source| Error::Io {
            path: path.to_owned(),
            source,
        };
        let text = serde_json::to_string_pretty(self).map_err(|e| cal_err(path, e.to_string()))?;
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "calibration".into());
        let tmp: PathBuf = dir.join(format!(".{name}.tmp{}", std::process::id()));
        let result = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(text.as_bytes())?;
            f.write_all(b"\n")?;
            f.sync_all()?;
            std::fs::rename(&tmp, path)
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result.map_err(io)
    }
}

/// Picks the formant ceiling (the one most clips choose, FormantPath-style) and measures each
/// vowel's formants over its steady part at that ceiling.
fn calibration_formants(audios: &[Audio], clips: &[Clip]) -> Result<(f64, Vec<[Option<f32>; 3]>)> {
    let auto = FormantOptions {
        auto_ceiling: true,
        ..FormantOptions::default()
    };
    let mut votes: Vec<(f64, usize)> = Vec::new();
    for a in audios {
        let (_, c) = analyze_formants_ceiling(a, &auto)?;
        match votes.iter_mut().find(|v| (v.0 - c).abs() < 1.0) {
            Some(v) => v.1 += 1,
            None => votes.push((c, 1)),
        }
    }
    // Ties go to the ceiling nearest the default.
    votes.sort_by(|x, y| {
        y.1.cmp(&x.1).then(
            (x.0 - auto.max_formant_hz)
                .abs()
                .total_cmp(&(y.0 - auto.max_formant_hz).abs()),
        )
    });
    let ceiling = votes.first().map_or(auto.max_formant_hz, |v| v.0);
    let fixed = FormantOptions {
        auto_ceiling: false,
        max_formant_hz: ceiling,
        ..FormantOptions::default()
    };
    let mut formants = Vec::with_capacity(audios.len());
    for (a, c) in audios.iter().zip(clips) {
        let (frames, _) = analyze_formants_ceiling(a, &fixed)?;
        let inside: Vec<_> = frames
            .iter()
            .filter(|f| f.time >= c.steady[0] && f.time <= c.steady[1])
            .collect();
        formants.push([0, 1, 2].map(|k| median(inside.iter().filter_map(|f| f.f[k]).collect())));
    }
    Ok((ceiling, formants))
}

/// Rejects a set whose formants contradict the vowel labels in ways no voice produces. Formant
/// tracks of high voices are unreliable, so each rule needs two cues that agree: /a/ is rejected
/// when its F1 is below that of /i/ or /u/ *and* of /o/. An /i/ whose F2 and high-band energy are
/// both below /o/'s is only warned about: the high voice of the corpus (f0 ≈ 450 Hz) does that.
fn check_formant_order(f: &[[Option<f32>; 3]], high: &[f32], paths: &[&Path; 5]) -> Result<()> {
    let f1 = |i: usize| f[i][0];
    let f2 = |i: usize| f[i][1];
    let bad = |i: usize, why: String| {
        Err(cal_err(
            paths[i],
            format!("does not sound like /{}/: {why}", VOWELS[i]),
        ))
    };
    if let (Some(a), Some(i), Some(u), Some(o)) = (f1(0), f1(1), f1(2), f1(4))
        && a < i.max(u) * 0.9
        && a < o
    {
        return bad(
            0,
            format!("F1 {a:.0} Hz is below /i/ ({i:.0}) or /u/ ({u:.0}), and /o/ ({o:.0})"),
        );
    }
    if let (Some(i), Some(o)) = (f2(1), f2(4))
        && i < o
        && high[1] < high[4]
    {
        log::warn!(
            "{}: F2 {i:.0} Hz is below /o/ ({o:.0}) and so is its high-band energy; is it /i/?",
            paths[1].display()
        );
    }
    Ok(())
}
