//! The smoke test and fps harness (`kuchipaku viewer --exit-after SECONDS`), outside the app:
//! the window runs it after each frame the app draws. It loops the line, counts frames, and at
//! the end prints the frame rate, writes a screenshot when `KUCHIPAKU_VIEWER_SCREENSHOT` names a
//! file, and closes the window. During a live take the seconds are those of the take heard, not
//! of the clock since the first frame, so a screenshot shows the same moment of a `--live-input`
//! file however long the input took to open: the playhead is held at that moment of the take
//! and the screenshot is of the next frame.

use crate::ViewerApp;
use crate::take::Take;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// How long a screenshot may take before the window closes without it (s).
const SCREENSHOT_WAIT_S: f64 = 3.0;
/// How much longer than its seconds a live run waits for the take to reach them (s).
const LIVE_WAIT_S: f64 = 10.0;

/// One timing run.
pub(crate) struct Smoke {
    after: f64,
    start: Option<f64>,
    frames: u64,
    /// When the run ended, and whether the screenshot (if any) is written.
    finishing: Option<(f64, Arc<AtomicBool>)>,
}

impl Smoke {
    /// A run of `after` seconds of `app`, whose line starts playing in a loop.
    pub(crate) fn start(after: f64, app: &mut ViewerApp) -> Self {
        app.play_looped();
        Self {
            after,
            start: None,
            frames: 0,
            finishing: None,
        }
    }

    /// `viewer: N frames in S s = F fps`, from the first frame to `now` (or to the run's end).
    fn report(&self, now: f64) -> Option<String> {
        let start = self.start?;
        let end = self.finishing.as_ref().map_or(now, |(t, _)| *t);
        let secs = end - start;
        Some(format!(
            "viewer: {} frames in {secs:.1} s = {:.1} fps",
            self.frames,
            self.frames as f64 / secs.max(1e-9)
        ))
    }

    /// After each frame of `app`.
    pub(crate) fn after_frame(&mut self, app: &mut ViewerApp, ctx: &egui::Context) {
        // A timing run draws continuously, whether or not anything moves.
        ctx.request_repaint();
        let now = app.now();
        let start = *self.start.get_or_insert(now);
        if self.finishing.is_none() {
            self.frames += 1;
            let live = app.live.is_live();
            let due = if live {
                app.live.take().map_or(0.0, Take::duration) >= self.after
                    || now - start >= self.after + LIVE_WAIT_S
            } else {
                now - start >= self.after
            };
            if !due {
                return;
            }
            if live && app.live.hold_s.is_none() {
                // This frame may have shown a later frame of the take: the next one shows `after`.
                app.live.hold_s = Some(self.after);
                return;
            }
            println!("{}", self.report(now).unwrap_or_default());
            let (frames, error) = app.face_status();
            println!(
                "viewer: face rendered {frames} frames{}",
                error
                    .map(|e| format!(", last error: {e}"))
                    .unwrap_or_default()
            );
            let done = Arc::new(AtomicBool::new(true));
            if let Some(path) = std::env::var_os("KUCHIPAKU_VIEWER_SCREENSHOT").map(PathBuf::from) {
                done.store(false, Ordering::SeqCst);
                let flag = Arc::clone(&done);
                ctx.request_screenshot(move |img| {
                    save_screenshot(&img, &path);
                    flag.store(true, Ordering::SeqCst);
                });
            }
            self.finishing = Some((now, done));
        }
        if let Some((since, done)) = &self.finishing
            && (done.load(Ordering::SeqCst) || now - since > SCREENSHOT_WAIT_S)
        {
            app.close_without_asking(ctx);
        }
    }
}

fn save_screenshot(img: &egui::ColorImage, path: &std::path::Path) {
    let [w, h] = img.size;
    let rgba: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
    match image::RgbaImage::from_raw(w as u32, h as u32, rgba).map(|i| i.save(path)) {
        Some(Ok(())) => println!("viewer: screenshot {}", path.display()),
        Some(Err(e)) => eprintln!("viewer: screenshot {}: {e}", path.display()),
        None => eprintln!("viewer: screenshot has a bad size"),
    }
}
