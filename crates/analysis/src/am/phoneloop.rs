//! Audio without a transcript: the best phone sequence through a loop of every phone, shaped by
//! Japanese syllable structure, for any voice (the model is speaker-independent: no calibration).
//!
//! The loop allows what Japanese allows: a consonant is followed by a vowel (`q`, the geminate,
//! by a consonant); vowels, `N` and pauses by anything; `silB` opens and `silE` closes the
//! utterance, `sp` is a pause inside it (a pause of digital silence takes `silE`'s model, see
//! [`network`]). Every phone entered pays an insertion penalty, which
//! keeps the decoder from splitting vowels into runs of short phones. The result is an ordinary
//! [`Alignment`](crate::align::Alignment) that the timing model turns into mouth shapes, as it does a real aligner's.
//!
//! The loop's vowels and closures then get a second opinion from the bundled triphones
//! ([`super::relabel`], on by default: [`LoopOptions::relabel`]). Last, a brief consonant the
//! loop held far longer than any is spoken gives the vowel it swallowed back
//! ([`HELD_CONSONANT_MAX_S`]).

use super::aligner::{AlignedPhone, DEFAULT_OFFSET_MS, PhoneAlignment, boundary_time};
use super::decode::{Network, Node, SearchOptions, viterbi};
use super::model::AcousticModel;
use super::relabel::{Segment, relabel};
use crate::{Error, Result};

/// Settings of [`decode_features`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopOptions {
    pub search: SearchOptions,
    /// Warp the front end to the voice first (vocal-tract-length normalisation; default on).
    /// Off, the features are exactly Julius's.
    pub vtln: bool,
    /// Take the room's late reverberation out first ([`super::dereverb`]; default off).
    pub dereverb: bool,
    /// Log penalty paid on entering any phone.
    pub insertion_penalty: f32,
    /// Extra log penalty for entering a consonant (they are short and easily inserted).
    pub consonant_penalty: f32,
    /// Time of a boundary at frame `f`: `f · shift + offset_ms` (as the aligner's).
    pub offset_ms: f64,
    /// Re-choose each vowel, and each consonant that has a lip-closing twin, by the bundled
    /// triphone model in its decoded context ([`super::relabel`]; default on). Only where the
    /// loop's model has the triphones' front end (the bundled monophones do); with another model
    /// the loop's phones stay.
    pub relabel: bool,
}

impl Default for LoopOptions {
    fn default() -> Self {
        Self {
            vtln: true,
            dereverb: false,
            search: SearchOptions { beam: 120.0 },
            insertion_penalty: -6.0,
            consonant_penalty: -2.0,
            offset_ms: DEFAULT_OFFSET_MS,
            relabel: true,
        }
    }
}

/// What a phone may be followed by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Vowel,
    Consonant,
    Nasal,
    Geminate,
    Pause,
    Begin,
    End,
}

pub(crate) fn kind(name: &str) -> Kind {
    match name {
        "silB" => Kind::Begin,
        "silE" => Kind::End,
        "sp" => Kind::Pause,
        "N" => Kind::Nasal,
        "q" => Kind::Geminate,
        _ if matches!(name.trim_end_matches(':'), "a" | "i" | "u" | "e" | "o") => Kind::Vowel,
        _ => Kind::Consonant,
    }
}

fn may_follow(a: Kind, b: Kind) -> bool {
    use Kind::*;
    match (a, b) {
        (_, Begin) | (End, _) => false,
        (Begin, Vowel | Consonant | End) => true,
        (Begin, _) => false,
        (Consonant, Vowel) => true,
        (Consonant, _) => false,
        (Geminate, Consonant) => true,
        (Geminate, _) => false,
        (Vowel, _) => true,
        (Nasal, Nasal | Geminate) => false,
        (Nasal, _) => true,
        (Pause, Pause | Nasal | Geminate) => false,
        (Pause, _) => true,
    }
}

/// Extra log penalty for a pause inside the utterance decoded with `silE`'s model (the
/// [`network`]'s last node, labelled `sp`) rather than `sp`'s: it is taken only where it explains
/// a pause much better. Chosen among 0/5/10/20/30 on the dev sets: from 10 on, no figure at the
/// recordings' own levels moves; the gated and quiet copies gain the same at 5 to 30.
pub const LONG_PAUSE_PENALTY: f32 = -10.0;

