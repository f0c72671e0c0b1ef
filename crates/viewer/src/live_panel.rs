//! The live panel: the toolbar's Live toggle, and in the inspector the input, its level meter
//! (peak and RMS of the last block, dBFS), Stop and Save take….

use crate::live::Level;
use crate::live_mode::LiveMode;
use crate::theme;
use egui::{RichText, Ui};

/// What the artist asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LiveAction {
    Start,
    Stop,
    SaveTake,
}

/// The meter's range: this many dB below full scale reads as empty.
pub const METER_RANGE_DB: f32 = 60.0;

/// The toolbar toggle.
pub fn toggle(ui: &mut Ui, live: &LiveMode) -> Option<LiveAction> {
    let mut on = live.is_live();
    let hover = if on {
        "Stop the take: it stays as the line, to edit and save".to_string()
    } else {
        format!(
            "Live: {} drives the face; the timeline records the take",
            live.input.describe()
        )
    };
    let text = if on {
        RichText::new("Live").color(theme::LIVE)
    } else {
        RichText::new("Live")
    };
    if ui
        .toggle_value(&mut on, text)
        .on_hover_text(hover)
        .changed()
    {
        return Some(if on {
            LiveAction::Start
        } else {
            LiveAction::Stop
        });
    }
    None
}

/// The inspector's section while a take runs or is the unsaved line (`unsaved`).
pub fn show(ui: &mut Ui, live: &LiveMode, unsaved: bool) -> Option<LiveAction> {
    let mut action = None;
    if live.is_live() {
        ui.label(live.name().unwrap_or_default());
        match (live.opened(), live.take()) {
            (Some(o), Some(take)) => {
                ui.label(
                    RichText::new(format!(
                        "{} {:.1} s · {} Hz × {} · latency {:.0} ms",
                        if live.is_stopping() {
                            "stopping at"
                        } else {
                            "recording"
                        },
                        take.duration(),
                        o.rate,
                        o.channels,
                        o.latency_s * 1000.0
                    ))
                    .monospace(),
                );
                meter(ui, live.level());
            }
            _ => {
                ui.label("opening the input…");
            }
        }
        if ui
            .add_enabled(!live.is_stopping(), egui::Button::new("Stop"))
            .on_hover_text("End the take: it stays as the line")
            .clicked()
        {
            action = Some(LiveAction::Stop);
        }
    } else if unsaved {
        ui.label("The take is the line: edit γ, β and ΔM as for any line.");
        ui.horizontal(|ui| {
            if ui
                .button("Save take…")
                .on_hover_text("Write the take's WAV and a project beside it")
                .clicked()
            {
                action = Some(LiveAction::SaveTake);
            }
            if ui
                .button("New take")
                .on_hover_text("Record another take (this one stays in the takes folder)")
                .clicked()
            {
                action = Some(LiveAction::Start);
            }
        });
    }
    action
}

/// A horizontal meter: the RMS as a bar, the peak as a tick, and both in numbers.
pub fn meter(ui: &mut Ui, level: Level) {
    let fraction = |db: f32| ((db + METER_RANGE_DB) / METER_RANGE_DB).clamp(0.0, 1.0);
    ui.horizontal(|ui| {
        let (rect, _) = ui.allocate_exact_size(egui::vec2(120.0, 12.0), egui::Sense::hover());
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 2.0, theme::METER_BACK);
        let colour = if level.peak_db > -1.0 {
            theme::METER_CLIP
        } else if level.peak_db > -9.0 {
            theme::METER_LOUD
        } else {
            theme::METER_OK
        };
        let mut bar = rect;
        bar.set_width(rect.width() * fraction(level.rms_db));
        painter.rect_filled(bar, 2.0, colour);
        let x = rect.left() + rect.width() * fraction(level.peak_db);
        painter.vline(x, rect.y_range(), egui::Stroke::new(2.0, theme::METER_PEAK));
        let db = |v: f32| {
            if v <= Level::FLOOR_DB {
                "-inf".to_string()
            } else {
                format!("{v:.1}")
            }
        };
        ui.label(
            RichText::new(format!(
                "peak {} · RMS {} dBFS",
                db(level.peak_db),
                db(level.rms_db)
            ))
            .monospace()
            .small(),
        );
    });
}
