//! The timing model: phone segments → mouth-shape weights α_i(t) at the animation frame rate.
//!
//! Two layers, composed per frame:
//!
//! 1. **Dominance blend** (after Cohen & Massaro 1993) over every segment: each segment has a
//!    target (its phone's shape, see [`crate::phones`]) and a dominance that is flat across the
//!    segment and decays outside it, `D(t) = α·exp(−3·Δt/T)`, with `T` the *attack* time before
//!    the segment (anticipation: influence is down to 5 % at `attack_ms` ahead) and the *release*
//!    time after it (carry-over). Vowels have long, strong influence; consonants short and weak,
//!    so they take their shape from the vowels around them (coarticulation). The blend is
//!    `Σ D·target / Σ D`.
//! 2. **Closures** (m/b/p, `N` or `q` before them, Rhubarb `A`): a closure weight that is 1
//!    across the segment and ramps (smoothstep) in over `consonant_attack_ms` before it and out
//!    over `consonant_release_ms` after it. It scales the vowels down (`vowels·(1 − c)`) and sets
//!    `m_b_p`. A closure that no frame centre falls in (a short /p/ at 24–30 fps) still gets the
//!    frame nearest its centre fully closed, so no closure is ever lost.
//!
//! **Visual lead.** In natural speech the face moves before the sound (tens of ms; animators key
//! the mouth 1–2 frames early). `lead_ms` (default [`DEFAULT_LEAD_MS`] = 40 ms, about one frame
//! at 24–30 fps, inside ITU-R BT.1359's 45 ms detectability for sound-late) moves every
//! *transition* earlier: the visual boundary between two phones is `boundary − lead`, but never
//! more than `max_lead_fraction` (15 %) of the phone it cuts into. So the central 60 % of every
//! phone (in fact 70 %) keeps its own shape and short phones are not swallowed, which a plain time
//! shift would do. A plain global shift is available as `shift_ms` (default 0).
//!
//! **Acoustics.** With an acoustic track, loudness scales vowel openness between
//! `openness_floor` and 1 (quiet vowels open less) but never changes which vowel it is, and in
//! segments labelled silence where the audio is plainly speech (an aligner that ate a weak onset),
//! the acoustic vowel weights show through.

use crate::align::{Alignment, Segment};
use crate::phones::{PhoneClass, PhoneInfo, PhoneMap};
use crate::track::{CLOSED, Track, VOWELS};
use crate::{Error, Result};
use std::collections::BTreeSet;

/// Default visual lead, ms (see the module docs).
pub const DEFAULT_LEAD_MS: f64 = 40.0;

/// Options of the timing model. The defaults are the documented values below.
#[derive(Debug, Clone)]
pub struct TimingOptions {
    /// Animation frames per second (default 30).
    pub fps: f64,
    /// Visual lead of transitions in ms (default 40), capped per phone by `max_lead_fraction`.
    pub lead_ms: f64,
    /// Pure global shift in ms, positive = picture earlier (default 0).
    pub shift_ms: f64,
    /// How far ahead a vowel's influence reaches, ms (to 5 %; default 120).
    pub vowel_attack_ms: f64,
    /// How long a vowel's influence lasts after it, ms (default 150).
    pub vowel_release_ms: f64,
    /// Consonant (and closure ramp-in) influence ahead, ms (default 60).
    pub consonant_attack_ms: f64,
    /// Consonant (and closure ramp-out) influence after, ms (default 40).
    pub consonant_release_ms: f64,
    /// Largest part of a phone a transition may move into, as a fraction (default 0.15).
    pub max_lead_fraction: f64,
    /// Pauses shorter than this (ms) inside speech relax the mouth instead of closing it
    /// (default 120, Rhubarb's hold threshold).
    pub short_pause_ms: f64,
    /// Least vowel openness at low loudness, 0..1 (default 0.6).
    pub openness_floor: f32,
    /// Loudness range (dB below the speech level) over which openness goes from 1 to the floor
    /// (default 30).
    pub loudness_range_db: f32,
    /// Let the acoustic vowel weights show in labelled silences that are loud (default true).
    pub acoustic_in_silence: bool,
    /// The phone table.
    pub phones: PhoneMap,
}