/// The phone-loop network over every model in `model` (silB/silE required): node `i` is model
/// `i`, and one more node, the long pause, uses `silE`'s model inside the utterance.
///
/// The long pause is there for digital silence: a pause of exact zeros (a noise gate, an
/// edit, a quiet line re-quantised) lies far from everything the model was trained on, and
/// `silE` explains it by a hundred or more a frame better than `sp`. With `silE` alone, the
/// beam kept only the paths that had ended the utterance there, and the speech after the pause
/// was decoded as silence (the corpus at a −40 dBFS peak lost 2.6 s of one sentence's 4).
pub fn network(model: &AcousticModel, opts: &LoopOptions) -> Result<Network> {
    let kinds: Vec<Kind> = model.hmms.iter().map(|h| kind(&h.name)).collect();
    let begin = kinds.iter().position(|k| *k == Kind::Begin);
    let end = kinds.iter().position(|k| *k == Kind::End);
    let (Some(begin), Some(end)) = (begin, end) else {
        return Err(Error::Parameter(
            "the acoustic model needs silB and silE for the phone loop".into(),
        ));
    };
    let long_pause = long_pause_node(model);
    let penalty = |b: usize| match kinds[b] {
        Kind::Consonant | Kind::Geminate => opts.insertion_penalty + opts.consonant_penalty,
        Kind::End => 0.0,
        _ => opts.insertion_penalty,
    };
    let next = |a: Kind| {
        (0..model.hmms.len())
            .filter(|&b| may_follow(a, kinds[b]))
            .map(|b| (b, penalty(b)))
            .collect::<Vec<_>>()
    };
    let mut nodes: Vec<Node> = (0..model.hmms.len())
        .map(|a| {
            let mut next = next(kinds[a]);
            if may_follow(kinds[a], Kind::Pause) {
                next.push((long_pause, opts.insertion_penalty + LONG_PAUSE_PENALTY));
            }
            Node { hmm: a, next }
        })
        .collect();
    nodes.push(Node {
        hmm: end,
        next: next(Kind::Pause),
    });
    Ok(Network {
        nodes,
        starts: vec![(begin, 0.0)],
        finals: vec![end],
    })
}

/// The [`network`]'s long pause: the node after every model's own.
fn long_pause_node(model: &AcousticModel) -> usize {
    model.hmms.len()
}

/// Decodes feature frames (the model's front end) into phones; `duration_s` is the audio's
/// length, `source` names it in messages.
pub fn decode_features(
    model: &AcousticModel,
    frames: &[f32],
    dim: usize,
    duration_s: f64,
    opts: &LoopOptions,
    source: &str,
) -> Result<PhoneAlignment> {
    let net = network(model, opts)?;
    let t_len = frames.len() / dim.max(1);
    let shift_s = model.conditions.shift as f64 / f64::from(model.conditions.sample_rate);
    let silence = |d: f64| PhoneAlignment {
        phones: vec![AlignedPhone {
            phone: "silB".into(),
            start: 0.0,
            end: d,
            frames: t_len,
            log_likelihood: 0.0,
            misfit_per_frame: 0.0,
        }],
        log_likelihood: 0.0,
        warnings: Vec::new(),
    };
    if t_len < 8 {
        return Ok(silence(duration_s));
    }
    let mut search = opts.search;
    let path = loop {
        if let Some(p) = viterbi(model, &net, frames, dim, search) {
            break p;
        }
        if search.beam > 5000.0 {
            log::warn!("{source}: the phone loop found no path; treated as silence");
            return Ok(silence(duration_s));
        }
        search.beam *= 4.0;
    };
    let time = |f: usize| boundary_time(f, t_len, shift_s, opts.offset_ms, duration_s);
    let decoded: Vec<_> = path.segments.iter().filter(|s| s.end > s.start).collect();
    let mut segs: Vec<Segment> = decoded
        .iter()
        .map(|s| Segment {
            phone: if s.node == long_pause_node(model) {
                "sp".to_string()
            } else {
                model.hmms[net.nodes[s.node].hmm].name.clone()
            },
            start: s.start,
            end: s.end,
        })
        .collect();
    if opts.relabel {
        let ctx = super::triphone::bundled()?;
        if ctx.model().conditions == model.conditions {
            relabel(ctx, frames, dim, &mut segs);
        } else {
            log::info!("{source}: the model's front end is not the triphones'; phones as decoded");
        }
    }
    // After the relabel: a consonant it made a closure stays whole.
    let frames_of = |s: f64| (s / shift_s).round() as usize;
    release_held_vowels(
        &mut segs,
        frames_of(HELD_CONSONANT_MAX_S),
        frames_of(HELD_CONSONANT_KEEP_S),
    );
    let phones = segs
        .into_iter()
        .zip(decoded)
        .map(|(g, s)| AlignedPhone {
            phone: g.phone,
            start: time(g.start),
            end: time(g.end),
            frames: g.end - g.start,
            // The loop's own score for the phone as decoded (before a held consonant gave its
            // vowel back, see `release_held_vowels`).
            log_likelihood: s.score,
            misfit_per_frame: 0.0,
        })
        .collect();
    Ok(PhoneAlignment {
        phones,
        log_likelihood: path.score,
        warnings: Vec::new(),
    })
}

/// Consonants that are brief at any speaking rate: the flap, the glides, `n` and the voiced
/// stops (20–80 ms in running speech). Closures (`m`, `b`, `p`: a held closure is a real one),
/// fricatives and voiceless stops (their frication and closures may be long) are not in it.
const BRIEF_CONSONANTS: [&str; 10] = ["r", "ry", "w", "y", "n", "ny", "d", "dy", "g", "gy"];

