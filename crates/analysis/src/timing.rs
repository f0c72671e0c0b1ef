//! The timing model: phone segments → mouth-shape weights α_i(t) at the animation frame rate.
//!
//! *Over 800 lines on purpose: the four layers below share each segment's state and are tuned
//! together, so they are read in one place; the last 30 lines are tests.*
//!
//! Every phone has a **centre** (the middle `1 − 2·centre_margin` of it, 60 % by default) where
//! it shows its own shape, and two **edges** where the mouth moves to and from its neighbours.
//! The per-class times (attack before a phone, release after it) are data, in
//! `assets/timing.json` ([`ClassTimings`]); the other constants are [`TimingOptions`] fields read
//! from the same file. Per frame, four layers:
//!
//! 1. **Shape: dominance blend** (after Cohen & Massaro 1993) over every segment that is not a
//!    lip closure: a target (the phone's shape, see [`crate::phones`]) and a dominance that is
//!    flat across the segment and decays outside it, `D(t) = α·exp(−3·Δt/T)`, with `T` the
//!    class's attack time before the segment (anticipation: down to 5 % at `attack_ms` ahead)
//!    and its release time after it (carry-over). Vowels have long, strong influence,
//!    consonants short and weak, so they take their shape from the vowels around them
//!    (coarticulation). The blend is `Σ D·target / Σ D`.
//! 2. **Vowel floor.** Coarticulation never pulls a vowel's centre more than `vowel_floor`
//!    (30 %) below its target: where the blend's weight of the vowel's own shape is lower, the
//!    blend is mixed toward the target just enough (so with a one-shape target no other shape
//!    can win there). The floor fades in from the vowel's visual start to its centre and out
//!    again, so the curve stays continuous.
//! 3. **Closures** (m/b/p, `N` or `q` before them, Rhubarb `A`): a closure weight `c` that is 1
//!    across a run of consecutive closures (m-b, N-m, q-p stay shut between them), ramps in
//!    (smoothstep) over the closure class's `attack_ms` before the run's visual start (the lips
//!    meet as the closure's sound starts) and out over its `release_ms` centred on the run's
//!    visual end (the half inside the run stops where the closure's centre ends, so the centre
//!    is shut; opening across the boundary keeps an aligner's late release from closing the
//!    vowel after it). The part outside the run takes at most `max_ramp_fraction` of the
//!    neighbouring phone. It scales the vowels down (`vowels·(1 − c)`) and sets `m_b_p`. A run that no frame centre
//!    falls in (a short /p/ at 24–30 fps) still gets the frame nearest its centre fully
//!    closed, so no closure is ever lost; those frames are the only ones the floor of layer 4
//!    does not touch.
//! 4. **Openness.** With an acoustic track, loudness scales vowel openness between
//!    `openness_floor` and 1 (quiet vowels open less) but never changes which vowel it is. In a
//!    vowel's centre the openness (after closures and loudness) never drops below
//!    `vowel_open_min` (0.5), so a voiced vowel's own weight there is at least
//!    `(1 − vowel_floor)·vowel_open_min` = 0.35 of its target: above the 0.25 at which a mouth
//!    counts as closed, however short the vowel (one frame at 24 fps still opens) and however
//!    near a closure. In segments labelled silence where the audio is plainly speech (an
//!    aligner that ate a weak onset), the acoustic vowel weights show through. A consonant
//!    longer than `long_consonant_ms` (120) that is as loud as the speech is voiced: the lips
//!    are apart, and the shape the vowels around it give is opened to at least
//!    `long_consonant_open` (0.35), so a phone loop that reads a vowel as one long consonant
//!    does not shut the mouth on it.
//!
//! Curves are continuous in time: every change is a smoothstep or an exponential, except a
//! closure's onset, which may snap when the phone before it is short, and the forced frame of a
//! closure shorter than a frame.
//!
//! **Visual lead.** In natural speech the face moves before the sound (tens of ms; animators key
//! the mouth 1–2 frames early). `lead_ms` (default [`DEFAULT_LEAD_MS`] = 40 ms, about one frame
//! at 24–30 fps, inside ITU-R BT.1359's 45 ms detectability for sound-late) moves every
//! *transition* earlier: the visual boundary between two phones is `boundary − lead`, but never
//! more than `max_lead_fraction` (15 %) of the phone it cuts into. The centres stay where the
//! audio has them (the floors of layers 2 and 4 are placed in audio time), so scored against
//! the audio's phone labels the lead costs only frames at phone edges. `lead_ms = 0` is the
//! audio-time truth. A plain global shift is `shift_ms` (default 0); [`shift_track`] applies
//! shift and lead to a track made without an alignment, where there are no boundaries to bound
//! the lead by and it is a plain shift too.

