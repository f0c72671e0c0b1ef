//! Forced alignment of a transcript's phones to the audio, with the model alone (no Julius).
//!
//! The network is `silB`, the words' phones in order with an optional short pause `sp` between
//! words (a cheap one where the transcript has punctuation or ` sp `, a penalised one elsewhere),
//! then `silE`. The best path through it (Viterbi with a beam, widened once when it loses every
//! path) gives each phone's frames; frames become seconds on the audio's own timeline (see
//! [`AlignOptions::offset_ms`]).
//!
//! **Fit.** Each phone's log-likelihood per frame is compared with the best any model state gives
//! those frames (free recognition). A phone whose frames the transcript explains much worse than
//! free recognition does is reported; when most phones are, the transcript is not this audio.

use super::decode::{Network, Node, SearchOptions, viterbi};
use super::model::AcousticModel;
use crate::align::{Alignment, Format, Segment};
use crate::{Error, Result};

/// One word of the phone sequence to align.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignWord {
    pub phones: Vec<String>,
    /// A pause is likely before this word (punctuation or ` sp ` in the transcript).
    pub pause_before: bool,
}

/// Settings of [`align_features`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignOptions {
    pub search: SearchOptions,
    /// Warp the front end to the voice first (vocal-tract-length normalisation; default on).
    /// Off, the features are exactly Julius's.
    pub vtln: bool,
    /// Take the room's late reverberation out first ([`super::dereverb`]; default off).
    pub dereverb: bool,
    /// Log penalty of a pause between words where the transcript marks none.
    pub pause_penalty: f32,
    /// Time of a boundary at frame `f`: `f · shift + offset_ms`. Julius's kit writes 12.5 ms (the
    /// window centre); its boundaries then run about 10 ms late against exact labels. The default
    /// puts them where the change is on average.
    pub offset_ms: f64,
    /// A phone is reported as not fitting when its frames score this much (natural log per
    /// frame) below free recognition.
    pub misfit_per_frame: f32,
}

impl Default for AlignOptions {
    fn default() -> Self {
        Self {
            vtln: true,
            dereverb: false,
            search: SearchOptions::default(),
            pause_penalty: -10.0,
            offset_ms: DEFAULT_OFFSET_MS,
            misfit_per_frame: 10.0,
        }
    }
}

/// See [`AlignOptions::offset_ms`].
pub const DEFAULT_OFFSET_MS: f64 = 2.5;

/// One aligned phone.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignedPhone {
    pub phone: String,
    pub start: f64,
    pub end: f64,
    /// Frames the phone holds.
    pub frames: usize,
    /// Its path log-likelihood (natural log, observations and transitions).
    pub log_likelihood: f32,
    /// Per frame, how much worse than free recognition (≥ 0; 0 = as good as it gets).
    pub misfit_per_frame: f32,
}

/// A finished alignment.
#[derive(Debug, Clone, PartialEq)]
pub struct PhoneAlignment {
    pub phones: Vec<AlignedPhone>,
    /// Total path log-likelihood.
    pub log_likelihood: f32,
    /// Problems found (phones that do not fit, with their times).
    pub warnings: Vec<String>,
}

impl PhoneAlignment {
    /// As an [`Alignment`] for the timing model and the writers (`.lab`, `.TextGrid`, `.json`).
    pub fn to_alignment(&self) -> Alignment {
        Alignment {
            segments: self
                .phones
                .iter()
                .map(|p| Segment {
                    start: p.start,
                    end: p.end,
                    phone: p.phone.clone(),
                    line: 0,
                })
                .collect(),
            format: Format::Lab,
            warnings: self.warnings.clone(),
        }
    }
}

fn hmm_of(model: &AcousticModel, phone: &str, source: &str) -> Result<usize> {
    model.hmm_index(phone).ok_or_else(|| Error::Mismatch {
        source_name: source.to_string(),
        message: format!("the acoustic model has no phone `{phone}`"),
    })
}

/// The alignment network of `words` (see the module docs); `pause_penalty` is paid for a pause
/// where the transcript marks none.
pub fn network(
    model: &AcousticModel,
    words: &[AlignWord],
    pause_penalty: f32,
    source: &str,
) -> Result<Network> {
    let mut nodes: Vec<Node> = Vec::new();
    let sp = model.hmm_index("sp");
    let push = |nodes: &mut Vec<Node>, hmm: usize| {
        nodes.push(Node {
            hmm,
            next: Vec::new(),
        });
        nodes.len() - 1
    };
    let first = push(&mut nodes, hmm_of(model, "silB", source)?);
    let mut tails: Vec<(usize, f32)> = vec![(first, 0.0)];
    for (wi, w) in words.iter().enumerate() {
        if w.phones.is_empty() {
            continue;
        }
        let mut head = None;
        let mut last = 0;
        for p in &w.phones {
            let n = push(&mut nodes, hmm_of(model, p, source)?);
            match head {
                None => head = Some(n),
                Some(_) => nodes[last].next.push((n, 0.0)),
            }
            last = n;
        }
        let head = head.unwrap_or(last);
        for &(t, pen) in &tails {
            nodes[t].next.push((head, pen));
        }
        tails = vec![(last, 0.0)];
        // An optional pause before the next word (not after the last: silE covers it).
        let next_pause = words[wi + 1..].iter().find(|w| !w.phones.is_empty());
        if let (Some(sp), Some(nw)) = (sp, next_pause) {
            let s = push(&mut nodes, sp);
            nodes[last].next.push((s, 0.0));
            let pen = if nw.pause_before { 0.0 } else { pause_penalty };
            tails = vec![(last, 0.0), (s, pen)];
        }
    }
    let end = push(&mut nodes, hmm_of(model, "silE", source)?);
    for &(t, pen) in &tails {
        nodes[t].next.push((end, pen));
    }
    Ok(Network {
        nodes,
        starts: vec![(first, 0.0)],
        finals: vec![end],
    })
}