impl Default for TimingOptions {
    fn default() -> Self {
        Self {
            fps: 30.0,
            lead_ms: DEFAULT_LEAD_MS,
            shift_ms: 0.0,
            vowel_attack_ms: 120.0,
            vowel_release_ms: 150.0,
            consonant_attack_ms: 60.0,
            consonant_release_ms: 40.0,
            max_lead_fraction: 0.15,
            short_pause_ms: 120.0,
            openness_floor: 0.6,
            loudness_range_db: 30.0,
            acoustic_in_silence: true,
            phones: PhoneMap::builtin(),
        }
    }
}

impl TimingOptions {
    fn validate(&self) -> Result<()> {
        let pos = [
            ("fps", self.fps),
            ("vowel_attack_ms", self.vowel_attack_ms),
            ("vowel_release_ms", self.vowel_release_ms),
            ("consonant_attack_ms", self.consonant_attack_ms),
            ("consonant_release_ms", self.consonant_release_ms),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::Parameter(format!(
                    "{name} must be positive, got {v}"
                )));
            }
        }
        if self.fps > 1000.0 {
            return Err(Error::Parameter(format!(
                "fps {} is absurd (max 1000)",
                self.fps
            )));
        }
        if !(self.lead_ms.is_finite() && self.lead_ms >= 0.0) {
            return Err(Error::Parameter(format!(
                "lead_ms must be ≥ 0 (use shift_ms for a delay), got {}",
                self.lead_ms
            )));
        }
        if self.lead_ms > 125.0 {
            log::warn!(
                "visual lead {} ms is beyond ITU-R BT.1359's 125 ms detectability for sound late",
                self.lead_ms
            );
        }
        if !self.shift_ms.is_finite() || self.shift_ms.abs() > 10_000.0 {
            return Err(Error::Parameter(format!(
                "shift_ms {} is out of range",
                self.shift_ms
            )));
        }
        if !(0.0..=0.5).contains(&self.max_lead_fraction) {
            return Err(Error::Parameter(format!(
                "max_lead_fraction must be in 0..0.5, got {}",
                self.max_lead_fraction
            )));
        }
        if !(0.0..=1.0).contains(&self.openness_floor) {
            return Err(Error::Parameter(format!(
                "openness_floor must be in 0..1, got {}",
                self.openness_floor
            )));
        }
        if !(self.loudness_range_db.is_finite() && self.loudness_range_db > 0.0) {
            return Err(Error::Parameter(
                "loudness_range_db must be positive".into(),
            ));
        }
        Ok(())
    }
}

/// A segment as the model sees it: resolved phone info and its visual interval.
#[derive(Debug, Clone)]
struct Visual {
    info: PhoneInfo,
    /// Visual interval (after the lead).
    vs: f64,
    ve: f64,
    /// Attack and release time constants, s (already divided by 3).
    tau_att: f64,
    tau_rel: f64,
    closure: bool,
}

