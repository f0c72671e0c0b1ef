//! Baseline: an almost empty eframe window, to compare the viewer's fps with (not shipped).
fn main() {
    let start = std::time::Instant::now();
    let mut frames = 0u64;
    let _ = eframe::run_ui_native(
        "probe",
        eframe::NativeOptions {
            viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 720.0]),
            dithering: std::env::var("DITHER").is_ok(),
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
