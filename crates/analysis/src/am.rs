//! kuchipaku's own Japanese acoustic model: the Julius segmentation kit's speaker-independent
//! monophone HMMs (MIT), read from Julius's binary format or HTK's ASCII MMF, with the front end
//! they were trained on, a kana transcript → phones converter, forced alignment and a phone-loop
//! decoder for audio without a transcript.
//!
//! | module | holds |
//! |---|---|
//! | [`model`] | HMMs, Gaussian mixtures, transitions, analysis conditions |
//! | [`binhmm`], [`mmf`] | readers of Julius `JBINHMM` and HTK ASCII MMF files |
//! | [`mfcc`] | the model's front end (MFCC, energy, deltas, cepstral mean), batch and streaming |
//! | [`kana`] | hiragana / katakana / romaji → the model's phones |
//! | [`decode`] | Viterbi token passing over a network of phone HMMs, with a beam |
//! | [`aligner`] | forced alignment of a transcript, with a fit check per phone |
//! | [`phoneloop`] | phones from audio alone: a loop of every phone under Japanese syllable rules |

pub mod aligner;
pub mod binhmm;
pub mod decode;
pub mod kana;
pub mod mfcc;
pub mod mmf;
pub mod model;
pub mod phoneloop;
