//! A live take as it is recorded: the mono audio heard and the frames analysed from it, as a
//! track and as a WAV file (32-bit float, so reading it back gives the samples analysed).

use crate::error::{Result, ViewerError};
use crate::project::{PROJECT_EXTENSION, write_atomic};
use kuchipaku_analysis::Track;
use kuchipaku_analysis::stream::FrameWeights;
use std::path::{Path, PathBuf};

/// What a take has heard and analysed so far.
#[derive(Debug, Clone, Default)]
pub struct Take {
    /// Sample rate of the input (Hz).
    pub rate: u32,
    /// Animation frames per second of the analysis.
    pub fps: f64,
    /// The input averaged to mono.
    pub samples: Vec<f32>,
    /// Every frame that became final, in order.
    pub frames: Vec<FrameWeights>,
}

impl Take {
    pub fn new(rate: u32, fps: f64) -> Self {
        Self {
            rate,
            fps,
            ..Self::default()
        }
    }

    /// Seconds heard.
    pub fn duration(&self) -> f64 {
        self.samples.len() as f64 / f64::from(self.rate.max(1))
    }

    /// The frames as a track (columns `a i u e o m_b_p`, as the offline analysis writes).
    pub fn track(&self) -> Track {
        let mut t = Track::zeros(self.fps, 0, self.duration());
        self.extend_track(&mut t);
        t
    }

    /// Appends the frames `track` does not have yet (a track growing with the take).
    pub fn extend_track(&self, track: &mut Track) {
        for f in self.frames.iter().skip(track.len()) {
            track.weights.push(f.weights.to_vec());
            track.loudness_db.push(f.loudness_db);
        }
        track.duration_s = self.duration();
    }

    /// The audio as a mono 32-bit float WAV file.
    pub fn wav_bytes(samples: &[f32], rate: u32) -> Result<Vec<u8>> {
        let spec = hound::WavSpec {
            channels: 1,
            sample_rate: rate,
            bits_per_sample: 32,
            sample_format: hound::SampleFormat::Float,
        };
        let mut bytes = std::io::Cursor::new(Vec::with_capacity(44 + samples.len() * 4));
        let wav_error = ViewerError::TakeWav;
        let mut w = hound::WavWriter::new(&mut bytes, spec).map_err(wav_error)?;
        for s in samples {
            w.write_sample(*s).map_err(wav_error)?;
        }
        w.finalize().map_err(wav_error)?;
        Ok(bytes.into_inner())
    }

    /// Writes `samples` to `path` as a WAV file, atomically (a crash leaves no torn file).
    pub fn write_wav(path: &Path, samples: &[f32], rate: u32) -> Result<()> {
        write_atomic(path, &Self::wav_bytes(samples, rate)?)
    }
}

/// The audio file saved beside a take's project: `take1.kuchipaku.json` → `take1.wav`.
pub fn wav_beside(project: &Path) -> PathBuf {
    let name = project
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = name
        .strip_suffix(PROJECT_EXTENSION)
        .or_else(|| name.strip_suffix(".json"))
        .unwrap_or(&name);
    project.with_file_name(format!("{stem}.wav"))
}

/// A new file name for a take in `dir` (`take-<unix seconds>.wav`, numbered if taken).
pub fn fresh_take_path(dir: &Path) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let mut p = dir.join(format!("take-{secs}.wav"));
    let mut n = 2;
    while p.exists() {
        p = dir.join(format!("take-{secs}-{n}.wav"));
        n += 1;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(n: usize, a: f32) -> FrameWeights {
        FrameWeights {
            frame: n,
            time: (n as f64 + 0.5) / 50.0,
            weights: [a, 0.0, 0.0, 0.0, 0.0, 1.0 - a],
            loudness_db: -20.0 - n as f32,
        }
    }

    #[test]
    fn the_track_grows_with_the_frames() {
        let mut take = Take::new(8000, 50.0);
        take.samples = vec![0.0; 160];
        take.frames = vec![frame(0, 0.2)];
        let mut t = take.track();
        assert_eq!(t.len(), 1);
        assert_eq!(t.shapes, ["a", "i", "u", "e", "o", "m_b_p"]);
        take.samples.extend([0.0; 160]);
        take.frames.push(frame(1, 0.7));
        take.extend_track(&mut t);
        assert_eq!(t.len(), 2);
        assert!((t.duration_s - 0.04).abs() < 1e-12);
        assert_eq!(t.weights[1], [0.7, 0.0, 0.0, 0.0, 0.0, 1.0 - 0.7]);
        assert_eq!(t.loudness_db, [-20.0, -21.0]);
        assert_eq!(t, take.track());
    }

    #[test]
    fn the_wav_reads_back_sample_for_sample() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("take.wav");
        let samples: Vec<f32> = (0..4410).map(|i| (i as f32 * 0.01).sin() * 0.7).collect();
        Take::write_wav(&path, &samples, 44_100).expect("written");
        let back = kuchipaku_analysis::audio::read_audio(&path).expect("read");
        assert_eq!(back.sample_rate, 44_100);
        assert_eq!(back.samples, samples);
        let leftovers: Vec<_> = std::fs::read_dir(dir.path())
            .expect("dir")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(leftovers, ["take.wav"], "no temporary file is left");
    }

    #[test]
    fn names_beside_and_fresh() {
        assert_eq!(
            wav_beside(Path::new("/x/take1.kuchipaku.json")),
            Path::new("/x/take1.wav")
        );
        assert_eq!(wav_beside(Path::new("a/b.json")), Path::new("a/b.wav"));
        let dir = tempfile::tempdir().expect("tempdir");
        let a = fresh_take_path(dir.path());
        std::fs::write(&a, b"x").expect("write");
        let b = fresh_take_path(dir.path());
        assert_ne!(a, b);
        assert!(b.starts_with(dir.path()));
    }
}
