//! The analysis result: one row of mouth-shape weights α_i per animation frame.

use serde::{Deserialize, Serialize};
use std::io::Write;

/// Version of the track JSON format written by [`Track::to_json`].
pub const TRACK_VERSION: u32 = 1;

/// The five Japanese vowels, in the order they appear as track columns.
pub const VOWELS: [&str; 5] = ["a", "i", "u", "e", "o"];

/// The closed-lips shape (m, b, p and their palatalised forms).
pub const CLOSED: &str = "m_b_p";

/// The default shape set of a track: the five vowels, then closed lips.
pub fn default_shapes() -> Vec<String> {
    VOWELS
        .iter()
        .chain(std::iter::once(&CLOSED))
        .map(|s| (*s).to_owned())
        .collect()
}

/// A reduced curve for one shape: keys at frame indices, linear in between.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShapeKeys {
    pub shape: String,
    /// `(frame, weight)` pairs, strictly increasing frames, first and last frame always present.
    pub keys: Vec<(u32, f32)>,
}

/// Keyframe reduction result stored with a track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Keyframes {
    /// The bound every frame satisfies: |reconstructed − original| ≤ max_error.
    pub max_error: f32,
    /// Frames of the keys shared by all shapes (joint reduction), increasing.
    pub frames: Vec<u32>,
    /// Per-shape keys (values at `frames`).
    pub shapes: Vec<ShapeKeys>,
}

/// Where a track came from (paths as given by the user).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackSource {
    pub audio: Option<String>,
    pub calibration: Option<String>,
    pub alignment: Option<String>,
}

/// Mouth-shape weights per animation frame.
///
/// Frame `n` covers `[n / fps, (n + 1) / fps)` of picture time; its [`time`](Track::time) is the
/// centre, `(n + 0.5) / fps`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Track {
    pub version: u32,
    /// Animation frames per second.
    pub fps: f64,
    /// Length of the audio in seconds.
    pub duration_s: f64,
    /// Visual lead used by the timing model, in milliseconds (picture ahead of sound).
    pub lead_ms: f64,
    /// Column names; the first five are always `a i u e o`.
    pub shapes: Vec<String>,
    /// `weights[frame][shape]`, each in `0..=1`.
    pub weights: Vec<Vec<f32>>,
    /// Mean loudness per frame in dB (relative to full scale), same length as `weights`.
    pub loudness_db: Vec<f32>,
    /// Optional reduced keys (see `keyframes`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keys: Option<Keyframes>,
    #[serde(default)]
    pub source: TrackSource,
}

impl Track {
    /// An all-zero track of `frames` frames with the default shapes.
    pub fn zeros(fps: f64, frames: usize, duration_s: f64) -> Self {
        let shapes = default_shapes();
        Self {
            version: TRACK_VERSION,
            fps,
            duration_s,
            lead_ms: 0.0,
            weights: vec![vec![0.0; shapes.len()]; frames],
            loudness_db: vec![f32::NEG_INFINITY.max(-120.0); frames],
            shapes,
            keys: None,
            source: TrackSource::default(),
        }
    }

    /// Number of animation frames.
    pub fn len(&self) -> usize {
        self.weights.len()
    }

    /// True when the track has no frames.
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }

    /// Centre of frame `n` in seconds.
    pub fn time(&self, n: usize) -> f64 {
        (n as f64 + 0.5) / self.fps
    }

    /// Index of a shape column by name.
    pub fn shape_index(&self, name: &str) -> Option<usize> {
        self.shapes.iter().position(|s| s == name)
    }

    /// Weight of `shape` at frame `n` (0 when either is out of range).
    pub fn weight(&self, n: usize, shape: &str) -> f32 {
        match (self.weights.get(n), self.shape_index(shape)) {
            (Some(row), Some(i)) => row.get(i).copied().unwrap_or(0.0),
            _ => 0.0,
        }
    }

    /// Frame nearest to picture time `t` seconds, clamped to the track.
    pub fn frame_at(&self, t: f64) -> usize {
        if self.weights.is_empty() {
            return 0;
        }
        let n = (t * self.fps).floor();
        (n.max(0.0) as usize).min(self.weights.len() - 1)
    }

    /// Writes the CSV form: `frame,time,<shapes…>`, one row per frame.
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        write!(w, "frame,time")?;
        for s in &self.shapes {
            write!(w, ",{s}")?;
        }
        writeln!(w)?;
        for (n, row) in self.weights.iter().enumerate() {
            write!(w, "{n},{:.6}", self.time(n))?;
            for v in row {
                write!(w, ",{v:.4}")?;
            }
            writeln!(w)?;
        }
        Ok(())
    }

    /// Serialises to pretty JSON.
    pub fn to_json(&self) -> String {
        // A Track holds only strings, numbers and vectors: serialisation cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parses a track JSON, checking the version and the shape of the weight matrix.
    pub fn from_json(text: &str) -> Result<Self, TrackError> {
        let t: Track = serde_json::from_str(text).map_err(TrackError::Json)?;
        if t.version > TRACK_VERSION {
            return Err(TrackError::Version(t.version));
        }
        if !(t.fps.is_finite() && t.fps > 0.0) {
            return Err(TrackError::Invalid(format!(
                "fps {} is not positive",
                t.fps
            )));
        }
        if let Some((n, row)) = t
            .weights
            .iter()
            .enumerate()
            .find(|(_, r)| r.len() != t.shapes.len())
        {
            return Err(TrackError::Invalid(format!(
                "frame {n} has {} weights for {} shapes",
                row.len(),
                t.shapes.len()
            )));
        }
        if t.weights.iter().flatten().any(|v| !v.is_finite()) {
            return Err(TrackError::Invalid(
                "a weight is not a finite number".into(),
            ));
        }
        Ok(t)
    }
}

/// Why a track file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    #[error("not a kuchipaku track: {0}")]
    Json(#[source] serde_json::Error),
    #[error("track version {0} is newer than this kuchipaku understands")]
    Version(u32),
    #[error("invalid track: {0}")]
    Invalid(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_header_and_frame_centres() {
        let mut t = Track::zeros(100.0, 3, 0.03);
        t.weights[1][0] = 0.5;
        let mut out = Vec::new();
        t.write_csv(&mut out).expect("write to memory");
        let text = String::from_utf8(out).expect("utf8");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "frame,time,a,i,u,e,o,m_b_p");
        assert_eq!(
            lines[2],
            "1,0.015000,0.5000,0.0000,0.0000,0.0000,0.0000,0.0000"
        );
        assert_eq!(lines.len(), 4);
    }

    #[test]
    fn json_round_trip_and_validation() {
        let t = Track::zeros(30.0, 2, 0.066);
        let back = Track::from_json(&t.to_json()).expect("round trip");
        assert_eq!(back, t);
        let bad = t.to_json().replace("\"version\": 1", "\"version\": 99");
        assert!(matches!(
            Track::from_json(&bad),
            Err(TrackError::Version(99))
        ));
        assert!(Track::from_json("{").is_err());
    }
}
