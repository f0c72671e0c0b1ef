//! Sound out: one interleaved 16-bit stream on an ALSA device, written by a thread of its own.
//!
//! The thread resamples the clip to [`OUT_RATE`] by linear interpolation, which is also how the
//! playback speed changes (pitch follows speed, as on a tape), and reports the position that is
//! being heard: the end of what it wrote minus what ALSA still holds (`snd_pcm_delay`).

use crate::api::{Handle, SND_PCM_STREAM_PLAYBACK};
use crate::{DEVICE, LIBRARY, Result};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;

/// Output sample rate; ALSA's plug layer converts when the hardware wants another.
pub const OUT_RATE: u32 = 48_000;
const CHANNELS: usize = 2;
/// Frames per write: 10 ms, so a seek or pause waits at most that long for the thread.
const CHUNK: usize = OUT_RATE as usize / 100;
/// Device buffer the viewer asks for (µs): short, so the face and the sound stay close.
const LATENCY_US: u32 = 60_000;

fn open_handle(library: &str, device: &str) -> Result<Handle> {
    let mut handle = Handle::open(library, device, SND_PCM_STREAM_PLAYBACK)?;
    handle.set_params(CHANNELS, OUT_RATE, LATENCY_US)?;
    Ok(handle)
}

/// What the caller and the audio thread share.
#[derive(Default)]
struct State {
    samples: Arc<Vec<f32>>,
    rate: u32,
    playing: bool,
    speed: f64,
    /// Clip time (s) of the next sample to write.
    cursor: f64,
    /// Clip time (s) being heard.
    heard: f64,
    /// Set by seek and pause: the thread drops the device's buffer.
    flush: bool,
    /// Bumped by every seek and pause, so a write that began before one does not move `heard`.
    generation: u64,
    quit: bool,
    failed: Option<String>,
}

struct Shared {
    state: Mutex<State>,
    wake: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// A stream on an ALSA device, fed by its own thread.
pub struct Player {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

impl Player {
    /// Opens the default device of the system's libasound.
    pub fn open_default() -> Result<Self> {
        Self::open(LIBRARY, DEVICE)
    }

    /// Opens `device` (an ALSA PCM name) of the ALSA library `library`.
    pub fn open(library: &str, device: &str) -> Result<Self> {
        let handle = open_handle(library, device)?;
        let shared = Arc::new(Shared {
            state: Mutex::new(State {
                speed: 1.0,
                ..State::default()
            }),
            wake: Condvar::new(),
        });
        let s = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name("kuchipaku audio".into())
            .spawn(move || run(handle, &s))
            .map_err(crate::Error::Thread)?;
        Ok(Self {
            shared,
            thread: Some(thread),
        })
    }

    /// Sets what plays (mono at `rate` Hz), paused at 0.
    pub fn set_audio(&self, samples: Arc<Vec<f32>>, rate: u32) {
        let mut s = self.shared.lock();
        s.samples = samples;
        s.rate = rate;
        s.playing = false;
        s.cursor = 0.0;
        s.heard = 0.0;
        s.flush = true;
        s.generation += 1;
        self.shared.wake.notify_all();
    }

    pub fn play(&self) {
        self.shared.lock().playing = true;
        self.shared.wake.notify_all();
    }

    pub fn pause(&self) {
        let mut s = self.shared.lock();
        s.playing = false;
        s.cursor = s.heard;
        s.flush = true;
        s.generation += 1;
        self.shared.wake.notify_all();
    }

    /// Moves to `t` seconds of the clip; what was buffered is dropped.
    pub fn seek(&self, t: f64) {
        let mut s = self.shared.lock();
        s.cursor = t.max(0.0);
        s.heard = s.cursor;
        s.flush = true;
        s.generation += 1;
        self.shared.wake.notify_all();
    }

    pub fn set_speed(&self, speed: f64) {
        self.shared.lock().speed = speed;
    }

    /// Clip time being heard (s). Advances in steps of one write.
    pub fn position(&self) -> f64 {
        self.shared.lock().heard
    }

