//! Vowel identity from the spectral envelope: a Gaussian model per vowel (the speaker's
//! calibrated mean cepstrum, a shared diagonal variance), giving soft posteriors over a i u e o
//! and the distance to the nearest vowel (how vowel-like the frame is at all).

use crate::calibration::Calibration;
use crate::features::N_CEPS;
use crate::{Error, Result};

/// How far sentence vowels are from the centre of the speaker's vowel space, relative to the
/// calibrated (isolated) ones. Measured, audio alone, right vowel: 1.0 (no reduction) 88.1 % on
/// the development corpus (spk2 80.5 %) and 89.7 % on eight transformed speakers; 0.6: 89.9 %
/// (spk2 84.2 %) and 91.9 %, every speaker better; closures 90.0 → 88.9 %. (0.5 was a little
/// better still; 0.6 keeps the soft weights nearer the calibration.)
pub const REDUCTION: f32 = 0.6;

/// Calibrated vowel classifier.
#[derive(Debug, Clone, PartialEq)]
pub struct VowelModel {
    means: [[f32; N_CEPS]; 5],
    inv_var: [f32; N_CEPS],
    /// Softmax temperature on the squared distances (≥ 1 softens).
    pub temperature: f32,
}

/// The classifier's view of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VowelScores {
    /// Posterior of a i u e o, summing to 1.
    pub posterior: [f32; 5],
    /// Squared normalised distance to the nearest vowel mean, per coefficient (≈1 inside a
    /// vowel cluster).
    pub nearest_d2: f32,
}

impl VowelModel {
    /// Builds the model from a calibration (the five vowels in `a i u e o` order).
    pub fn from_calibration(cal: &Calibration) -> Result<Self> {
        let mut means = [[0f32; N_CEPS]; 5];
        for (m, v) in means.iter_mut().zip(&cal.vowels) {
            if v.mfcc_mean.len() != N_CEPS {
                return Err(Error::Parameter(format!(
                    "calibration has {} cepstral coefficients, this version uses {N_CEPS}",
                    v.mfcc_mean.len()
                )));
            }
            m.copy_from_slice(&v.mfcc_mean);
        }
        if cal.vowels.len() != 5 || cal.mfcc_var.len() != N_CEPS {
            return Err(Error::Parameter(
                "calibration must hold five vowels and their variance".into(),
            ));
        }
        // Vowels in connected speech are reduced: shorter, coarticulated, nearer the centre of
        // the vowel space than the isolated ones of the calibration. The model's means are the
        // calibrated ones moved towards their centroid by REDUCTION.
        let shrink = REDUCTION;
        let mut centre = [0f32; N_CEPS];
        for m in &means {
            for (c, v) in centre.iter_mut().zip(m) {
                *c += v / 5.0;
            }
        }
        for m in means.iter_mut() {
            for (v, c) in m.iter_mut().zip(&centre) {
                *v = c + shrink * (*v - c);
            }
        }
        let mut inv_var = [0f32; N_CEPS];
        for (iv, v) in inv_var.iter_mut().zip(&cal.mfcc_var) {
            *iv = 1.0 / v.max(1e-3);
        }
        Ok(Self {
            means,
            inv_var,
            temperature: 4.0,
        })
    }

    /// Posteriors and vowel distance of one cepstrum. Never NaN for finite input.
    pub fn scores(&self, mfcc: &[f32; N_CEPS]) -> VowelScores {
        let mut d2 = [0f32; 5];
        for (d, m) in d2.iter_mut().zip(&self.means) {
            *d = mfcc
                .iter()
                .zip(m)
                .zip(&self.inv_var)
                .map(|((x, mu), iv)| (x - mu) * (x - mu) * iv)
                .sum::<f32>()
                / N_CEPS as f32;
        }
        let best = d2.iter().copied().fold(f32::INFINITY, f32::min);
        let mut post = [0f32; 5];
        let scale = 0.5 * N_CEPS as f32 / self.temperature;
        for (p, d) in post.iter_mut().zip(&d2) {
            *p = (-(d - best) * scale).exp();
        }
        let sum: f32 = post.iter().sum();
        if !(sum.is_finite() && sum > 0.0) {
            return VowelScores {
                posterior: [0.2; 5],
                nearest_d2: f32::MAX,
            };
        }
        for p in &mut post {
            *p /= sum;
        }
        VowelScores {
            posterior: post,
            nearest_d2: if best.is_finite() { best } else { f32::MAX },
        }
    }
}