use crate::align::{Alignment, Segment};
use crate::phones::{PhoneClass, PhoneInfo, PhoneMap};
use crate::track::{CLOSED, Track, VOWELS};
use crate::{Error, Result};
use serde::Deserialize;
use std::collections::BTreeSet;
use std::sync::OnceLock;

/// Default visual lead, ms (see the module docs).
pub const DEFAULT_LEAD_MS: f64 = 40.0;

const BUILTIN: &str = include_str!("../../../assets/timing.json");

/// Attack and release of one phone class, ms (see `assets/timing.json` for their meaning).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassTiming {
    pub attack_ms: f64,
    pub release_ms: f64,
}

/// Attack and release per phone class.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassTimings {
    pub vowel: ClassTiming,
    pub closure: ClassTiming,
    pub consonant: ClassTiming,
    pub nasal: ClassTiming,
    pub geminate: ClassTiming,
    pub silence: ClassTiming,
}

impl ClassTimings {
    /// The times of `class`.
    pub fn get(&self, class: PhoneClass) -> ClassTiming {
        match class {
            PhoneClass::Vowel => self.vowel,
            PhoneClass::Closure => self.closure,
            PhoneClass::Consonant => self.consonant,
            PhoneClass::Nasal => self.nasal,
            PhoneClass::Geminate => self.geminate,
            PhoneClass::Silence => self.silence,
        }
    }

    fn all(&self) -> [(&'static str, ClassTiming); 6] {
        [
            ("vowel", self.vowel),
            ("closure", self.closure),
            ("consonant", self.consonant),
            ("nasal", self.nasal),
            ("geminate", self.geminate),
            ("silence", self.silence),
        ]
    }
}

/// `assets/timing.json`.
#[derive(Debug, Clone, Deserialize)]
struct TimingFile {
    #[allow(dead_code)]
    version: u32,
    #[allow(dead_code)]
    about: String,
    classes: ClassTimings,
    centre_margin: f64,
    max_ramp_fraction: f64,
    vowel_floor: f32,
    vowel_open_min: f32,
    max_lead_fraction: f64,
    short_pause_ms: f64,
    openness_floor: f32,
    loudness_range_db: f32,
    long_consonant_ms: f64,
    long_consonant_open: f32,
}

fn builtin_file() -> &'static TimingFile {
    static FILE: OnceLock<TimingFile> = OnceLock::new();
    FILE.get_or_init(|| {
        // Compiled in and parsed by a unit test: a failure here is a broken build.
        serde_json::from_str(BUILTIN).expect("assets/timing.json parses (tested)")
    })
}

