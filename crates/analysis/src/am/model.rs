//! The acoustic model in memory: continuous-density HMMs (Gaussian mixtures per state), their
//! transitions, and the analysis conditions the model was trained with. Filled by
//! [`super::binhmm`] (Julius binary) or [`super::mmf`] (HTK ASCII); used by the aligner and the
//! phone-loop decoder.

use std::sync::Arc;

/// HTK parameter kind: a base type and its qualifiers (`MFCC_E_N_D_Z` = MFCC, energy, absolute
/// energy suppressed, deltas, cepstral mean removed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ParamKind {
    /// HTK base code (6 = MFCC, 7 = FBANK, 8 = MELSPEC, …).
    pub base: u16,
    /// `_E` log energy.
    pub energy: bool,
    /// `_N` absolute log energy suppressed.
    pub no_abs_energy: bool,
    /// `_D` deltas.
    pub delta: bool,
    /// `_A` accelerations.
    pub accel: bool,
    /// `_Z` cepstral mean removed.
    pub cmn: bool,
    /// `_0` c0 appended.
    pub c0: bool,
}

impl ParamKind {
    /// HTK's base code for MFCC.
    pub const MFCC: u16 = 6;
}

/// The front end the model was trained with (Julius's `Value`, HTK's config variables).
/// Sample counts are at `sample_rate`.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisConditions {
    pub kind: ParamKind,
    pub sample_rate: u32,
    /// Window (HTK WINDOWSIZE) in samples.
    pub window: usize,
    /// Frame shift (HTK TARGETRATE) in samples.
    pub shift: usize,
    pub preemph: f32,
    /// Cepstral liftering (CEPLIFTER).
    pub lifter: u32,
    /// Filterbank channels (NUMCHANS).
    pub fbank: usize,
    /// Cepstra without c0 (NUMCEPS).
    pub cepstra: usize,
    /// Delta and acceleration regression half-windows (DELTAWINDOW, ACCWINDOW).
    pub delta_window: usize,
    pub accel_window: usize,
    /// SILFLOOR (dB), ESCALE.
    pub sil_floor: f32,
    pub escale: f32,
    /// Filterbank cut-offs in Hz, `None` for none (HIFREQ / LOFREQ).
    pub hipass: Option<f32>,
    pub lopass: Option<f32>,
    /// ENORMALISE, RAWENERGY, ZMEANSOURCE, USEPOWER.
    pub enormal: bool,
    pub raw_energy: bool,
    pub zmean_frame: bool,
    pub use_power: bool,
    /// Length of one feature vector.
    pub vec_size: usize,
}

impl Default for AnalysisConditions {
    /// Julius's defaults (`libsent/include/sent/mfcc.h`), MFCC_E_N_D_Z at 16 kHz: the
    /// segmentation kit's model.
    fn default() -> Self {
        Self {
            kind: ParamKind {
                base: ParamKind::MFCC,
                energy: true,
                no_abs_energy: true,
                delta: true,
                accel: false,
                cmn: true,
                c0: false,
            },
            sample_rate: 16_000,
            window: 400,
            shift: 160,
            preemph: 0.97,
            lifter: 22,
            fbank: 24,
            cepstra: 12,
            delta_window: 2,
            accel_window: 2,
            sil_floor: 50.0,
            escale: 1.0,
            hipass: None,
            lopass: None,
            enormal: false,
            raw_energy: false,
            zmean_frame: false,
            use_power: false,
            vec_size: 25,
        }
    }
}

/// One diagonal Gaussian of a mixture. `log N(x) = gconst − ½ Σ_d (x_d − mean_d)² · inv_var_d`,
/// where `gconst` already holds `−½ (D ln 2π + Σ ln var_d)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Gaussian {
    pub mean: Vec<f32>,
    pub inv_var: Vec<f32>,
    pub gconst: f32,
}

/// An emitting state: a weighted mixture of Gaussians (weights as natural logs). States of a
/// tied-mixture model share one set of Gaussians (their codebook) and differ in their weights.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub name: Option<String>,
    pub log_weights: Vec<f32>,
    pub mixtures: Arc<[Gaussian]>,
}

