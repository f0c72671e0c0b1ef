//! The smoke test and fps harness (`kuchipaku viewer --exit-after`): quit after a time, print the
//! frame rate, write a screenshot.

use super::*;

impl ViewerApp {
    /// The frames-per-second line `--exit-after` prints.
    pub fn fps_report(&self) -> Option<String> {
        let e = self.exit.as_ref()?;
        let start = e.start?;
        let end = e
            .finishing
            .as_ref()
            .map_or_else(|| self.clock.now(), |(t, _)| *t);
        let secs = end - start;
        Some(format!(
            "viewer: {} frames in {secs:.1} s = {:.1} fps",
            e.frames,
            e.frames as f64 / secs.max(1e-9)
        ))
    }

    /// `--exit-after`: count frames, and at the end print the fps, optionally save a screenshot
    /// (`KUCHIPAKU_VIEWER_SCREENSHOT=file.png`, for the smoke test), and close.
    pub(super) fn exit_timer(&mut self, ctx: &egui::Context) {
        let Some(e) = &mut self.exit else { return };
        // A timing run draws continuously, whether or not anything moves.
        ctx.request_repaint();
        let now = self.clock.now();
        let start = *e.start.get_or_insert(now);
        if e.finishing.is_none() {
            e.frames += 1;
        }
        if now - start < e.after {
            return;
        }
        if e.finishing.is_none() {
            let line = self.fps_report().unwrap_or_default();
            println!("{line}");
            let drawn = self
                .face_view
                .status
                .lock()
                .map(|s| (s.frames, s.error.clone()))
                .unwrap_or((0, None));
            println!(
                "viewer: face rendered {} frames{}",
                drawn.0,
                drawn
                    .1
                    .map(|e| format!(", last error: {e}"))
                    .unwrap_or_default()
            );
            let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
            if let Some(path) = std::env::var_os("KUCHIPAKU_VIEWER_SCREENSHOT").map(PathBuf::from) {
                done.store(false, std::sync::atomic::Ordering::SeqCst);
                let flag = std::sync::Arc::clone(&done);
                ctx.request_screenshot(move |img| {
                    let [w, h] = img.size;
                    let rgba: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
                    match image::RgbaImage::from_raw(w as u32, h as u32, rgba)
                        .map(|i| i.save(&path))
                    {
                        Some(Ok(())) => println!("viewer: screenshot {}", path.display()),
                        Some(Err(e)) => eprintln!("viewer: screenshot {}: {e}", path.display()),
                        None => eprintln!("viewer: screenshot has a bad size"),
                    }
                    flag.store(true, std::sync::atomic::Ordering::SeqCst);
                });
            }
            let Some(e) = &mut self.exit else { return };
            e.finishing = Some((now, done));
        }
        let Some(e) = &mut self.exit else { return };
        if let Some((since, done)) = &e.finishing
            && (done.load(std::sync::atomic::Ordering::SeqCst) || now - since > 3.0)
        {
            self.close_confirmed = true;
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        ctx.request_repaint();
    }

    pub(super) fn measure_fps(&mut self) {
        let now = self.clock.now();
        let (t0, n, _) = self.fps;
        if now - t0 >= 1.0 {
            self.fps = (now, 0, n as f64 / (now - t0));
        } else {
            self.fps.1 += 1;
        }
    }
}
