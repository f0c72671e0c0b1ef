//! Vocal-tract-length normalisation: how much higher or lower than the model's average this
//! voice's formants sit, found by maximum likelihood, so that a child, a high voice or a deep
//! one is decoded as if it were average.
//!
//! The front end is run with its filterbank warped by each factor of a grid (see
//! [`super::mfcc::Frontend::with_warp`]); the factor whose features the model explains best
//! (the sum, over the voiced frames, of each frame's best state) wins, refined once on a finer
//! grid around it. Frames where a silence model explains best are left out so that long pauses
//! do not decide, and so are frames of digital silence (every sample the same). The search needs no transcript and no calibration; a long recording is searched
//! on its middle 10 s (one voice per file).

use super::mfcc::{Features, Frontend};
use super::model::AcousticModel;
use super::packed::PackedModel;
use crate::Result;

/// The factors tried first (formants 20 % lower to 66 % higher than average), then ±0.035 around
/// the best. The top three are for voices above the corpus's highest (spk2, about 1.38): a
/// child's, an anime character's, a synthetic voice pitched up. Up to 1.34 only, such voices
/// were decoded at the edge: spk2 played 1.2× faster (formants ×1.2) 53 % right vowels, now
/// 86 %; Praat-transformed held-out voices (`scripts/transform_speakers.py`, spk2 × 1.12 at
/// 400 Hz) 80 → 90 %; the corpus itself 91.4 → 91.3 % (spk2's vowel frames closed 3.8 → 4.0 %).
pub const COARSE: [f64; 11] = [
    0.80, 0.87, 0.94, 1.0, 1.07, 1.15, 1.24, 1.34, 1.44, 1.55, 1.66,
];

/// At most this many frames (evenly spread) are scored per factor.
const MAX_FRAMES: usize = 300;

/// At most this much of a long recording (its middle) is searched: one voice per file.
const MAX_EXCERPT_S: f64 = 10.0;

/// The samples of a signal of `len` samples at `rate` that the search reads: its middle
/// [`MAX_EXCERPT_S`], or all of it when shorter.
pub fn excerpt(len: usize, rate: u32) -> std::ops::Range<usize> {
    let max = (MAX_EXCERPT_S * f64::from(rate)) as usize;
    if len > max {
        let start = (len - max) / 2;
        start..start + max
    } else {
        0..len
    }
}

/// The voice's warp factor (1 = the model's average voice) for samples at the model's rate.
pub fn estimate(model: &AcousticModel, samples: &[f32]) -> Result<f64> {
    let samples = &samples[excerpt(samples.len(), model.conditions.sample_rate)];
    let fe = Frontend::new(&model.conditions)?;
    let packed = PackedModel::new(model);
    // States of the pause models, so that silence does not decide the warp.
    let mut silence = vec![false; model.states.len()];
    for h in model
        .hmms
        .iter()
        .filter(|h| h.name.starts_with("sil") || h.name == "sp")
    {
        for &i in &h.states {
            silence[i] = true;
        }
    }
    // Which frames are speech: judged once, unwarped.
    let base = fe.batch(samples);
    if base.is_empty() {
        return Ok(1.0);
    }
    let step = base.len().div_ceil(MAX_FRAMES).max(1);
    let (shift, window) = (model.conditions.shift, model.conditions.window);
    let picked: Vec<usize> = (0..base.len())
        .step_by(step)
        .filter(|&t| {
            !constant(
                &samples[(t * shift).min(samples.len())..(t * shift + window).min(samples.len())],
            )
        })
        .filter(|&t| !silence[packed.best_any(base.frame(t)).0])
        .collect();
    if picked.len() < 20 {
        return Ok(1.0);
    }
    // Each frame's best state at the previous factor is scored first: its likelihood is a tight
    // floor, so most other states are dropped after a few dimensions.
    let score = |f: &Features| -> f64 {
        picked
            .iter()
            .filter(|t| **t < f.len())
            .map(|&t| f64::from(packed.best_any(f.frame(t)).1))
            .sum()
    };
    let eval = |w: f64| -> Result<f64> {
        let f = fe.clone().with_warp(w)?.batch(samples);
        Ok(score(&f))
    };
    let mut best = (f64::NEG_INFINITY, 1.0);
    for &w in &COARSE {
        let s = eval(w)?;
        if s > best.0 {
            best = (s, w);
        }
    }
    let centre = best.1;
    for d in [-0.035, 0.035] {
        let w = centre + d;
        let s = eval(w)?;
        if s > best.0 {
            best = (s, w);
        }
    }
    Ok(best.1)
}

/// Whether every sample of a frame is the same: digital silence (after the offset is taken
/// out). It says nothing of the voice, and its features, the cepstral mean's opposite, move
/// with the warp: counted, a line whose pauses were zeros was warped far too high (spk1, about
/// 0.97, at 1.66 with the grid's top there).
fn constant(frame: &[f32]) -> bool {
    frame.windows(2).all(|w| w[0] == w[1])
}
