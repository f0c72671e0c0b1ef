//! Playback: audio out through ALSA (loaded at run time, see [`kuchipaku_audio`]), and the clock the
//! face follows.
//!
//! The playhead is the audio's own position when a sound device plays it, so the face stays in
//! sync with what is heard. Without the sound library or a device (CI, servers, a busy card)
//! playback runs on a silent wall clock and [`Playback::output_note`] says why for the status
//! bar. The clock reads
//! time through [`TimeSource`], so tests drive it with [`MockTime`] and need no sound card (as
//! kira's mock backend does).

use kuchipaku_audio as alsa;
use std::cell::Cell;
use std::rc::Rc;
use std::sync::Arc;
use std::time::Instant;

/// Monotonic seconds.
pub trait TimeSource {
    fn now(&self) -> f64;
}

/// The system's monotonic clock.
#[derive(Debug)]
pub struct SystemTime(Instant);

impl Default for SystemTime {
    fn default() -> Self {
        Self(Instant::now())
    }
}

impl TimeSource for SystemTime {
    fn now(&self) -> f64 {
        self.0.elapsed().as_secs_f64()
    }
}

/// A clock that moves only when told to; clones share the same time.
#[derive(Debug, Clone, Default)]
pub struct MockTime(Rc<Cell<f64>>);

impl MockTime {
    pub fn advance(&self, seconds: f64) {
        self.0.set(self.0.get() + seconds);
    }
}

impl TimeSource for MockTime {
    fn now(&self) -> f64 {
        self.0.get()
    }
}

/// Where the sound goes.
enum Output {
    Device {
        player: alsa::Player,
        /// The audio position last read and the clock time it changed, to smooth the
        /// device position (which advances in buffer-sized steps).
        last_pos: f64,
        last_change: f64,
    },
    Silent {
        reason: String,
    },
}

/// Transport state: play/pause, position, loop range, speed.
pub struct Playback {
    time: Box<dyn TimeSource>,
    output: Output,
    audio: Option<(Arc<Vec<f32>>, u32)>,
    duration: f64,
    playing: bool,
    /// The silent clock: position `anchor_pos` at clock time `anchor_time`.
    anchor_pos: f64,
    anchor_time: f64,
    speed: f64,
    loop_range: Option<(f64, f64)>,
    /// Why the sound device is not used, until the status bar has said it once.
    announce: Option<String>,
}

impl Playback {
    /// Opens the default sound device; falls back to a silent clock (never fails). Why there is
    /// no sound is logged once, as a warning, and kept for [`Playback::output_note`].
    pub fn with_default_device() -> Self {
        Self::with_device(alsa::LIBRARY, alsa::DEVICE)
    }

    /// Opens `device` of the ALSA library `library` (see [`Playback::with_default_device`]).
    pub fn with_device(library: &str, device: &str) -> Self {
        let output = match alsa::Player::open(library, device) {
            Ok(player) => Output::Device {
                player,
                last_pos: 0.0,
                last_change: 0.0,
            },
            Err(e) => {
                let reason = format!("no sound: {e}; playing on a silent clock");
                log::warn!("{reason}");
                Output::Silent { reason }
            }
        };
        let mut p = Self::new(Box::new(SystemTime::default()), output);
        p.announce = p.output_note().map(str::to_owned);
        p
    }

    /// A silent clock on `time` (tests, `--no-audio`).
    pub fn silent(time: Box<dyn TimeSource>, reason: impl Into<String>) -> Self {
        Self::new(
            time,
            Output::Silent {
                reason: reason.into(),
            },
        )
    }

    fn new(time: Box<dyn TimeSource>, output: Output) -> Self {
        Self {
            time,
            output,
            audio: None,
            duration: 0.0,
            playing: false,
            anchor_pos: 0.0,
            anchor_time: 0.0,
            speed: 1.0,
            loop_range: None,
            announce: None,
        }
    }

    /// A note for the status bar when there is no sound.
    pub fn output_note(&self) -> Option<&str> {
        match &self.output {
            Output::Silent { reason } => Some(reason),
            Output::Device { .. } => None,
        }
    }

