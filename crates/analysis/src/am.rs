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

pub mod binhmm;
pub mod kana;
pub mod mfcc;
pub mod mmf;
pub mod model;