impl State {
    /// ln p(x | state): log-sum-exp over the mixture.
    pub fn log_likelihood(&self, x: &[f32]) -> f32 {
        let mut best = f32::NEG_INFINITY;
        let mut terms = [0f32; 64];
        let n = self.mixtures.len();
        let mut spill = Vec::new();
        let buf: &mut [f32] = if n <= terms.len() {
            &mut terms[..n]
        } else {
            spill.resize(n, 0.0);
            &mut spill
        };
        for (k, (g, lw)) in self.mixtures.iter().zip(&self.log_weights).enumerate() {
            let d2 = weighted_distance(x, &g.mean, &g.inv_var);
            let l = lw + g.gconst - 0.5 * d2;
            buf[k] = l;
            best = best.max(l);
        }
        if !best.is_finite() {
            return best;
        }
        best + buf.iter().map(|l| (l - best).exp()).sum::<f32>().ln()
    }
}

/// Σ (x − m)² · iv, with eight partial sums so that the compiler can use vector registers
/// (a single float accumulator cannot be reordered, so it would not vectorise).
#[inline]
pub fn weighted_distance(x: &[f32], mean: &[f32], inv_var: &[f32]) -> f32 {
    let n = x.len().min(mean.len()).min(inv_var.len());
    let (x, mean, inv_var) = (&x[..n], &mean[..n], &inv_var[..n]);
    let mut acc = [0f32; 8];
    let chunks = n / 8;
    for c in 0..chunks {
        let xs = &x[c * 8..c * 8 + 8];
        let ms = &mean[c * 8..c * 8 + 8];
        let vs = &inv_var[c * 8..c * 8 + 8];
        for k in 0..8 {
            let d = xs[k] - ms[k];
            acc[k] += d * d * vs[k];
        }
    }
    let mut tail = 0f32;
    for k in chunks * 8..n {
        let d = x[k] - mean[k];
        tail += d * d * inv_var[k];
    }
    acc.iter().sum::<f32>() + tail
}

impl State {
    /// The best single mixture component, `max_k (ln w_k + ln N_k(x))`, skipping components that
    /// cannot beat `floor` (partial distance elimination): a cheap upper-bound-free search for
    /// the best state of a frame. Within ln(mixtures) of [`State::log_likelihood`].
    pub fn best_component(&self, x: &[f32], mut floor: f32) -> f32 {
        let mut best = f32::NEG_INFINITY;
        let n = x.len();
        for (g, lw) in self.mixtures.iter().zip(&self.log_weights) {
            let top = lw + g.gconst;
            if top <= floor {
                continue;
            }
            // 2 · (top − floor): the distance beyond which this component loses.
            let limit = 2.0 * (top - floor);
            let mut d2 = 0f32;
            let mut k = 0;
            let mut lost = false;
            while k < n {
                let e = (k + 8).min(n);
                d2 += weighted_distance(&x[k..e], &g.mean[k..e], &g.inv_var[k..e]);
                if d2 > limit {
                    lost = true;
                    break;
                }
                k = e;
            }
            if !lost {
                let l = top - 0.5 * d2;
                if l > best {
                    best = l;
                    floor = floor.max(l);
                }
            }
        }
        best
    }
}

/// A transition matrix over `n` states including the non-emitting entry (0) and exit (n−1),
/// natural-log probabilities row-major, `-inf` where there is no arc.
#[derive(Debug, Clone, PartialEq)]
pub struct Transitions {
    pub name: Option<String>,
    pub n: usize,
    pub log_a: Vec<f32>,
}

impl Transitions {
    pub fn get(&self, from: usize, to: usize) -> f32 {
        self.log_a[from * self.n + to]
    }
}

/// One phone model: its emitting states (indices into [`AcousticModel::states`], in order) and
/// its transitions (`trans.n == states.len() + 2`).
#[derive(Debug, Clone, PartialEq)]
pub struct Hmm {
    pub name: String,
    pub states: Vec<usize>,
    pub trans: Transitions,
}

/// A whole model set.
#[derive(Debug, Clone, PartialEq)]
pub struct AcousticModel {
    pub conditions: AnalysisConditions,
    pub hmms: Vec<Hmm>,
    pub states: Vec<State>,
}

impl AcousticModel {
    /// The phone model of that name.
    pub fn hmm(&self, name: &str) -> Option<&Hmm> {
        self.hmms.iter().find(|h| h.name == name)
    }

    /// Index of the phone model of that name.
    pub fn hmm_index(&self, name: &str) -> Option<usize> {
        self.hmms.iter().position(|h| h.name == name)
    }
}
