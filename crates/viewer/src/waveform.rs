//! Min/max envelope of the audio for drawing the waveform at any zoom.

/// Samples per bucket of the envelope.
const BUCKET: usize = 32;

/// The audio's min and max per bucket of 32 samples.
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

    /// Length in seconds.
    pub fn duration(&self) -> f64 {
        if self.rate <= 0.0 {
            return 0.0;
        }
        (self.mins.len() * BUCKET) as f64 / self.rate
    }

    /// The whole waveform as an image `height` pixels tall, about one column per millisecond
    /// (at most 8192): drawn as one textured rectangle, it costs the renderer far less than a
    /// line per pixel column.
    pub fn image(&self, height: usize, color: egui::Color32) -> egui::ColorImage {
        let d = self.duration();
        let w = ((d * 1000.0) as usize).clamp(1, 8192);
        let h = height.max(2);
        let mut pixels = vec![egui::Color32::TRANSPARENT; w * h];
        let half = (h as f32 - 1.0) * 0.5;
        for x in 0..w {
            let t0 = d * x as f64 / w as f64;
            let t1 = d * (x + 1) as f64 / w as f64;
            let (lo, hi) = self.range(t0, t1);
            let y0 = ((half - hi.clamp(-1.0, 1.0) * half).floor().max(0.0) as usize).min(h - 1);
            let y1 = ((half - lo.clamp(-1.0, 1.0) * half).ceil().max(0.0) as usize).min(h - 1);
            for y in y0..=y1.max(y0) {
                pixels[y * w + x] = color;
            }
        }
        egui::ColorImage::new([w, h], pixels)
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