    /// Why there is no sound, the first time it is asked after the device could not be opened
    /// or failed (the status bar says it once; [`Playback::output_note`] keeps saying it).
    pub fn take_announcement(&mut self) -> Option<String> {
        self.announce.take()
    }

    /// Sets what plays: mono samples at `rate` Hz. Stops and rewinds.
    pub fn set_audio(&mut self, samples: Arc<Vec<f32>>, rate: u32) {
        self.pause();
        self.duration = if rate > 0 {
            samples.len() as f64 / f64::from(rate)
        } else {
            0.0
        };
        self.audio = (rate > 0).then_some((samples, rate));
        self.reload_device(0.0);
        self.seek(0.0);
    }

    /// Sets a duration with no audio (a project whose audio is missing still scrubs).
    pub fn set_duration(&mut self, seconds: f64) {
        if self.audio.is_none() {
            self.duration = seconds.max(0.0);
        }
    }

    pub fn duration(&self) -> f64 {
        self.duration
    }

    pub fn is_playing(&self) -> bool {
        self.playing
    }

    pub fn speed(&self) -> f64 {
        self.speed
    }

    pub fn set_speed(&mut self, speed: f64) {
        let speed = if speed.is_finite() {
            speed.clamp(0.1, 4.0)
        } else {
            1.0
        };
        let pos = self.position();
        self.speed = speed;
        self.anchor(pos);
        if let Output::Device { player, .. } = &self.output {
            player.set_speed(speed);
        }
    }

    pub fn loop_range(&self) -> Option<(f64, f64)> {
        self.loop_range
    }

    /// Loops between two times while playing (`None` plays to the end and stops).
    pub fn set_loop(&mut self, range: Option<(f64, f64)>) {
        self.loop_range = range.filter(|(a, b)| a.is_finite() && b.is_finite() && b - a > 1e-3);
    }

    pub fn play(&mut self) {
        if self.playing {
            return;
        }
        let mut pos = self.position();
        if pos >= self.duration - 1e-6 {
            pos = self.loop_range.map_or(0.0, |(a, _)| a);
        }
        self.playing = true;
        self.seek(pos);
        if let Output::Device { player, .. } = &self.output {
            player.play();
        }
    }

    pub fn pause(&mut self) {
        let pos = self.position();
        self.playing = false;
        if let Output::Device { player, .. } = &self.output {
            player.pause();
        }
        self.anchor(pos);
    }

    pub fn toggle(&mut self) {
        if self.playing {
            self.pause();
        } else {
            self.play();
        }
    }

    /// Moves the playhead (scrubbing).
    pub fn seek(&mut self, t: f64) {
        let t = if t.is_finite() {
            t.clamp(0.0, self.duration)
        } else {
            0.0
        };
        self.anchor(t);
        let now = self.time.now();
        if let Output::Device {
            player,
            last_pos,
            last_change,
            ..
        } = &mut self.output
        {
            player.seek(t);
            *last_pos = t;
            *last_change = now;
        }
    }

    /// The playhead in seconds. While playing this follows the audio device (or the silent
    /// clock), wraps around the loop range and stops at the end.
    pub fn position(&mut self) -> f64 {
        let now = self.time.now();
        if !self.playing {
            return self.anchor_pos;
        }
        let clock = self.anchor_pos + (now - self.anchor_time) * self.speed;
        if let Output::Device { player, .. } = &self.output
            && let Some(e) = player.failure()
        {
            // The device went away mid-play: go on silently from here (the reason was logged).
            let reason = format!("no sound: {e}; playing on a silent clock");
            self.announce = Some(reason.clone());
            self.output = Output::Silent { reason };
            self.anchor_pos = clock.clamp(0.0, self.duration);
            self.anchor_time = now;
            return self.anchor_pos;
        }
        let mut pos = match &mut self.output {
            Output::Silent { .. } => clock,
            Output::Device {
                player,
                last_pos,
                last_change,
                ..
            } => {
                let dev = player.position();
                if (dev - *last_pos).abs() > 1e-9 {
                    *last_pos = dev;
                    *last_change = now;
                }
                // Between the device's position updates, move on at the playback speed, but never
                // more than one buffer ahead of what was heard.
                *last_pos + ((now - *last_change) * self.speed).min(0.1)
            }
        };
        if let Some((a, b)) = self.loop_range
            && pos >= b
        {
            let len = b - a;
            pos = a + (pos - a) % len;
            self.seek(pos);
            if let Output::Device { player, .. } = &self.output {
                player.play();
            }
            return pos;
        }
        if pos >= self.duration {
            self.playing = false;
            if let Output::Device { player, .. } = &self.output {
                player.pause();
            }
            self.anchor(self.duration);
            return self.duration;
        }
        pos.max(0.0)
    }

