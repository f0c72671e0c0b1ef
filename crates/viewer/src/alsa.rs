//! Sound out through ALSA, loaded at run time.
//!
//! `libasound.so.2` is opened with `dlopen` (the `libloading` crate) when the viewer starts, not
//! linked: the build needs no ALSA headers or `pkg-config`, and the same binary starts on a
//! machine without any audio library, where [`Player::open`] says why and the viewer plays on its
//! silent clock. No maintained crate does this today (cpal, and so rodio, always link
//! `alsa-sys`), and the viewer needs little: one interleaved 16-bit stream on the `default`
//! device (which is PipeWire, PulseAudio or dmix on a desktop), written by a thread of its own.
//!
//! The thread resamples the clip to [`OUT_RATE`] by linear interpolation, which is also how the
//! playback speed changes (pitch follows speed, as on a tape), and reports the position that is
//! being heard: the end of what it wrote minus what ALSA still holds (`snd_pcm_delay`).
//!
//! ALSA prints its own errors to stderr (`ALSA lib confmisc.c:… cannot find card '0'` on a machine
//! with no sound card); a thread-local error handler sends them to the log at debug level instead.

// FFI into libasound: every call goes through the function table below, whose signatures follow
// <alsa/pcm.h> and <alsa/error.h> of alsa-lib 1.2. The handle is used by one thread at a time.
#![allow(unsafe_code)]

use std::ffi::{CStr, CString, c_char, c_int, c_long, c_uint, c_ulong, c_void};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;

/// The sound library's file name (the runtime package's, not the `-dev` symlink).
pub const LIBRARY: &str = "libasound.so.2";
/// The device the viewer plays on.
pub const DEVICE: &str = "default";
/// Output sample rate; ALSA's plug layer converts when the hardware wants another.
pub const OUT_RATE: u32 = 48_000;
const CHANNELS: usize = 2;
/// Frames per write: 10 ms, so a seek or pause waits at most that long for the thread.
const CHUNK: usize = OUT_RATE as usize / 100;
/// Device buffer the viewer asks for (µs): short, so the face and the sound stay close.
const LATENCY_US: c_uint = 60_000;

const SND_PCM_STREAM_PLAYBACK: c_int = 0;
const SND_PCM_FORMAT_S16_LE: c_int = 2;
const SND_PCM_ACCESS_RW_INTERLEAVED: c_int = 3;

type Pcm = *mut c_void;
type LocalErrorHandler = unsafe extern "C" fn(
    file: *const c_char,
    line: c_int,
    func: *const c_char,
    err: c_int,
    fmt: *const c_char,
    args: *mut c_void,
);

/// The few functions of libasound the player calls.
struct Api {
    open: unsafe extern "C" fn(*mut Pcm, *const c_char, c_int, c_int) -> c_int,
    set_params: unsafe extern "C" fn(Pcm, c_int, c_int, c_uint, c_uint, c_int, c_uint) -> c_int,
    writei: unsafe extern "C" fn(Pcm, *const c_void, c_ulong) -> c_long,
    recover: unsafe extern "C" fn(Pcm, c_int, c_int) -> c_int,
    delay: unsafe extern "C" fn(Pcm, *mut c_long) -> c_int,
    drop: unsafe extern "C" fn(Pcm) -> c_int,
    prepare: unsafe extern "C" fn(Pcm) -> c_int,
    close: unsafe extern "C" fn(Pcm) -> c_int,
    strerror: unsafe extern "C" fn(c_int) -> *const c_char,
    /// Since alsa-lib 1.1.6; older libraries print their errors.
    set_local_error: Option<unsafe extern "C" fn(Option<LocalErrorHandler>) -> *mut c_void>,
    // Keeps the function pointers above valid; dropped last.
    _lib: libloading::Library,
}

/// A function pointer of type `F` at address `p`.
///
/// # Safety
/// `p` must be non-null and point to a function of type `F` (a function pointer type).
unsafe fn sym<F: Copy>(p: *const c_void) -> F {
    debug_assert_eq!(
        std::mem::size_of::<F>(),
        std::mem::size_of::<*const c_void>()
    );
    // SAFETY: by the caller's promise.
    unsafe { std::mem::transmute_copy(&p) }
}

impl Api {
    fn load(library: &str) -> Result<Self, String> {
        // SAFETY: loading libasound runs its initialisers, which only set up its own state.
        let lib = unsafe { libloading::Library::new(library) }
            .map_err(|e| format!("{library} could not be loaded ({e})"))?;
        let open = |name: &[u8]| -> Result<*const c_void, String> {
            // SAFETY: only the address is read here; `sym` gives it its declared type.
            unsafe { lib.get::<*const c_void>(name) }
                .map(|s| *s)
                .map_err(|e| {
                    let n = String::from_utf8_lossy(&name[..name.len() - 1]);
                    format!("{library} lacks {n} ({e})")
                })
        };
        // SAFETY (each `sym`): the function's type is the one declared in alsa-lib's headers.
        Ok(Self {
            open: unsafe { sym(open(b"snd_pcm_open\0")?) },
            set_params: unsafe { sym(open(b"snd_pcm_set_params\0")?) },
            writei: unsafe { sym(open(b"snd_pcm_writei\0")?) },
            recover: unsafe { sym(open(b"snd_pcm_recover\0")?) },
            delay: unsafe { sym(open(b"snd_pcm_delay\0")?) },
            drop: unsafe { sym(open(b"snd_pcm_drop\0")?) },
            prepare: unsafe { sym(open(b"snd_pcm_prepare\0")?) },
            close: unsafe { sym(open(b"snd_pcm_close\0")?) },
            strerror: unsafe { sym(open(b"snd_strerror\0")?) },
            set_local_error: open(b"snd_lib_error_set_local\0")
                .ok()
                .map(|p| unsafe { sym(p) }),
            _lib: lib,
        })
    }

