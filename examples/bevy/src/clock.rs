//! The audio clock the face follows: the position of the sound being heard.

use bevy::prelude::*;
use kuchipaku_audio::Player;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Where the line's time comes from. Lip sync follows this, never Bevy's frame time, so the
/// mouth stays on the voice when frames are dropped or the sound device lags.
#[derive(Resource)]
pub enum AudioClock {
    /// The line playing on the sound device (kuchipaku-audio: libasound loaded at run time);
    /// the time is the position being heard.
    Sound(Player),
    /// No sound library or device: wall time since the line started (`None` until it does).
    Silent(Option<Instant>),
    /// Headless: 1/60 s a frame, so a run prints the same weights every time.
    Stepped(u32),
}

/// The frame rate of [`AudioClock::Stepped`].
pub const STEPPED_FPS: f64 = 60.0;

impl AudioClock {
    /// The line (mono samples at `rate` Hz) on the default sound device, paused at 0; a silent
    /// clock when there is no libasound or no device.
    pub fn open(samples: Arc<Vec<f32>>, rate: u32) -> Self {
        match Player::open_default() {
            Ok(player) => {
                player.set_audio(samples, rate);
                Self::Sound(player)
            }
            Err(e) => {
                warn!("no sound: {e}; playing on a silent clock");
                Self::Silent(None)
            }
        }
    }

    /// Starts the line from 0.
    pub fn restart(&mut self) {
        match self {
            Self::Sound(player) => {
                player.seek(0.0);
                player.play();
            }
            Self::Silent(start) => *start = Some(Instant::now()),
            Self::Stepped(frame) => *frame = 0,
        }
    }

    /// Seconds into the line. A sound device that fails mid-line hands over to a silent clock
    /// at the same position.
    pub fn now(&mut self) -> f64 {
        if let Self::Sound(player) = self
            && let Some(why) = player.failure()
        {
            let at = player.position();
            warn!("sound stopped: {why}; going on silently");
            *self = Self::Silent(Instant::now().checked_sub(Duration::from_secs_f64(at)));
        }
        match self {
            Self::Sound(player) => player.position(),
            Self::Silent(start) => start.map_or(0.0, |s| s.elapsed().as_secs_f64()),
            Self::Stepped(frame) => f64::from(*frame) / STEPPED_FPS,
        }
    }

    /// Called once a frame, after the weights are written.
    pub fn tick(&mut self) {
        if let Self::Stepped(frame) = self {
            *frame += 1;
        }
    }
}