    fn anchor(&mut self, pos: f64) {
        self.anchor_pos = pos;
        self.anchor_time = self.time.now();
    }

    fn reload_device(&mut self, _at: f64) {
        let Output::Device { player, .. } = &self.output else {
            return;
        };
        match &self.audio {
            Some((samples, rate)) => player.set_audio(Arc::clone(samples), *rate),
            None => player.set_audio(Arc::new(Vec::new()), 1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn silent() -> (Playback, MockTime) {
        let t = MockTime::default();
        let mut p = Playback::silent(Box::new(t.clone()), "test");
        p.set_audio(Arc::new(vec![0.0; 16_000 * 2]), 16_000);
        (p, t)
    }

    #[test]
    fn clock_follows_time_and_speed() {
        let (mut p, t) = silent();
        assert_eq!(p.duration(), 2.0);
        t.advance(0.5);
        assert_eq!(p.position(), 0.0, "paused clock does not move");
        p.play();
        t.advance(0.25);
        assert!((p.position() - 0.25).abs() < 1e-9);
        p.set_speed(0.5);
        t.advance(0.5);
        assert!((p.position() - 0.5).abs() < 1e-9);
        p.pause();
        t.advance(1.0);
        assert!((p.position() - 0.5).abs() < 1e-9);
        assert_eq!(p.output_note(), Some("test"));
        assert_eq!(
            p.take_announcement(),
            None,
            "a chosen silent clock is not announced"
        );
    }

    #[test]
    fn a_missing_sound_library_runs_the_silent_clock_and_says_why_once() {
        let mut p = Playback::with_device("libasound-kuchipaku-missing.so.2", "default");
        let note = p.output_note().expect("silent").to_owned();
        assert!(
            note.starts_with("no sound: libasound-kuchipaku-missing.so.2 could not be loaded"),
            "{note}"
        );
        assert_eq!(p.take_announcement().as_deref(), Some(note.as_str()));
        assert_eq!(p.take_announcement(), None, "said once");
        p.set_audio(Arc::new(vec![0.0; 1600]), 16_000);
        p.play();
        assert!(p.is_playing());
        assert_eq!(
            p.output_note(),
            Some(note.as_str()),
            "the status bar's hint stays"
        );
    }

    #[test]
    fn stops_at_end_and_restarts_from_zero() {
        let (mut p, t) = silent();
        p.seek(1.9);
        p.play();
        t.advance(0.5);
        assert_eq!(p.position(), 2.0);
        assert!(!p.is_playing());
        p.play();
        assert_eq!(p.position(), 0.0);
    }

    #[test]
    fn loops_inside_the_range() {
        let (mut p, t) = silent();
        p.set_loop(Some((0.5, 1.0)));
        p.seek(0.9);
        p.play();
        t.advance(0.3);
        let pos = p.position();
        assert!((pos - 0.7).abs() < 1e-9, "{pos}");
        assert!(p.is_playing());
        p.set_loop(Some((1.0, 1.0)));
        assert_eq!(p.loop_range(), None, "empty ranges are refused");
    }

    #[test]
    fn seek_clamps_and_ignores_nan() {
        let (mut p, _) = silent();
        p.seek(-3.0);
        assert_eq!(p.position(), 0.0);
        p.seek(99.0);
        assert_eq!(p.position(), 2.0);
        p.seek(f64::NAN);
        assert_eq!(p.position(), 0.0);
    }
}