/// Turns an alignment into a track of mouth-shape weights.
///
/// `acoustic`, when given, is the acoustic track of the same audio at the same fps (loudness and
/// vowel weights per frame). `duration_s` is the audio length; labels past it are cut.
pub fn track_from_alignment(
    al: &Alignment,
    acoustic: Option<&Track>,
    duration_s: f64,
    opts: &TimingOptions,
) -> Result<Track> {
    opts.validate()?;
    if !(duration_s.is_finite() && duration_s >= 0.0) {
        return Err(Error::Parameter(format!(
            "duration {duration_s} s is not valid"
        )));
    }
    if let Some(a) = acoustic
        && (a.fps - opts.fps).abs() > 1e-9
    {
        return Err(Error::Parameter(format!(
            "acoustic track is at {} fps, the timing model at {} fps",
            a.fps, opts.fps
        )));
    }
    let frames = crate::frame::frame_count(duration_s, 1.0 / opts.fps);
    let mut track = Track::zeros(opts.fps, frames, duration_s);
    track.lead_ms = opts.lead_ms;
    if let Some(a) = acoustic {
        track.loudness_db.clone_from(&a.loudness_db);
        track.loudness_db.resize(frames, -120.0);
    }
    let visuals = resolve(al, duration_s, opts);
    let ci = track.shape_index(CLOSED).unwrap_or(5);

    // Closure weight per frame, with the minimum hold.
    let mut closure = vec![0.0f64; frames];
    let att_c = opts.consonant_attack_ms / 1000.0;
    let rel_c = opts.consonant_release_ms / 1000.0;
    for v in visuals.iter().filter(|v| v.closure) {
        let first = frame_of(v.vs - att_c, opts.fps, frames);
        let last = frame_of(v.ve + rel_c, opts.fps, frames);
        let mut inside = false;
        for (n, c) in closure.iter_mut().enumerate().take(last + 1).skip(first) {
            let t = (n as f64 + 0.5) / opts.fps;
            let w = if t < v.vs {
                smoothstep(1.0 - (v.vs - t) / att_c)
            } else if t > v.ve {
                smoothstep(1.0 - (t - v.ve) / rel_c)
            } else {
                inside = true;
                1.0
            };
            *c = c.max(w);
        }
        if !inside && frames > 0 {
            let mid = 0.5 * (v.vs + v.ve);
            let n = ((mid * opts.fps - 0.5).round().max(0.0) as usize).min(frames - 1);
            closure[n] = 1.0;
        }
    }

    let gain = loudness_gain(acoustic, opts, frames);
    let acoustic_vowels = acoustic.map(|a| {
        VOWELS
            .iter()
            .map(|v| a.shape_index(v))
            .collect::<Vec<Option<usize>>>()
    });

    let mut lo = 0usize;
    for n in 0..frames {
        let t = (n as f64 + 0.5) / opts.fps;
        // Segments whose influence has died out (to ~1e-4) before t never matter again.
        while lo < visuals.len() && t - visuals[lo].ve > 9.0 * visuals[lo].tau_rel {
            lo += 1;
        }
        let mut sum = 0.0f64;
        let mut acc = [0.0f64; 6];
        let mut here: Option<&Visual> = None;
        for v in &visuals[lo..] {
            let d = if t < v.vs {
                let x = (v.vs - t) / v.tau_att;
                if x > 9.0 {
                    break;
                }
                (-x).exp()
            } else if t > v.ve {
                let x = (t - v.ve) / v.tau_rel;
                if x > 9.0 {
                    continue;
                }
                (-x).exp()
            } else {
                here = Some(v);
                1.0
            } * f64::from(v.info.dominance);
            sum += d;
            for (a, w) in acc.iter_mut().zip(v.info.target) {
                *a += d * f64::from(w);
            }
        }
        let c = closure[n];
        let row = &mut track.weights[n];
        let g = f64::from(gain[n]);
        for k in 0..5 {
            let v = if sum > 0.0 { acc[k] / sum } else { 0.0 };
            row[k] = (v * (1.0 - c) * g).clamp(0.0, 1.0) as f32;
        }
        let v5 = if sum > 0.0 { acc[5] / sum } else { 0.0 };
        row[ci] = (c + (1.0 - c) * v5).clamp(0.0, 1.0) as f32;

        // Speech inside a labelled silence: show what the acoustics hear, never above it.
        if opts.acoustic_in_silence
            && let (Some(a), Some(idx), Some(v)) = (acoustic, acoustic_vowels.as_ref(), here)
            && v.info.class == PhoneClass::Silence
            && c == 0.0
        {
            let s = speechiness(a, n);
            if s > 0.0
                && let Some(arow) = a.weights.get(n)
            {
                for (k, i) in idx.iter().enumerate() {
                    if let Some(w) = i.and_then(|i| arow.get(i)) {
                        row[k] = row[k].max((w * s).clamp(0.0, 1.0));
                    }
                }
            }
        }
    }
    Ok(track)
}

fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

fn frame_of(t: f64, fps: f64, frames: usize) -> usize {
    if frames == 0 {
        return 0;
    }
    ((t * fps - 0.5).floor().max(0.0) as usize).min(frames - 1)
}

/// 0..1: how clearly frame `n` is speech, from loudness relative to the track's speech level.
fn speechiness(a: &Track, n: usize) -> f32 {
    let (Some(&l), Some(reference)) = (a.loudness_db.get(n), speech_level(&a.loudness_db)) else {
        return 0.0;
    };
    // Within 12 dB of the speech level is plainly speech; 24 dB below is not.
    ((l - (reference - 24.0)) / 12.0).clamp(0.0, 1.0)
}

/// The level of loud speech: the 90th percentile of the frames above −90 dB.
fn speech_level(db: &[f32]) -> Option<f32> {
    let mut v: Vec<f32> = db
        .iter()
        .copied()
        .filter(|x| x.is_finite() && *x > -90.0)
        .collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f32::total_cmp);
    Some(v[(v.len() - 1) * 9 / 10])
}

/// Per-frame vowel openness from loudness: 1 at the speech level, `openness_floor` at
/// `loudness_range_db` below it. Smoothed over 3 frames so one noisy frame does not flicker.
fn loudness_gain(acoustic: Option<&Track>, opts: &TimingOptions, frames: usize) -> Vec<f32> {
    let Some(a) = acoustic else {
        return vec![1.0; frames];
    };
    let Some(reference) = speech_level(&a.loudness_db) else {
        return vec![1.0; frames];
    };
    let floor = opts.openness_floor;
    let raw: Vec<f32> = (0..frames)
        .map(|n| {
            let l = a.loudness_db.get(n).copied().unwrap_or(-120.0);
            let x = ((l - (reference - opts.loudness_range_db)) / opts.loudness_range_db)
                .clamp(0.0, 1.0);
            floor + (1.0 - floor) * x
        })
        .collect();
    (0..frames)
        .map(|n| {
            let lo = n.saturating_sub(1);
            let hi = (n + 1).min(frames - 1);
            raw[lo..=hi].iter().sum::<f32>() / (hi - lo + 1) as f32
        })
        .collect()
}