/// Options of the timing model. The defaults come from `assets/timing.json`.
#[derive(Debug, Clone)]
pub struct TimingOptions {
    /// Animation frames per second (default 30).
    pub fps: f64,
    /// Visual lead of transitions in ms (default 40), capped per phone by `max_lead_fraction`.
    pub lead_ms: f64,
    /// Pure global shift in ms, positive = picture earlier (default 0).
    pub shift_ms: f64,
    /// Attack and release per phone class.
    pub classes: ClassTimings,
    /// Part of a phone, at each end, where the mouth may move toward its neighbours (0.2: the
    /// centre 60 % holds the phone's shape).
    pub centre_margin: f64,
    /// Largest part of the neighbouring phone a closure's ramp may take (0.5).
    pub max_ramp_fraction: f64,
    /// The most coarticulation may pull a vowel's centre below its target, as a fraction of
    /// the target (0.3).
    pub vowel_floor: f32,
    /// Least openness (after closures and loudness) in a vowel's centre, 0..1 (0.5).
    pub vowel_open_min: f32,
    /// Largest part of a phone a transition may move into with the lead (0.15).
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
    /// A consonant other than a lip closure, nasal or geminate that lasts longer than this (ms,
    /// default 120: longer than Japanese stops, flaps and most fricatives) and is as loud as
    /// the speech around it (the acoustic track's level) is voiced speech: there the mouth keeps
    /// the shape the vowels around it give, opened to at least
    /// [`long_consonant_open`](Self::long_consonant_open). A phone loop that reads a vowel as one
    /// long consonant then no longer shuts the mouth on it; short consonants are untouched.
    pub long_consonant_ms: f64,
    /// Least openness (largest vowel weight) in a long, loud consonant, scaled by how plainly
    /// the frame is speech, 0..1 (default 0.35, a vowel centre's own least).
    pub long_consonant_open: f32,
    /// The phone table.
    pub phones: PhoneMap,
}

impl Default for TimingOptions {
    fn default() -> Self {
        let f = builtin_file();
        Self {
            fps: 30.0,
            lead_ms: DEFAULT_LEAD_MS,
            shift_ms: 0.0,
            classes: f.classes,
            centre_margin: f.centre_margin,
            max_ramp_fraction: f.max_ramp_fraction,
            vowel_floor: f.vowel_floor,
            vowel_open_min: f.vowel_open_min,
            max_lead_fraction: f.max_lead_fraction,
            short_pause_ms: f.short_pause_ms,
            openness_floor: f.openness_floor,
            loudness_range_db: f.loudness_range_db,
            acoustic_in_silence: true,
            long_consonant_ms: f.long_consonant_ms,
            long_consonant_open: f.long_consonant_open,
            phones: PhoneMap::builtin(),
        }
    }
}

impl TimingOptions {
    /// Checks every option; a lead over 125 ms is allowed with a warning.
    pub fn validate(&self) -> Result<()> {
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(Error::Parameter(format!(
                "fps must be positive, got {}",
                self.fps
            )));
        }
        for (name, t) in self.classes.all() {
            for (what, v) in [("attack_ms", t.attack_ms), ("release_ms", t.release_ms)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(Error::Parameter(format!(
                        "{name} {what} must be positive, got {v}"
                    )));
                }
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
        if !(self.centre_margin > 0.0 && self.centre_margin < 0.5) {
            return Err(Error::Parameter(format!(
                "centre_margin must be in 0..0.5, got {}",
                self.centre_margin
            )));
        }
        if !(0.0..=self.centre_margin).contains(&self.max_lead_fraction) {
            return Err(Error::Parameter(format!(
                "max_lead_fraction must be in 0..centre_margin ({}), got {}",
                self.centre_margin, self.max_lead_fraction
            )));
        }
        if !(self.max_ramp_fraction > 0.0 && self.max_ramp_fraction <= 1.0) {
            return Err(Error::Parameter(format!(
                "max_ramp_fraction must be in 0..1, got {}",
                self.max_ramp_fraction
            )));
        }
        if !(self.long_consonant_ms.is_finite() && self.long_consonant_ms >= 0.0) {
            return Err(Error::Parameter("long_consonant_ms must be ≥ 0".into()));
        }
        for (name, v, hi) in [
            ("long_consonant_open", self.long_consonant_open, 1.0),
            ("openness_floor", self.openness_floor, 1.0),
            ("vowel_open_min", self.vowel_open_min, 1.0),
            ("vowel_floor", self.vowel_floor, 0.5),
        ] {
            if !(0.0..=hi).contains(&v) {
                return Err(Error::Parameter(format!(
                    "{name} must be in 0..{hi}, got {v}"
                )));
            }
        }
        if !(self.loudness_range_db.is_finite() && self.loudness_range_db > 0.0) {
            return Err(Error::Parameter(
                "loudness_range_db must be positive".into(),
            ));
        }
        if !(self.short_pause_ms.is_finite() && self.short_pause_ms >= 0.0) {
            return Err(Error::Parameter("short_pause_ms must be ≥ 0".into()));
        }
        Ok(())
    }
}

