//! The few functions of libasound kuchipaku calls, loaded with `dlopen` (the `libloading`
//! crate), and an open PCM handle.
//!
//! ALSA prints its own errors to stderr (`ALSA lib confmisc.c:… cannot find card '0'` on a machine
//! with no sound card); a thread-local error handler sends them to the log at debug level instead.

// FFI into libasound: every call goes through the function table below, whose signatures follow
// <alsa/pcm.h> and <alsa/error.h> of alsa-lib 1.2. A handle is used by one thread at a time.
#![allow(unsafe_code)]

use crate::{Error, Result};
use std::ffi::{CStr, CString, c_char, c_int, c_long, c_uint, c_ulong, c_void};

pub(crate) const SND_PCM_STREAM_PLAYBACK: c_int = 0;
pub(crate) const SND_PCM_STREAM_CAPTURE: c_int = 1;
pub(crate) const SND_PCM_FORMAT_S16_LE: c_int = 2;
pub(crate) const SND_PCM_ACCESS_RW_INTERLEAVED: c_int = 3;
/// `-EPIPE` from a read or write: an overrun or underrun.
const EPIPE: c_long = 32;

type Pcm = *mut c_void;
type LocalErrorHandler = unsafe extern "C" fn(
    file: *const c_char,
    line: c_int,
    func: *const c_char,
    err: c_int,
    fmt: *const c_char,
    args: *mut c_void,
);

