//! Min/max envelope of the audio for drawing the waveform at any zoom.

/// Samples per bucket of the envelope.
const BUCKET: usize = 32;

/// The audio's min and max per bucket of [`BUCKET`] samples.
#[derive(Debug, Clone, Default)]
pub struct Waveform {
    mins: Vec<f32>,
    maxs: Vec<f32>,
    rate: f64,
}

impl Waveform {
    pub fn new(samples: &[f32], rate: u32) -> Self {
        let (mins, maxs) = samples
            .chunks(BUCKET)
            .map(|c| {
                c.iter()
                    .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)))
            })
            .unzip();
        Self {
            mins,
            maxs,
            rate: f64::from(rate),
        }
    }

    /// Min and max of the audio between two times (0, 0 where there is none).
    pub fn range(&self, t0: f64, t1: f64) -> (f32, f32) {
        if self.rate <= 0.0 || self.mins.is_empty() {
            return (0.0, 0.0);
        }
        let to_bucket = |t: f64| ((t * self.rate) / BUCKET as f64).max(0.0) as usize;
        let a = to_bucket(t0).min(self.mins.len());
        let b = to_bucket(t1).max(a + 1).min(self.mins.len());
        if a >= b {
            return (0.0, 0.0);
        }
        let lo = self.mins[a..b].iter().copied().fold(f32::MAX, f32::min);
        let hi = self.maxs[a..b].iter().copied().fold(f32::MIN, f32::max);
        (lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_ranges() {
        let mut s = vec![0.0f32; 1600];
        s[800] = 0.9;
        s[900] = -0.5;
        let w = Waveform::new(&s, 1600);
        assert_eq!(w.range(0.0, 0.4), (0.0, 0.0));
        assert_eq!(w.range(0.45, 0.6), (-0.5, 0.9));
        assert_eq!(w.range(5.0, 6.0), (0.0, 0.0));
    }
}