/// Fills gaps with silence, resolves phone context (N and q before closures, q holding the
/// previous vowel), warns once per unknown phone, and places the visual intervals.
fn resolve(al: &Alignment, duration_s: f64, opts: &TimingOptions) -> Vec<Visual> {
    let shift = opts.shift_ms / 1000.0;
    let silence = Segment {
        start: 0.0,
        end: 0.0,
        phone: String::new(),
        line: 0,
    };
    // Contiguous segments covering 0..max(duration, last end).
    let mut segs: Vec<Segment> = Vec::with_capacity(al.segments.len() + 2);
    let mut t = 0.0f64;
    for s in &al.segments {
        let (a, b) = (s.start - shift, s.end - shift);
        if b <= t {
            continue;
        }
        let a = a.max(t);
        if a > t + 1e-9 {
            segs.push(Segment {
                start: t,
                end: a,
                ..silence.clone()
            });
        }
        segs.push(Segment {
            start: a,
            end: b,
            phone: s.phone.clone(),
            line: s.line,
        });
        t = b;
    }
    if duration_s > t + 1e-9 {
        segs.push(Segment {
            start: t,
            end: duration_s,
            ..silence
        });
    }

    let neutral = PhoneInfo {
        class: PhoneClass::Consonant,
        target: [0.0; 6],
        dominance: crate::phones::class_dominance(PhoneClass::Consonant),
    };
    let silent = PhoneInfo {
        class: PhoneClass::Silence,
        target: [0.0; 6],
        dominance: 1.0,
    };
    let mut unknown = BTreeSet::new();
    let mut infos: Vec<PhoneInfo> = segs
        .iter()
        .map(|s| {
            if s.line == 0 && s.phone.is_empty() {
                return silent.clone();
            }
            let found = if al.format.is_rhubarb() {
                opts.phones.rhubarb(&s.phone)
            } else {
                opts.phones.lookup(&s.phone)
            };
            found.cloned().unwrap_or_else(|| {
                // Once per phone; `pipeline` reports it as a warning naming the file
                // (see [`unknown_phones`]).
                if unknown.insert(s.phone.clone()) {
                    log::debug!(
                        "line {}: unknown phone `{}`: shown as a neutral mouth",
                        s.line,
                        s.phone
                    );
                }
                neutral.clone()
            })
        })
        .collect();
    let closed = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    for k in 0..infos.len() {
        let next_closure = infos
            .get(k + 1)
            .is_some_and(|i| i.class == PhoneClass::Closure);
        match infos[k].class {
            PhoneClass::Nasal | PhoneClass::Geminate if next_closure => {
                infos[k].class = PhoneClass::Closure;
                infos[k].target = closed;
                infos[k].dominance = crate::phones::class_dominance(PhoneClass::Closure);
            }
            PhoneClass::Geminate => {
                // っ before a non-labial: the mouth holds the previous vowel, half-closed.
                if let Some(prev) = k.checked_sub(1).map(|p| infos[p].clone())
                    && prev.class == PhoneClass::Vowel
                {
                    let mut t = prev.target;
                    t.iter_mut().for_each(|w| *w *= 0.5);
                    infos[k].target = t;
                }
            }
            PhoneClass::Silence => {
                let short = segs[k].duration() * 1000.0 < opts.short_pause_ms;
                if short && k > 0 && k + 1 < infos.len() {
                    infos[k].dominance = crate::phones::class_dominance(PhoneClass::Consonant);
                }
            }
            _ => {}
        }
    }

    let lead = opts.lead_ms / 1000.0;
    let mut out: Vec<Visual> = Vec::with_capacity(segs.len());
    for (k, (s, info)) in segs.iter().zip(infos).enumerate() {
        // The transition into segment k moves earlier by the lead, at most a fraction of the
        // segment before it; the one out of k likewise into k itself.
        let vs = if k == 0 {
            s.start
        } else {
            s.start - lead.min(opts.max_lead_fraction * segs[k - 1].duration())
        };
        let ve = if k + 1 == segs.len() {
            s.end
        } else {
            s.end - lead.min(opts.max_lead_fraction * s.duration())
        };
        let (att, rel) = match info.class {
            PhoneClass::Vowel | PhoneClass::Silence => {
                (opts.vowel_attack_ms, opts.vowel_release_ms)
            }
            _ => (opts.consonant_attack_ms, opts.consonant_release_ms),
        };
        out.push(Visual {
            closure: info.class == PhoneClass::Closure,
            info,
            vs,
            ve,
            tau_att: att / 3000.0,
            tau_rel: rel / 3000.0,
        });
    }
    out
}

/// Unknown phones of an alignment under a phone map (for a warning that names file and lines).
pub fn unknown_phones(al: &Alignment, phones: &PhoneMap) -> Vec<(String, usize)> {
    let mut seen = BTreeSet::new();
    al.segments
        .iter()
        .filter(|s| {
            let known = if al.format.is_rhubarb() {
                phones.rhubarb(&s.phone).is_some()
            } else {
                phones.lookup(&s.phone).is_some()
            };
            !known && seen.insert(s.phone.clone())
        })
        .map(|s| (s.phone.clone(), s.line))
        .collect()
}