/// Aligns `words` to feature frames (`dim` values each, the model's front end, frame `f`
/// starting at sample `f · shift`). `duration_s` is the audio's length (the last phone ends
/// there); `source` names the audio in messages.
pub fn align_features(
    model: &AcousticModel,
    frames: &[f32],
    dim: usize,
    duration_s: f64,
    words: &[AlignWord],
    opts: &AlignOptions,
    source: &str,
) -> Result<PhoneAlignment> {
    let n_phones: usize = words.iter().map(|w| w.phones.len()).sum();
    if n_phones == 0 {
        return Err(Error::Mismatch {
            source_name: source.to_string(),
            message: "the transcript has no phones".into(),
        });
    }
    let t_len = frames.len() / dim.max(1);
    let shift_s = model.conditions.shift as f64 / f64::from(model.conditions.sample_rate);
    let min_frames: usize = words
        .iter()
        .flat_map(|w| &w.phones)
        .filter_map(|p| model.hmm(p))
        .map(min_frames)
        .sum::<usize>()
        + 2;
    if t_len < min_frames {
        return Err(Error::Mismatch {
            source_name: source.to_string(),
            message: format!(
                "the transcript is too long for the audio: its {n_phones} phones need at least {:.2} s, the audio has {:.2} s",
                min_frames as f64 * shift_s,
                duration_s
            ),
        });
    }
    let net = network(model, words, opts.pause_penalty, source)?;
    let mut search = opts.search;
    let path = loop {
        if let Some(p) = viterbi(model, &net, frames, dim, search) {
            break p;
        }
        if search.beam > 5000.0 {
            return Err(Error::Mismatch {
                source_name: source.to_string(),
                message: "the transcript does not fit the audio: no alignment survives the search"
                    .into(),
            });
        }
        search.beam *= 4.0;
    };
    // Free recognition's per-frame best, to judge the fit.
    let packed = super::packed::PackedModel::new(model);
    let best_free: Vec<f32> = (0..t_len)
        .map(|t| {
            let x = &frames[t * dim..(t + 1) * dim];
            // The best single component of any state: within ln(mixtures) of the best state's
            // likelihood, and an order of magnitude cheaper.
            packed.best_any(x).1
        })
        .collect();
    let time = |f: usize| boundary_time(f, t_len, shift_s, opts.offset_ms, duration_s);
    let mut phones = Vec::new();
    let mut warnings = Vec::new();
    let mut misfits = 0usize;
    for seg in path.segments.iter().filter(|s| s.end > s.start) {
        let name = model.hmms[net.nodes[seg.node].hmm].name.clone();
        let n = seg.end - seg.start;
        let free: f32 = best_free[seg.start..seg.end].iter().sum();
        let misfit = ((free - seg.score) / n as f32).max(0.0);
        let (start, end) = (time(seg.start), time(seg.end));
        if misfit > opts.misfit_per_frame && !name.starts_with("sil") && name != "sp" {
            misfits += 1;
            warnings.push(format!(
                "{source}: phone `{name}` at {start:.3}-{end:.3} s does not fit the audio ({misfit:.1} below free recognition per frame)"
            ));
        }
        phones.push(AlignedPhone {
            phone: name,
            start,
            end,
            frames: n,
            log_likelihood: seg.score,
            misfit_per_frame: misfit,
        });
    }
    // Very long silences at either end while the audio is not silent also mean a short text.
    let spoken = phones
        .iter()
        .filter(|p| !p.phone.starts_with("sil") && p.phone != "sp")
        .count();
    if spoken > 0 && misfits * 3 > spoken {
        warnings.insert(
            0,
            format!(
                "{source}: {misfits} of {spoken} phones do not fit: the transcript is probably not what this audio says"
            ),
        );
    }
    Ok(PhoneAlignment {
        phones,
        log_likelihood: path.score,
        warnings,
    })
}

/// The time (s) of a boundary before frame `f` of `t_len`: the audio's start and end at the
/// ends, else `f · shift + offset_ms`, within the audio.
pub fn boundary_time(f: usize, t_len: usize, shift_s: f64, offset_ms: f64, duration_s: f64) -> f64 {
    if f == 0 {
        0.0
    } else if f >= t_len {
        duration_s
    } else {
        (f as f64 * shift_s + offset_ms / 1000.0).clamp(0.0, duration_s)
    }
}

/// Fewest frames a model can take (its emitting states without skips).
fn min_frames(h: &super::model::Hmm) -> usize {
    // Shortest path from entry to exit over emitting states, by breadth-first search.
    let n = h.trans.n;
    let mut dist = vec![usize::MAX; n];
    dist[0] = 0;
    let mut frontier = vec![0usize];
    while let Some(i) = frontier.pop() {
        for j in 1..n {
            if h.trans.get(i, j) > f32::NEG_INFINITY {
                let d = dist[i] + usize::from(j < n - 1);
                if d < dist[j] {
                    dist[j] = d;
                    frontier.push(j);
                }
            }
        }
    }
    dist[n - 1].min(h.states.len())
}
