//! The spectrogram lane's picture (0–5 kHz, 5 ms hop) and the formant track drawn over it
//! (F1–F3 from the analysis crate's formant tracker, the same numbers `kuchipaku formants` prints).

use egui::{Color32, ColorImage};

/// Highest frequency shown.
pub const MAX_HZ: f64 = 5000.0;

/// A spectrogram image (time left to right, low frequencies at the bottom) and formants.
#[derive(Clone)]
pub struct Spectrogram {
    pub image: ColorImage,
    /// Seconds covered by the image's width.
    pub duration: f64,
    /// `(time, [F1, F2, F3])`, Hz, `None` where the tracker found no formant.
    pub formants: Vec<(f64, [Option<f32>; 3])>,
}

impl Spectrogram {
    /// Computes the picture and the formant track for mono `samples` at `rate` Hz.
    pub fn new(samples: &[f32], rate: u32) -> Option<Self> {
        if rate == 0 || samples.len() < 64 {
            return None;
        }
        let rate_f = f64::from(rate);
        let n = ((rate_f * 0.025) as usize)
            .next_power_of_two()
            .clamp(64, 8192);
        let duration = samples.len() as f64 / rate_f;
        // 5 ms hop, but at most 4096 columns so long files stay a small texture.
        let hop = ((rate_f * 0.005) as usize).max(samples.len() / 4096).max(1);
        let cols = samples.len().div_ceil(hop).max(1);
        let bins = ((MAX_HZ / rate_f * n as f64) as usize).clamp(2, n / 2);
        let mut planner = realfft::RealFftPlanner::<f32>::new();
        let fft = planner.plan_fft_forward(n);
        let window: Vec<f32> = (0..n)
            .map(|i| 0.5 - 0.5 * (std::f32::consts::TAU * i as f32 / n as f32).cos())
            .collect();
        let mut input = fft.make_input_vec();
        let mut output = fft.make_output_vec();
        let mut db = vec![0f32; cols * bins];
        for c in 0..cols {
            let centre = c * hop;
            for (i, x) in input.iter_mut().enumerate() {
                let s = (centre + i)
                    .checked_sub(n / 2)
                    .and_then(|j| samples.get(j))
                    .copied()
                    .unwrap_or(0.0);
                *x = s * window[i];
            }
            if fft.process(&mut input, &mut output).is_err() {
                return None;
            }
            for b in 0..bins {
                let p = output[b].norm_sqr().max(1e-12);
                db[c * bins + b] = 10.0 * p.log10();
            }
        }
        let top = db.iter().copied().fold(f32::MIN, f32::max);
        let mut pixels = vec![Color32::BLACK; cols * bins];
        for c in 0..cols {
            for b in 0..bins {
                // 70 dB of range below the loudest bin.
                let v = ((db[c * bins + b] - top + 70.0) / 70.0).clamp(0.0, 1.0);
                pixels[(bins - 1 - b) * cols + c] = heat(v);
            }
        }
        let formants = kuchipaku_analysis::audio::Audio::new(samples.to_vec(), rate)
            .ok()
            .and_then(|a| {
                kuchipaku_analysis::formant::analyze_formants(&a, &Default::default()).ok()
            })
            .map(|frames| frames.into_iter().map(|f| (f.time, f.f)).collect())
            .unwrap_or_default();
        Some(Self {
            image: ColorImage::new([cols, bins], pixels),
            duration,
            formants,
        })
    }
}

/// Dark blue → magenta → orange → pale yellow.
fn heat(v: f32) -> Color32 {
    let stops = [
        (0.0, [8, 8, 24]),
        (0.35, [80, 20, 110]),
        (0.65, [220, 80, 60]),
        (1.0, [255, 240, 170]),
    ];
    let mut out = stops[0].1;
    for w in stops.windows(2) {
        let ((a, ca), (b, cb)) = (w[0], w[1]);
        if v >= a && v <= b {
            let u = (v - a) / (b - a);
            out = std::array::from_fn(|i| {
                (f32::from(ca[i]) + (f32::from(cb[i]) - f32::from(ca[i])) * u) as u8
            });
        }
    }
    Color32::from_rgb(out[0], out[1], out[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tone_lights_its_row() {
        let rate = 16_000;
        let s: Vec<f32> = (0..rate)
            .map(|i| (i as f32 * 1000.0 * std::f32::consts::TAU / rate as f32).sin() * 0.5)
            .collect();
        let sp = Spectrogram::new(&s, rate as u32).expect("spectrogram");
        let [w, h] = sp.image.size;
        assert!(w >= 190 && h > 10);
        // 1 kHz of 0-5 kHz: a fifth up from the bottom.
        let row = |y: usize| sp.image.pixels[y * w + w / 2];
        let lum = |c: Color32| u32::from(c.r()) + u32::from(c.g()) + u32::from(c.b());
        let tone_row = h - 1 - (h as f64 * 1000.0 / MAX_HZ) as usize;
        assert!(
            lum(row(tone_row)) > lum(row(h / 10)) + 200,
            "1 kHz row is bright"
        );
        assert!(Spectrogram::new(&[], 16_000).is_none());
    }
}
