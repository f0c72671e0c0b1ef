//! Spectral features of one short frame for vowel and closure decisions: mel-frequency cepstral
//! coefficients (the spectral envelope shape, independent of level), the level, and the share of
//! energy above [`HIGH_SPLIT_HZ`] (low in nasal murmurs and voice bars).
//!
//! All features are computed at [`ANALYSIS_RATE`] on a Hann window of [`WINDOW_S`].

use crate::frame::hann_window;
use realfft::num_complex::Complex32;
use realfft::{RealFftPlanner, RealToComplex};
use std::sync::Arc;

/// Internal sample rate of the acoustic analysis.
pub const ANALYSIS_RATE: u32 = 16_000;
/// Analysis window (s): two pitch periods at 80 Hz, short enough for 10 ms events.
pub const WINDOW_S: f64 = 0.025;
/// Number of cepstral coefficients (c1…cN; c0 is level and left out). Few coefficients keep
/// only the coarse envelope: on development speakers 8–10 told vowels apart best (12: −8 points,
/// 16: −12), because finer detail follows the harmonics and coarticulation, not the vowel.
pub const N_CEPS: usize = 10;
/// Many narrow mel bands before the cepstral truncation: on development speakers 48 bands beat
/// 26 by 2–3 points of vowel accuracy (the truncated cepstrum is then a smoother envelope).
const N_MEL: usize = 48;
const FFT_LEN: usize = 512;
const MEL_LO_HZ: f64 = 80.0;
const MEL_HI_HZ: f64 = 5500.0;
/// Where the high band of the murmur test starts (Hz). Nasal murmurs and voice bars keep their
/// energy below it, vowels have F2 (and for back vowels F1's upper skirt) above it. 800 Hz rather
/// than 1 kHz: on the development speakers both give the same accuracy (closures 90.0 / 90.1 %),
/// but for deep voices (formants 0.7–0.75 × the corpus voice) /o/ and /u/ put almost nothing
/// above 1 kHz and murmurs stop standing out (closures 67 % → 84 % on such a speaker, and
/// 91 → 95 % on a man's formants, measured with `scripts/transform_speakers.py`). Lower still
/// (650 Hz) hurt high voices (420 Hz f0: 89 → 78 %).
pub const HIGH_SPLIT_HZ: f64 = 800.0;

/// Features of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Features {
    pub mfcc: [f32; N_CEPS],
    /// RMS level in dB re full scale (unweighted window), −120 for digital silence.
    pub loudness_db: f32,
    /// Energy above the split ([`HIGH_SPLIT_HZ`]) over total energy in 80 Hz – 5.5 kHz, dB.
    pub high_ratio_db: f32,
}

/// Reusable feature extractor (FFT plan, window, mel filters).
pub struct FeatureExtractor {
    fft: Arc<dyn RealToComplex<f32>>,
    window: Vec<f32>,
    input: Vec<f32>,
    spectrum: Vec<Complex32>,
    scratch: Vec<Complex32>,
    /// Per mel band: first bin and weights.
    mel: Vec<(usize, Vec<f32>)>,
    dct: Vec<[f32; N_MEL]>,
    split_bin: usize,
    lo_bin: usize,
    hi_bin: usize,
}

impl Default for FeatureExtractor {
    fn default() -> Self {
        Self::new()
    }
}

fn hz_to_mel(f: f64) -> f64 {
    2595.0 * (1.0 + f / 700.0).log10()
}
fn mel_to_hz(m: f64) -> f64 {
    700.0 * (10f64.powf(m / 2595.0) - 1.0)
}

impl FeatureExtractor {
    /// With the high band from [`HIGH_SPLIT_HZ`].
    pub fn new() -> Self {
        Self::with_split(HIGH_SPLIT_HZ)
    }