    /// Why the stream stopped, once it has failed.
    pub fn failure(&self) -> Option<String> {
        self.shared.lock().failed.clone()
    }
}

impl Drop for Player {
    fn drop(&mut self) {
        self.shared.lock().quit = true;
        self.shared.wake.notify_all();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The audio thread: waits while paused, else resamples the next chunk and writes it.
fn run(handle: Handle, shared: &Shared) {
    handle.api.quiet_errors();
    let mut buf = vec![0i16; CHUNK * CHANNELS];
    loop {
        let (generation, end, speed) = {
            let mut s = shared.lock();
            loop {
                if s.quit {
                    return;
                }
                if s.flush {
                    s.flush = false;
                    handle.flush();
                }
                if s.playing && s.failed.is_none() {
                    break;
                }
                s = shared.wake.wait(s).unwrap_or_else(|p| p.into_inner());
            }
            let step = s.speed / f64::from(OUT_RATE);
            let rate = f64::from(s.rate);
            let mut t = s.cursor;
            for frame in buf.chunks_exact_mut(CHANNELS) {
                let v = sample_at(&s.samples, t * rate);
                let q = (v.clamp(-1.0, 1.0) * 32767.0).round() as i16;
                frame.fill(q);
                t += step;
            }
            s.cursor = t;
            (s.generation, t, s.speed)
        };
        if let Err(e) = handle.write(&buf) {
            log::warn!("{e}: playing on a silent clock");
            shared.lock().failed = Some(e.to_string());
            continue;
        }
        let held = handle.delay() as f64 * speed / f64::from(OUT_RATE);
        let mut s = shared.lock();
        if s.generation == generation {
            s.heard = (end - held).max(0.0);
        }
    }
}

/// The clip at fractional sample index `x` (linear interpolation; 0 outside).
fn sample_at(samples: &[f32], x: f64) -> f32 {
    if x.is_nan() || x < 0.0 {
        return 0.0;
    }
    let i = x.floor() as usize;
    let f = (x - x.floor()) as f32;
    let a = samples.get(i).copied().unwrap_or(0.0);
    let b = samples.get(i + 1).copied().unwrap_or(0.0);
    let v = a + (b - a) * f;
    if v.is_finite() { v } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_is_silent_outside() {
        let s = [0.0, 1.0, -1.0];
        assert_eq!(sample_at(&s, 0.5), 0.5);
        assert_eq!(sample_at(&s, 1.5), 0.0);
        assert_eq!(sample_at(&s, -1.0), 0.0);
        assert_eq!(sample_at(&s, 7.0), 0.0);
        assert_eq!(sample_at(&s, f64::NAN), 0.0);
    }

    #[test]
    fn a_missing_library_is_an_error_naming_it() {
        let e = Player::open("libasound-kuchipaku-missing.so.2", DEVICE)
            .err()
            .expect("no such library")
            .to_string();
        assert!(
            e.starts_with("libasound-kuchipaku-missing.so.2 could not be loaded"),
            "{e}"
        );
    }

    /// Plays a tone through ALSA's `file` device (a file behind the `null` sink: no sound card
    /// needed) and reads back what reached the device.
    #[test]
    fn the_clip_reaches_the_device_sample_for_sample() {
        let dir = tempfile::tempdir().expect("temp dir");
        let out = dir.path().join("out.raw");
        let device = format!("file:FILE={},FORMAT=raw", out.display());
        let player = match Player::open(LIBRARY, &device) {
            Err(e @ crate::Error::Load { .. }) => {
                let why = format!("skipped: {e} (install libasound2 to run this test)");
                assert!(
                    std::env::var("CI").as_deref() != Ok("true"),
                    "{why}, and CI must run it"
                );
                eprintln!("{why}");
                return;
            }
            r => r.expect("ALSA's file device opens"),
        };
        let n = OUT_RATE as usize * 3 / 10;
        let clip: Vec<f32> = (0..n)
            .map(|i| 0.5 * (i as f32 * 440.0 * std::f32::consts::TAU / OUT_RATE as f32).sin())
            .collect();
        player.set_audio(Arc::new(clip.clone()), OUT_RATE);
        player.play();
        let start = std::time::Instant::now();
        while player.position() < 0.3 && start.elapsed().as_secs_f64() < 5.0 {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert!(
            player.position() >= 0.3,
            "heard only {} s",
            player.position()
        );
        assert_eq!(player.failure(), None);
        drop(player);
        let bytes = std::fs::read(&out).expect("the file device wrote");
        let got: Vec<i16> = bytes
            .chunks_exact(2)
            .map(|b| i16::from_le_bytes([b[0], b[1]]))
            .collect();
        assert!(got.len() >= n * CHANNELS, "{} samples written", got.len());
        for (i, (frame, x)) in got.chunks_exact(CHANNELS).zip(&clip).enumerate() {
            let want = (x * 32767.0).round() as i16;
            assert!(
                frame.iter().all(|&v| (v - want).abs() <= 1),
                "frame {i}: {frame:?}, want {want}"
            );
        }
    }
}
