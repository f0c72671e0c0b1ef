//! How open the mouth is, from the level envelope and the spectrum: closures of m/b/p (and
//! silence) are quiet relative to the running speech level, or carry a nasal murmur / voice bar
//! (energy concentrated below [`HIGH_SPLIT_HZ`](crate::features::HIGH_SPLIT_HZ), far from every
//! calibrated vowel).

/// Settings of the openness decision: a logistic model
/// `open = σ(level_weight·rel/10 + high_weight·high/10 + distance_weight·ln d² + bias)` where `rel`
/// is the frame level relative to the running speech level (dB, clipped to −40…5), `high` the
/// frame's high-band share relative to the calibrated vowels' lowest (dB), `d²` the normalised
/// distance to the nearest calibrated vowel.
///
/// The weights were fitted (logistic regression, classes balanced) on the centre frames of vowels
/// against m/b/p closures of two development speakers (corpus spk0, spk1) and checked on two
/// held-out ones (spk2, spk3).
#[derive(Debug, Clone, PartialEq)]
pub struct ClosureOptions {
    pub level_weight: f32,
    pub high_weight: f32,
    pub distance_weight: f32,
    pub bias: f32,
    /// How fast the running speech level falls (dB per second) after a loud frame.
    pub level_decay_db_per_s: f32,
}

impl Default for ClosureOptions {
    fn default() -> Self {
        Self {
            level_weight: 2.42,
            high_weight: 3.5,
            distance_weight: -1.07,
            bias: 4.21,
            level_decay_db_per_s: 8.0,
        }
    }
}

/// The lowest speech level the tracker assumes (dBFS): 25 dB under a line that peaks at
/// −40 dBFS, 55 dB over digital silence.
pub const LEVEL_FLOOR_DB: f32 = -65.0;

/// Running speech level: follows peaks at once, falls slowly. Causal, so streaming equals offline.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelTracker {
    level: Option<f32>,
    decay_per_frame: f32,
}

impl LevelTracker {
    /// `initial` (dB) is the level before any speech (e.g. the calibration's vowel level).
    pub fn new(initial: Option<f32>, decay_db_per_s: f32, step_s: f64) -> Self {
        Self {
            level: initial,
            decay_per_frame: decay_db_per_s * step_s as f32,
        }
    }

    /// Updates with one frame's loudness and returns the level.
    ///
    /// The level decays towards quieter speech, but never below [`LEVEL_FLOOR_DB`]: in a long
    /// stretch of digital silence (a muted microphone, a pause in a take) it would otherwise
    /// sink to the silence itself, which would then read as speech at its own level.
    pub fn update(&mut self, loudness_db: f32) -> f32 {
        let l = match self.level {
            None if loudness_db > -60.0 => loudness_db,
            None => return -30.0,
            Some(prev) => loudness_db
                .max(prev - self.decay_per_frame)
                .max(LEVEL_FLOOR_DB),
        };
        self.level = Some(l);
        l
    }
}

/// The background's level: the recording's noise floor, for telling a steady hiss from speech.
/// It follows every dip at once and rises slowly (minimum statistics: speech dips to the floor
/// between syllables and in closures several times a second, so the floor stays on the noise
/// under running speech). Causal, so streaming equals offline.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseFloor {
    floor: Option<f32>,
    rise_per_frame: f32,
}

/// How fast the noise floor may rise (dB per second) when the input gets louder.
pub const NOISE_RISE_DB_PER_S: f32 = 3.0;
/// A frame this many dB over the noise floor is half speech, half noise ([`NoiseFloor::gate`]).
pub const NOISE_GATE_DB: f32 = 4.0;

impl NoiseFloor {
    pub fn new(step_s: f64) -> Self {
        Self {
            floor: None,
            rise_per_frame: NOISE_RISE_DB_PER_S * step_s as f32,
        }
    }

    /// Updates with one frame's loudness and returns the floor (dB).
    pub fn update(&mut self, loudness_db: f32) -> f32 {
        let f = match self.floor {
            None => loudness_db,
            Some(prev) => loudness_db.min(prev + self.rise_per_frame),
        };
        self.floor = Some(f);
        f
    }

    /// 0..1: how far `loudness_db` stands out of the noise floor `floor_db`; 0.5 at
    /// [`NOISE_GATE_DB`] over it, above 0.99 from 9 dB over it. A steady hiss sits within a dB
    /// or two of its own floor and gates to about 0.05; digital silence has a floor of −120 dB
    /// and gates nothing.
    pub fn gate(loudness_db: f32, floor_db: f32) -> f32 {
        let v = sigmoid(loudness_db - floor_db - NOISE_GATE_DB);
        if v.is_finite() { v } else { 0.0 }
    }
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Openness in 0..1 from loudness relative to the speech level, the vowel distance and the
/// high-band share relative to the calibrated vowels (see [`ClosureOptions`]).
pub fn openness(
    o: &ClosureOptions,
    loudness_db: f32,
    level_db: f32,
    nearest_d2: f32,
    high_rel_db: f32,
) -> f32 {
    let rel = (loudness_db - level_db).clamp(-40.0, 5.0);
    let z = o.level_weight * rel / 10.0
        + o.high_weight * high_rel_db.clamp(-60.0, 30.0) / 10.0
        + o.distance_weight * nearest_d2.clamp(0.1, 1e6).ln()
        + o.bias;
    let v = sigmoid(z);
    if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    }
}