/// The functions of libasound used for playback and capture.
pub(crate) struct Api {
    open: unsafe extern "C" fn(*mut Pcm, *const c_char, c_int, c_int) -> c_int,
    set_params: unsafe extern "C" fn(Pcm, c_int, c_int, c_uint, c_uint, c_int, c_uint) -> c_int,
    get_params: unsafe extern "C" fn(Pcm, *mut c_ulong, *mut c_ulong) -> c_int,
    writei: unsafe extern "C" fn(Pcm, *const c_void, c_ulong) -> c_long,
    readi: unsafe extern "C" fn(Pcm, *mut c_void, c_ulong) -> c_long,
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
    fn load(library: &str) -> Result<Self> {
        // SAFETY: loading libasound runs its initialisers, which only set up its own state.
        let lib = unsafe { libloading::Library::new(library) }.map_err(|source| Error::Load {
            library: library.to_owned(),
            source,
        })?;
        let open = |name: &[u8]| -> Result<*const c_void> {
            // SAFETY: only the address is read here; `sym` gives it its declared type.
            unsafe { lib.get::<*const c_void>(name) }
                .map(|s| *s)
                .map_err(|source| Error::Symbol {
                    library: library.to_owned(),
                    symbol: String::from_utf8_lossy(&name[..name.len() - 1]).into_owned(),
                    source,
                })
        };
        // SAFETY (each `sym`): the function's type is the one declared in alsa-lib's headers.
        Ok(Self {
            open: unsafe { sym(open(b"snd_pcm_open\0")?) },
            set_params: unsafe { sym(open(b"snd_pcm_set_params\0")?) },
            get_params: unsafe { sym(open(b"snd_pcm_get_params\0")?) },
            writei: unsafe { sym(open(b"snd_pcm_writei\0")?) },
            readi: unsafe { sym(open(b"snd_pcm_readi\0")?) },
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
    pub(crate) fn quiet_errors(&self) {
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

/// An open PCM, interleaved 16-bit; closed on drop.
pub(crate) struct Handle {
    pub(crate) api: Api,
    pcm: Pcm,
    pub(crate) device: String,
    pub(crate) channels: usize,
}

// SAFETY: the handle is used by one thread at a time (opened on the caller's, then moved to the
// thread that alone uses and closes it); libasound allows that.
unsafe impl Send for Handle {}

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: pcm came from snd_pcm_open and is closed once.
        unsafe { (self.api.close)(self.pcm) };
    }
}

impl Handle {
    /// Opens `device` of `library` for `stream` (playback or capture).
    pub(crate) fn open(library: &str, device: &str, stream: c_int) -> Result<Self> {
        let api = Api::load(library)?;
        api.quiet_errors();
        let name = CString::new(device).map_err(|_| Error::DeviceName(device.to_owned()))?;
        let mut pcm: Pcm = std::ptr::null_mut();
        // SAFETY: valid out-pointer and C string.
        let rc = unsafe { (api.open)(&mut pcm, name.as_ptr(), stream, 0) };
        if rc < 0 || pcm.is_null() {
            return Err(Error::Open {
                device: device.to_owned(),
                direction: if stream == SND_PCM_STREAM_CAPTURE {
                    "capture"
                } else {
                    "playback"
                },
                message: api.error(rc),
            });
        }
        Ok(Self {
            api,
            pcm,
            device: device.to_owned(),
            channels: 1,
        })
    }

    /// Asks for 16-bit interleaved `channels` × `rate` with about `latency_us` of device buffer
    /// (ALSA's plug layer converts when the hardware wants another format).
    pub(crate) fn set_params(&mut self, channels: usize, rate: u32, latency_us: u32) -> Result<()> {
        // SAFETY: open handle; constants from <alsa/pcm.h>.
        let rc = unsafe {
            (self.api.set_params)(
                self.pcm,
                SND_PCM_FORMAT_S16_LE,
                SND_PCM_ACCESS_RW_INTERLEAVED,
                channels as c_uint,
                rate,
                1,
                latency_us,
            )
        };
        if rc < 0 {
            return Err(Error::Refused {
                device: self.device.clone(),
                what: format!(
                    "16-bit {} at {rate} Hz",
                    match channels {
                        1 => "mono".to_owned(),
                        2 => "stereo".to_owned(),
                        n => format!("{n} channels"),
                    }
                ),
                message: self.api.error(rc),
            });
        }
        self.channels = channels;
        Ok(())
    }

    /// The device's buffer and period sizes (frames).
    pub(crate) fn buffer_and_period(&self) -> Option<(usize, usize)> {
        let (mut buffer, mut period): (c_ulong, c_ulong) = (0, 0);
        // SAFETY: open handle with parameters set, valid out-pointers.
        let rc = unsafe { (self.api.get_params)(self.pcm, &mut buffer, &mut period) };
        (rc >= 0).then_some((buffer as usize, period as usize))
    }

    /// Writes all of `frames` (interleaved), recovering from underruns.
    pub(crate) fn write(&self, mut frames: &[i16]) -> Result<()> {
        while !frames.is_empty() {
            let n = frames.len() / self.channels;
            // SAFETY: `frames` holds n interleaved frames of `channels` samples.
            let rc = unsafe { (self.api.writei)(self.pcm, frames.as_ptr().cast(), n as c_ulong) };
            if rc >= 0 {
                frames = &frames[(rc as usize).min(n) * self.channels..];
                continue;
            }
            self.recover(rc, "write")?;
        }
        Ok(())
    }

    /// Fills all of `frames` (interleaved) from the device, recovering from overruns (the
    /// samples lost in an overrun are lost: the stream goes on from the present).
    pub(crate) fn read(&self, frames: &mut [i16]) -> Result<()> {
        let mut done = 0;
        while done < frames.len() {
            let rest = &mut frames[done..];
            let n = rest.len() / self.channels;
            // SAFETY: `rest` has room for n interleaved frames of `channels` samples.
            let rc = unsafe { (self.api.readi)(self.pcm, rest.as_mut_ptr().cast(), n as c_ulong) };
            if rc > 0 {
                done += (rc as usize).min(n) * self.channels;
                continue;
            }
            if rc == 0 {
                // A blocking read returns at least one frame unless the stream ended (a file
                // source behind ALSA's `file` plugin, or a device that went away).
                return Err(Error::Stopped {
                    device: self.device.clone(),
                    operation: "read",
                    message: "the stream ended".into(),
                });
            }
            if rc == -EPIPE {
                log::warn!(
                    "ALSA device \"{}\": input overrun (the reader was late), samples lost",
                    self.device
                );
            }
            self.recover(rc, "read")?;
        }
        Ok(())
    }

    fn recover(&self, rc: c_long, operation: &'static str) -> Result<()> {
        // SAFETY: open handle.
        let r = unsafe { (self.api.recover)(self.pcm, rc as c_int, 1) };
        if r < 0 {
            return Err(Error::Stopped {
                device: self.device.clone(),
                operation,
                message: self.api.error(r),
            });
        }
        Ok(())
    }

    /// Frames written but not heard yet.
    pub(crate) fn delay(&self) -> usize {
        let mut d: c_long = 0;
        // SAFETY: open handle, valid out-pointer.
        let rc = unsafe { (self.api.delay)(self.pcm, &mut d) };
        if rc < 0 { 0 } else { d.max(0) as usize }
    }

    /// Stops at once, dropping what is buffered, ready to start again.
    pub(crate) fn flush(&self) {
        // SAFETY: open handle.
        unsafe {
            (self.api.drop)(self.pcm);
            (self.api.prepare)(self.pcm);
        }
    }
}
