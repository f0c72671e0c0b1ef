//! kuchipaku's own Japanese acoustic model: the Julius segmentation kit's speaker-independent
//! monophone and triphone HMMs (MIT), read from Julius's binary format or HTK's ASCII MMF, with the front end
//! they were trained on, a kana transcript → phones converter, forced alignment and a phone-loop
//! decoder for audio without a transcript.
//!
//! | module | holds |
//! |---|---|
//! | [`model`] | HMMs, Gaussian mixtures, transitions, analysis conditions |
//! | [`packed`] | the Gaussians laid out for vector instructions (the decoder's likelihoods) |
//! | [`binhmm`], [`mmf`] | readers of Julius `JBINHMM` and HTK ASCII MMF files |
//! | [`mfcc`] | the model's front end (MFCC, energy, deltas, cepstral mean), batch and streaming |
//! | [`kana`] | hiragana / katakana / romaji → the model's phones |
//! | [`decode`] | Viterbi token passing over a network of phone HMMs, with a beam |
//! | [`aligner`] | forced alignment of a transcript, with a fit check per phone |
//! | [`recognize`] | audio → level-normalised features → aligned or recognised phones |
//! | [`vtln`] | vocal-tract-length normalisation: the voice's warp factor by maximum likelihood |
//! | [`phoneloop`] | phones from audio alone: a loop of every phone under Japanese syllable rules |
//! | [`triphone`] | context-dependent models: the logical → physical triphone list, the bundled triphones |
//! | [`relabel`] | the phone loop's vowels and closures re-chosen by the triphones in their decoded context |

pub mod aligner;
pub mod binhmm;
pub mod decode;
pub mod dereverb;
pub mod kana;
pub mod mfcc;
pub mod mmf;
pub mod model;
pub mod packed;
pub mod phoneloop;
pub mod recognize;
pub mod relabel;
pub mod triphone;
pub mod vtln;

use crate::Result;
use std::path::Path;

/// Reads an acoustic model, Julius binary (`JBINHMM`) or HTK ASCII MMF, chosen by content.
pub fn load(path: &Path) -> Result<model::AcousticModel> {
    let bytes = std::fs::read(path).map_err(|source| crate::Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if bytes.starts_with(b"JBINHMM") {
        binhmm::read_binhmm(&bytes, path)
    } else {
        let text = std::str::from_utf8(&bytes).map_err(|_| crate::Error::Model {
            path: path.to_path_buf(),
            message: "neither a Julius binary HMM (JBINHMM) nor a text HTK MMF".into(),
        })?;
        mmf::read_mmf(text, path)
    }
}