    /// With the high band from `split_hz` (a calibration made with another split, see
    /// [`Calibration::high_split_hz`](crate::calibration::Calibration::high_split_hz)); clamped
    /// to the analysed band.
    pub fn with_split(split_hz: f64) -> Self {
        let split_hz = if split_hz.is_finite() {
            split_hz.clamp(2.0 * MEL_LO_HZ, 0.5 * MEL_HI_HZ)
        } else {
            HIGH_SPLIT_HZ
        };
        let fs = f64::from(ANALYSIS_RATE);
        let n = window_len();
        let fft = RealFftPlanner::<f32>::new().plan_fft_forward(FFT_LEN);
        let spectrum = fft.make_output_vec();
        let scratch = fft.make_scratch_vec();
        let bin_hz = fs / FFT_LEN as f64;
        let (mlo, mhi) = (hz_to_mel(MEL_LO_HZ), hz_to_mel(MEL_HI_HZ));
        let edges: Vec<f64> = (0..N_MEL + 2)
            .map(|i| mel_to_hz(mlo + (mhi - mlo) * i as f64 / (N_MEL + 1) as f64))
            .collect();
        let mel = (0..N_MEL)
            .map(|m| {
                let (l, c, r) = (edges[m], edges[m + 1], edges[m + 2]);
                let first = (l / bin_hz).ceil() as usize;
                let last = ((r / bin_hz).floor() as usize).min(FFT_LEN / 2);
                let w = (first..=last)
                    .map(|k| {
                        let f = k as f64 * bin_hz;
                        let v = if f <= c {
                            (f - l) / (c - l)
                        } else {
                            (r - f) / (r - c)
                        };
                        v.max(0.0) as f32
                    })
                    .collect();
                (first, w)
            })
            .collect();
        let dct = (1..=N_CEPS)
            .map(|k| {
                let mut row = [0f32; N_MEL];
                for (m, v) in row.iter_mut().enumerate() {
                    *v = (std::f64::consts::PI * k as f64 * (m as f64 + 0.5) / N_MEL as f64).cos()
                        as f32
                        * (2.0 / N_MEL as f64).sqrt() as f32;
                }
                row
            })
            .collect();
        Self {
            fft,
            window: hann_window(n).into_iter().map(|v| v as f32).collect(),
            input: vec![0.0; FFT_LEN],
            spectrum,
            scratch,
            mel,
            dct,
            split_bin: (split_hz / bin_hz).round() as usize,
            lo_bin: (MEL_LO_HZ / bin_hz).round() as usize,
            hi_bin: (MEL_HI_HZ / bin_hz).round() as usize,
        }
    }

    /// Features of `frame` (exactly [`window_len`] samples at [`ANALYSIS_RATE`]).
    pub fn features(&mut self, frame: &[f32]) -> Features {
        let n = self.window.len().min(frame.len());
        let ms = frame[..n]
            .iter()
            .map(|v| f64::from(*v).powi(2))
            .sum::<f64>()
            / n.max(1) as f64;
        let loudness_db = (10.0 * ms.max(1e-12).log10()).max(-120.0) as f32;
        // Remove the frame mean: DC offsets must not look like low-frequency energy.
        let mean = frame[..n].iter().sum::<f32>() / n.max(1) as f32;
        self.input.fill(0.0);
        for ((o, x), w) in self.input.iter_mut().zip(&frame[..n]).zip(&self.window) {
            *o = (x - mean) * w;
        }
        if self
            .fft
            .process_with_scratch(&mut self.input, &mut self.spectrum, &mut self.scratch)
            .is_err()
        {
            return Features {
                mfcc: [0.0; N_CEPS],
                loudness_db,
                high_ratio_db: 0.0,
            };
        }
        let pow: Vec<f32> = self.spectrum.iter().map(|c| c.norm_sqr()).collect();
        // A floor far below any real signal keeps logs finite on digital silence.
        let floor = 1e-10f32;
        let mut logmel = [0f32; N_MEL];
        for (lm, (first, w)) in logmel.iter_mut().zip(&self.mel) {
            let e: f32 = w.iter().zip(&pow[*first..]).map(|(a, b)| a * b).sum();
            *lm = (e + floor).ln();
        }
        let mut mfcc = [0f32; N_CEPS];
        for (c, row) in mfcc.iter_mut().zip(&self.dct) {
            *c = row.iter().zip(&logmel).map(|(a, b)| a * b).sum();
        }
        let total: f32 = pow[self.lo_bin..self.hi_bin].iter().sum::<f32>() + floor;
        let high: f32 = pow[self.split_bin..self.hi_bin].iter().sum::<f32>() + floor * 0.5;
        Features {
            mfcc,
            loudness_db,
            high_ratio_db: 10.0 * (high / total).log10(),
        }
    }
}

/// Window length in samples at [`ANALYSIS_RATE`].
pub fn window_len() -> usize {
    (WINDOW_S * f64::from(ANALYSIS_RATE)).round() as usize
}