/// A brief consonant decoded longer than this has swallowed the vowel it leads into (the
/// monophones of a glide and of the vowel after it are alike: the loop heard `w` for 340 ms
/// of "wa" on one real voice).
pub const HELD_CONSONANT_MAX_S: f64 = 0.15;

/// How much of such a consonant stays a consonant: its start, the rest goes to its vowel.
pub const HELD_CONSONANT_KEEP_S: f64 = 0.06;

/// Moves the boundary between a [`BRIEF_CONSONANTS`] consonant longer than `max` frames and the
/// vowel after it to `keep` frames after the consonant's start: the vowel gets back what the
/// consonant swallowed. Returns how many boundaries moved.
fn release_held_vowels(segs: &mut [Segment], max: usize, keep: usize) -> usize {
    let mut moved = 0;
    for i in 1..segs.len() {
        let (before, after) = segs.split_at_mut(i);
        let (c, v) = (&mut before[i - 1], &mut after[0]);
        if c.end - c.start > max
            && BRIEF_CONSONANTS.contains(&c.phone.as_str())
            && kind(&v.phone) == Kind::Vowel
        {
            c.end = c.start + keep;
            v.start = c.end;
            moved += 1;
        }
    }
    moved
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(phone: &str, start: usize, end: usize) -> Segment {
        Segment {
            phone: phone.into(),
            start,
            end,
        }
    }

    #[test]
    fn a_held_glide_gives_its_vowel_back_and_closures_stay() {
        let mut segs = vec![
            seg("o", 0, 10),
            seg("w", 10, 44),
            seg("a", 44, 50),
            seg("b", 50, 70),
            seg("o", 70, 80),
            seg("r", 80, 95),
            seg("a", 95, 100),
            seg("n", 100, 120),
            seg("N", 120, 130),
        ];
        assert_eq!(release_held_vowels(&mut segs, 15, 6), 1);
        // The 340 ms glide keeps 60 ms; its vowel starts there.
        assert_eq!((segs[1].start, segs[1].end), (10, 16));
        assert_eq!((segs[2].start, segs[2].end), (16, 50));
        // A long closure is a closure; a consonant of exactly the limit stays; a consonant not
        // followed by a vowel has none to give back.
        assert_eq!((segs[3].start, segs[3].end), (50, 70));
        assert_eq!((segs[5].start, segs[5].end), (80, 95));
        assert_eq!((segs[7].start, segs[7].end), (100, 120));
        // Still contiguous.
        for w in segs.windows(2) {
            assert_eq!(w[0].end, w[1].start);
        }
    }

    #[test]
    fn the_long_pause_sits_inside_the_utterance() {
        let model = super::super::binhmm::bundled().expect("bundled model");
        let net = network(model, &LoopOptions::default()).expect("network");
        let long = long_pause_node(model);
        assert_eq!(net.nodes.len(), model.hmms.len() + 1);
        let name = |n: usize| model.hmms[net.nodes[n].hmm].name.as_str();
        assert_eq!(name(long), "silE");
        let reaches = |a: usize| net.nodes[a].next.iter().any(|(b, _)| *b == long);
        let node = |phone: &str| (0..long).find(|&n| name(n) == phone).expect(phone);
        // After a vowel or N, not at the start, not after a pause or a consonant.
        assert!(reaches(node("a")) && reaches(node("N")));
        assert!(!reaches(node("silB")) && !reaches(node("sp")) && !reaches(node("k")));
        // Entering it costs more than entering `sp`.
        let cost = |a: usize, b: usize| net.nodes[a].next.iter().find(|(n, _)| *n == b).unwrap().1;
        assert_eq!(
            cost(node("a"), long),
            cost(node("a"), node("sp")) + LONG_PAUSE_PENALTY
        );
        // It leads on to speech or the end, never to itself or `sp`.
        let after: Vec<&str> = net.nodes[long].next.iter().map(|(b, _)| name(*b)).collect();
        assert!(after.contains(&"a") && after.contains(&"k") && after.contains(&"silE"));
        assert!(!after.contains(&"sp") && !net.nodes[long].next.iter().any(|(b, _)| *b == long));
    }

    #[test]
    fn syllables_follow_japanese_rules() {
        use Kind::*;
        assert!(may_follow(Consonant, Vowel));
        assert!(!may_follow(Consonant, Consonant));
        assert!(may_follow(Geminate, Consonant));
        assert!(!may_follow(Geminate, Vowel));
        assert!(may_follow(Vowel, Nasal));
        assert!(!may_follow(Nasal, Nasal));
        assert!(!may_follow(End, Vowel));
        assert_eq!(kind("a:"), Vowel);
        assert_eq!(kind("ky"), Consonant);
        assert_eq!(kind("N"), Nasal);
    }
}
