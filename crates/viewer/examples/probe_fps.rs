//! Baseline for the viewer's fps: an almost empty 1280×720 eframe window on the same machine
//! (`xvfb-run -a -s '-screen 0 1280x720x24' target/release/examples/probe_fps`). On lavapipe most
//! of a frame is the fixed cost of drawing and presenting the window, so compare the viewer's
//! `--exit-after` figure with this one taken in the same minute.
fn main() {
    let start = std::time::Instant::now();
    let mut frames = 0u64;
    let _ = eframe::run_ui_native(
        "probe",
        eframe::NativeOptions {
            viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 720.0]),
            ..Default::default()
        },
        move |ui, _f| {
            frames += 1;
            egui::CentralPanel::default().show(ui, |ui| {
                ui.label(format!("frame {frames}"));
            });
            ui.ctx().request_repaint();
            if start.elapsed().as_secs_f64() > 6.0 {
                println!(
                    "probe: {frames} frames in {:.1} s = {:.1} fps",
                    start.elapsed().as_secs_f64(),
                    frames as f64 / start.elapsed().as_secs_f64()
                );
                ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            }
        },
    );
}