/// A segment as the model sees it: resolved phone info, its audio and visual intervals.
#[derive(Debug, Clone)]
struct Visual {
    info: PhoneInfo,
    /// Audio interval (after the global shift).
    s: f64,
    e: f64,
    /// Visual interval (after the lead).
    vs: f64,
    ve: f64,
    /// Attack and release time constants, s (already divided by 3).
    tau_att: f64,
    tau_rel: f64,
}

impl Visual {
    fn closure(&self) -> bool {
        self.info.class == PhoneClass::Closure
    }

    /// The centre in audio time, where the phone holds its shape.
    fn centre(&self, margin: f64) -> (f64, f64) {
        let d = self.e - self.s;
        (self.s + margin * d, self.e - margin * d)
    }

    /// 0..1: how much the vowel's floors apply at `t` (1 in its centre, fading to 0 at its
    /// visual ends).
    fn floor_weight(&self, t: f64, margin: f64) -> f64 {
        let (a, b) = self.centre(margin);
        if t < self.vs || t > self.ve {
            0.0
        } else if t < a {
            smoothstep((t - self.vs) / (a - self.vs).max(1e-9))
        } else if t > b {
            smoothstep((self.ve - t) / (self.ve - b).max(1e-9))
        } else {
            1.0
        }
    }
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
    let (closure, forced) = closure_weights(&visuals, opts, frames);