    fn error(&self, code: c_int) -> String {
        // SAFETY: snd_strerror returns a static NUL-terminated string for any code.
        let p = unsafe { (self.strerror)(code) };
        if p.is_null() {
            return format!("error {code}");
        }
        // SAFETY: non-null, NUL-terminated, static.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }

    /// Sends ALSA's messages on this thread to the log instead of stderr.
    fn quiet_errors(&self) {
        if let Some(set) = self.set_local_error {
            // SAFETY: the handler matches snd_local_error_handler_t and lives forever.
            unsafe { set(Some(log_alsa_error)) };
        }
    }
}

unsafe extern "C" fn log_alsa_error(
    file: *const c_char,
    line: c_int,
    func: *const c_char,
    err: c_int,
    fmt: *const c_char,
    _args: *mut c_void,
) {
    let s = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: alsa-lib passes NUL-terminated strings (or null).
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    log::debug!(
        "ALSA {}:{line} ({}): {} (error {err})",
        s(file),
        s(func),
        s(fmt)
    );
}

/// The PCM handle, moved to the audio thread once opened.
struct Handle {
    api: Api,
    pcm: Pcm,
}

// SAFETY: the handle is used by one thread at a time (opened on the caller's, then moved to the
// audio thread, which alone uses and closes it); libasound allows that.
unsafe impl Send for Handle {}

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: pcm came from snd_pcm_open and is closed once.
        unsafe { (self.api.close)(self.pcm) };
    }
}

impl Handle {
    fn open(library: &str, device: &str) -> Result<Self, String> {
        let api = Api::load(library)?;
        api.quiet_errors();
        let name = CString::new(device).map_err(|_| format!("bad device name {device:?}"))?;
        let mut pcm: Pcm = std::ptr::null_mut();
        // SAFETY: valid out-pointer and C string.
        let rc = unsafe { (api.open)(&mut pcm, name.as_ptr(), SND_PCM_STREAM_PLAYBACK, 0) };
        if rc < 0 || pcm.is_null() {
            return Err(format!(
                "ALSA device \"{device}\" could not be opened ({})",
                api.error(rc)
            ));
        }
        let handle = Self { api, pcm };
        // SAFETY: open handle; constants from <alsa/pcm.h>.
        let rc = unsafe {
            (handle.api.set_params)(
                handle.pcm,
                SND_PCM_FORMAT_S16_LE,
                SND_PCM_ACCESS_RW_INTERLEAVED,
                CHANNELS as c_uint,
                OUT_RATE,
                1,
                LATENCY_US,
            )
        };
        if rc < 0 {
            return Err(format!(
                "ALSA device \"{device}\" refused 16-bit stereo at {OUT_RATE} Hz ({})",
                handle.api.error(rc)
            ));
        }
        Ok(handle)
    }

    /// Writes all of `frames` (interleaved), recovering from underruns.
    fn write(&self, mut frames: &[i16]) -> Result<(), String> {
        while !frames.is_empty() {
            let n = frames.len() / CHANNELS;
            // SAFETY: `frames` holds n interleaved frames of CHANNELS samples.
            let rc = unsafe { (self.api.writei)(self.pcm, frames.as_ptr().cast(), n as c_ulong) };
            if rc >= 0 {
                frames = &frames[(rc as usize).min(n) * CHANNELS..];
                continue;
            }
            // SAFETY: open handle.
            let r = unsafe { (self.api.recover)(self.pcm, rc as c_int, 1) };
            if r < 0 {
                return Err(format!("ALSA write failed ({})", self.api.error(r)));
            }
        }
        Ok(())
    }

    /// Frames written but not heard yet.
    fn delay(&self) -> usize {
        let mut d: c_long = 0;
        // SAFETY: open handle, valid out-pointer.
        let rc = unsafe { (self.api.delay)(self.pcm, &mut d) };
        if rc < 0 { 0 } else { d.max(0) as usize }
    }

    /// Stops at once, dropping what is buffered, ready to start again.
    fn flush(&self) {
        // SAFETY: open handle.
        unsafe {
            (self.api.drop)(self.pcm);
            (self.api.prepare)(self.pcm);
        }
    }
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
    pub fn open_default() -> Result<Self, String> {
        Self::open(LIBRARY, DEVICE)
    }

    /// Opens `device` (an ALSA PCM name) of the ALSA library `library`.
    pub fn open(library: &str, device: &str) -> Result<Self, String> {
        let handle = Handle::open(library, device)?;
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
            .map_err(|e| format!("no audio thread ({e})"))?;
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
            shared.lock().failed = Some(e);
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
            .expect("no such library");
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
            Err(e) if e.starts_with(LIBRARY) => {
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