    // The speech level, once: what openness and "plainly speech" are measured against.
    let reference = acoustic.and_then(|a| speech_level(&a.loudness_db));
    let gain = loudness_gain(acoustic, reference, opts, frames);
    let acoustic_vowels = acoustic.map(|a| {
        VOWELS
            .iter()
            .map(|v| a.shape_index(v))
            .collect::<Vec<Option<usize>>>()
    });
    let long_consonant_s = opts.long_consonant_ms / 1000.0;
    let margin = opts.centre_margin;
    let keep = 1.0 - f64::from(opts.vowel_floor);
    let open_min = f64::from(opts.vowel_open_min);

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
            if t >= v.vs && t <= v.ve && here.is_none() {
                here = Some(v);
            }
            if v.closure() {
                // Lips shut are layer 3; the shape blends across them.
                continue;
            }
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
                1.0
            } * f64::from(v.info.dominance);
            sum += d;
            for (a, w) in acc.iter_mut().zip(v.info.target) {
                *a += d * f64::from(w);
            }
        }
        let mut shape = [0.0f64; 6];
        if sum > 0.0 {
            for (s, a) in shape.iter_mut().zip(acc) {
                *s = a / sum;
            }
        }

        // Layers 2 and 4: the vowel's floors, weighted from 0 at its visual ends to 1 in its
        // centre.
        let mut phi = 0.0f64;
        if let Some(v) = here.filter(|v| v.info.class == PhoneClass::Vowel) {
            phi = v.floor_weight(t, margin);
            let target = v.info.target.map(f64::from);
            if let Some((k, &tk)) = target[..5]
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                && tk > 0.0
            {
                let need = phi * keep * tk;
                if shape[k] < need {
                    let lambda = ((need - shape[k]) / (tk - shape[k])).clamp(0.0, 1.0);
                    for (s, t) in shape.iter_mut().zip(target) {
                        *s = (1.0 - lambda) * *s + lambda * t;
                    }
                }
            }
        }

        let mut c = closure[n];
        let g = f64::from(gain[n]);
        let open = if forced[n] {
            1.0 - c
        } else {
            c = c.min(1.0 - phi * open_min);
            ((1.0 - c) * g).max(phi * open_min)
        };
        let row = &mut track.weights[n];
        for k in 0..5 {
            row[k] = (shape[k] * open).clamp(0.0, 1.0) as f32;
        }
        row[ci] = (c + (1.0 - c) * shape[5]).clamp(0.0, 1.0) as f32;

        // A long consonant as loud as the speech around it: the lips are apart.
        if let (Some(r), Some(v)) = (reference, here)
            && v.info.class == PhoneClass::Consonant
            && v.ve - v.vs > long_consonant_s
            && c == 0.0
        {
            let want = opts.long_consonant_open * speechiness(acoustic, n, r);
            let m = row[..5].iter().copied().fold(0.0f32, f32::max);
            if m > 1e-4 && m < want {
                for w in row[..5].iter_mut() {
                    *w = (*w * want / m).clamp(0.0, 1.0);
                }
            }
        }
        // Speech inside a labelled silence: show what the acoustics hear, never above it.
        if opts.acoustic_in_silence
            && let (Some(a), Some(idx), Some(v)) = (acoustic, acoustic_vowels.as_ref(), here)
            && v.info.class == PhoneClass::Silence
            && c == 0.0
            && let Some(r) = reference
        {
            let s = speechiness(Some(a), n, r);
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

/// Layer 3: the closure weight per frame, and which frames were forced shut because their run
/// is shorter than a frame.
fn closure_weights(
    visuals: &[Visual],
    opts: &TimingOptions,
    frames: usize,
) -> (Vec<f64>, Vec<bool>) {
    let mut closure = vec![0.0f64; frames];
    let mut forced = vec![false; frames];
    if frames == 0 {
        return (closure, forced);
    }
    let timing = opts.classes.closure;
    let (att, rel) = (timing.attack_ms / 1000.0, timing.release_ms / 1000.0);
    let frac = opts.max_ramp_fraction;
    let mut k = 0;
    while k < visuals.len() {
        if !visuals[k].closure() {
            k += 1;
            continue;
        }
        // A run of consecutive closures stays shut between them.
        let first = k;
        while k + 1 < visuals.len() && visuals[k + 1].closure() {
            k += 1;
        }
        let last = k;
        k += 1;
        let (s, e) = (visuals[first].vs, visuals[last].ve);
        // The lips close before the run (they meet as the closure's sound starts) and open
        // across its end: the release ramp is centred on the boundary, its half inside the run
        // stopping where the closure's centre (audio time) ends. The part outside the run takes
        // at most `max_ramp_fraction` of the neighbouring phone.
        let core_end = visuals[last].centre(opts.centre_margin).1;
        let (a1, a2) = first.checked_sub(1).map_or((0.0, 0.0), |p| {
            let v = &visuals[p];
            (att.min(frac * (v.ve - v.vs)), 0.0)
        });
        let (r1, r2) = visuals.get(last + 1).map_or((0.0, 0.0), |n| {
            (
                (0.5 * rel).min(e - core_end).max(0.0),
                (0.5 * rel).min(frac * (n.ve - n.vs)),
            )
        });
        let (shut, open) = (s + a2, e - r1);
        let lo = frame_of(s - a1, opts.fps, frames);
        let hi = frame_of(e + r2, opts.fps, frames) + 1;
        let mut inside = false;
        for (n, c) in closure.iter_mut().enumerate().take(hi + 1).skip(lo) {
            let t = (n as f64 + 0.5) / opts.fps;
            let w = if t < shut {
                if a1 + a2 > 0.0 {
                    smoothstep((t - (s - a1)) / (a1 + a2))
                } else {
                    0.0
                }
            } else if t > open {
                if r1 + r2 > 0.0 {
                    1.0 - smoothstep((t - open) / (r1 + r2))
                } else {
                    0.0
                }
            } else {
                inside = true;
                1.0
            };
            *c = c.max(w);
        }
        if !inside {
            let mid = 0.5 * (shut + open);
            let n = ((mid * opts.fps - 0.5).round().max(0.0) as usize).min(frames - 1);
            closure[n] = 1.0;
            forced[n] = true;
        }
    }
    (closure, forced)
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
fn speechiness(a: Option<&Track>, n: usize, reference: f32) -> f32 {
    let Some(&l) = a.and_then(|a| a.loudness_db.get(n)) else {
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
/// `reference` is the track's speech level ([`speech_level`]).
fn loudness_gain(
    acoustic: Option<&Track>,
    reference: Option<f32>,
    opts: &TimingOptions,
    frames: usize,
) -> Vec<f32> {
    let (Some(a), Some(reference)) = (acoustic, reference) else {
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

/// Moves a track made without an alignment (the acoustic track) in time by `shift_ms + lead_ms`
/// (positive = picture earlier), as [`TimingOptions`] would move an alignment: there are no
/// phone boundaries to bound the lead by, so the lead is a plain shift as well. Weights and
/// loudness are interpolated linearly between frames and held at the ends; `lead_ms` is
/// recorded in the track. Keys, if any, are dropped (reduce after shifting).
pub fn shift_track(track: &Track, shift_ms: f64, lead_ms: f64) -> Result<Track> {
    if !(lead_ms.is_finite() && lead_ms >= 0.0) {
        return Err(Error::Parameter(format!(
            "lead_ms must be ≥ 0 (use shift_ms for a delay), got {lead_ms}"
        )));
    }
    if !shift_ms.is_finite() || shift_ms.abs() > 10_000.0 {
        return Err(Error::Parameter(format!(
            "shift_ms {shift_ms} is out of range"
        )));
    }
    let mut out = track.clone();
    out.lead_ms = lead_ms;
    out.keys = None;
    let by = (shift_ms + lead_ms) / 1000.0 * track.fps;
    let n = track.len();
    if by == 0.0 || n == 0 {
        return Ok(out);
    }
    let at = |n_out: usize| -> (usize, usize, f32) {
        let x = (n_out as f64 + by).clamp(0.0, (n - 1) as f64);
        let i = x.floor() as usize;
        let j = (i + 1).min(n - 1);
        (i, j, (x - i as f64) as f32)
    };
    for k in 0..n {
        let (i, j, f) = at(k);
        for (c, w) in out.weights[k].iter_mut().enumerate() {
            *w = track.weights[i][c] * (1.0 - f) + track.weights[j][c] * f;
        }
        if let (Some(&a), Some(&b), Some(l)) = (
            track.loudness_db.get(i),
            track.loudness_db.get(j),
            out.loudness_db.get_mut(k),
        ) {
            *l = a * (1.0 - f) + b * f;
        }
    }
    Ok(out)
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
    // Backwards, so that `N q p` closes from the N on.
    for k in (0..infos.len()).rev() {
        let next_closure = infos
            .get(k + 1)
            .is_some_and(|i| i.class == PhoneClass::Closure);
        match infos[k].class {
            PhoneClass::Nasal | PhoneClass::Geminate if next_closure => {
                infos[k].class = PhoneClass::Closure;
                infos[k].target = closed;
                infos[k].dominance = crate::phones::class_dominance(PhoneClass::Closure);
            }
            _ => {}
        }
    }
    for k in 0..infos.len() {
        match infos[k].class {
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
        let ct = opts.classes.get(info.class);
        out.push(Visual {
            info,
            s: s.start,
            e: s.end,
            vs,
            ve,
            tau_att: ct.attack_ms / 3000.0,
            tau_rel: ct.release_ms / 3000.0,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_asset_parses_and_validates() {
        let f: TimingFile = serde_json::from_str(BUILTIN).expect("assets/timing.json");
        assert_eq!(f.version, 1);
        TimingOptions::default().validate().expect("defaults valid");
        // The stated guarantee: a voiced vowel's centre is open beyond the 0.25 that counts as
        // closed.
        let o = TimingOptions::default();
        assert!((1.0 - o.vowel_floor) * o.vowel_open_min > 0.3);
    }

    #[test]
    fn shift_track_moves_the_curve() {
        let mut t = Track::zeros(100.0, 100, 1.0);
        t.weights[50][0] = 1.0;
        let s = shift_track(&t, 20.0, 0.0).expect("shift");
        assert_eq!(s.weights[48][0], 1.0);
        assert_eq!(s.weights[50][0], 0.0);
        let l = shift_track(&t, 0.0, 40.0).expect("lead");
        assert_eq!(l.weights[46][0], 1.0);
        assert_eq!(l.lead_ms, 40.0);
        let d = shift_track(&t, -10.0, 0.0).expect("delay");
        assert_eq!(d.weights[51][0], 1.0);
        assert!(shift_track(&t, 0.0, -1.0).is_err());
    }
}
