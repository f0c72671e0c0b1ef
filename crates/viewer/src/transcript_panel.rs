//! The inspector's transcript: a field for what the line says (kana or romaji, several lines),
//! "Align" (Ctrl+Enter) to take the phones from it, and what the alignment reported.
//!
//! The panel only draws and reports what the artist did; the app records the edit for undo and
//! starts the alignment ([`crate::app::ViewerApp::align`]).

use crate::document::Document;
use crate::project::PhonesFrom;
use crate::source::PhoneSource;
use egui::{Color32, Key, KeyboardShortcut, Modifiers, RichText, Ui};

/// Aligns the transcript (also from inside the field, where Enter starts a new line).
pub const ALIGN: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Enter);

/// At most this many of the aligner's warnings are listed (the rest are counted).
const SHOWN_WARNINGS: usize = 6;

pub const ERROR_COLOR: Color32 = crate::theme::ERROR;
pub const WARNING_COLOR: Color32 = crate::theme::WARNING;

/// What the artist did in the panel this frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    None,
    /// The text changed; it was `before`. `continued`: the same stretch of typing as the
    /// previous edit (one undo step for it).
    Edited {
        before: String,
        continued: bool,
    },
    /// "Align" or Ctrl+Enter.
    Align,
    /// Take the phones from the alignment file (or the audio alone) again.
    UseAlignment,
}

/// Draws the panel for `doc`, editing `doc.project.transcript` in place.
pub fn show(ui: &mut Ui, doc: &mut Document) -> Action {
    let id = ui.make_persistent_id("transcript");
    let typing_id = id.with("typing");
    let mut action = Action::None;
    if ui.input_mut(|i| i.consume_shortcut(&ALIGN)) {
        action = Action::Align;
    }
    let before = doc.project.transcript.clone();
    let resp = ui.add(
        egui::TextEdit::multiline(&mut doc.project.transcript)
            .id(id)
            .desired_rows(3)
            .desired_width(f32::INFINITY)
            .hint_text("What the line says, in kana or romaji"),
    );
    // One undo step for each stretch of typing: from the field gaining focus to losing it.
    if resp.gained_focus() {
        ui.data_mut(|d| d.insert_temp(typing_id, false));
    }
    if resp.changed() && doc.project.transcript != before {
        let continued = ui.data_mut(|d| {
            let c = d.get_temp::<bool>(typing_id).unwrap_or(false);
            d.insert_temp(typing_id, true);
            c
        });
        action = Action::Edited { before, continued };
    }
    ui.horizontal(|ui| {
        let busy = doc.analyzing().is_some();
        if ui
            .add_enabled(!busy, egui::Button::new("Align"))
            .on_hover_text(
                "Align the audio with this text using the bundled Japanese acoustic model; \
                 the phone lane and the mouth follow it (Ctrl+Enter)",
            )
            .clicked()
        {
            action = Action::Align;
        }
        if busy {
            ui.spinner();
            ui.label("Analysing…");
        }
        if doc.project.phones_from == PhonesFrom::Transcript {
            let back = match doc.project.alignment.as_deref() {
                Some(a) if a.is_file() => "Use the alignment file",
                _ => "Use the audio alone",
            };
            if ui
                .small_button(back)
                .on_hover_text("Take the phones from there again instead of the transcript")
                .clicked()
            {
                action = Action::UseAlignment;
            }
        }
    });
    if let Some(e) = &doc.transcript_error {
        ui.label(RichText::new(e).color(ERROR_COLOR));
    }
    if let Some(PhoneSource::Transcript(aligned)) = &doc.phone_source {
        if *aligned != doc.project.transcript {
            ui.label(RichText::new("Edited since it was aligned: press Align").weak());
        }
        let n = doc.analysis_warnings.len();
        for w in doc.analysis_warnings.iter().take(SHOWN_WARNINGS) {
            ui.label(RichText::new(w).color(WARNING_COLOR));
        }
        if n > SHOWN_WARNINGS {
            ui.label(
                RichText::new(format!("… and {} more", n - SHOWN_WARNINGS)).color(WARNING_COLOR),
            );
        }
    }
    action
}

/// The label of a transcript edit in the undo history.
const EDIT_LABEL: &str = "Edit transcript";

impl crate::app::ViewerApp {
    /// "Align": the transcript becomes the source of the phones and is aligned on a worker
    /// thread (the track, phone lane and mouth follow when it is done). A kanji or an empty
    /// text is reported at once, and the phones stay as they were.
    pub fn align(&mut self) {
        let text = self.doc.project.transcript.clone();
        let checked = match self.doc.audio {
            None => Err("no audio to align the transcript with (relink the audio)".to_string()),
            Some(_) => crate::source::check_transcript(&text).map_err(|e| e.to_string()),
        };
        if let Err(e) = checked {
            self.doc.transcript_error = Some(e.clone());
            self.status = (e, true);
            return;
        }
        self.doc.transcript_error = None;
        // The edit starts the analysis when the source changed; aligning again (after editing
        // the text) starts it here.
        self.edit("Align transcript", |p| {
            p.phones_from = PhonesFrom::Transcript
        });
        let wanted = PhoneSource::Transcript(text);
        if self.doc.analyzing().map(|r| &r.phones) != Some(&wanted) {
            self.doc.reanalyze_in_background();
        }
        self.info("Aligning the transcript with the bundled model…");
    }

    pub(crate) fn transcript_action(&mut self, action: Action) {
        match action {
            Action::None => {}
            Action::Edited { before, continued } => {
                let mut p = self.doc.project.clone();
                p.transcript = before;
                self.commit_merged(EDIT_LABEL, p, continued);
            }
            Action::Align => self.align(),
            Action::UseAlignment => {
                let before = self.doc.project.clone();
                self.doc.project.phones_from = PhonesFrom::Alignment;
                self.doc.transcript_error = None;
                self.commit("Use the alignment for phones", before);
            }
        }
    }

    /// Takes a finished background analysis and says what came of it in the status bar.
    pub(crate) fn poll_analysis(&mut self, ctx: &egui::Context) {
        if self.doc.analyzing().is_none() {
            return;
        }
        if !self.doc.poll_analysis() {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
            return;
        }
        self.status = self.analysis_message();
        ctx.request_repaint();
    }

    /// The status bar's line after an analysis, and whether it is a problem.
    pub fn analysis_message(&self) -> (String, bool) {
        let doc = &self.doc;
        if let Some(e) = &doc.transcript_error {
            return (format!("Not aligned: {e}"), true);
        }
        if let Some((_, p)) = doc
            .problems
            .iter()
            .find(|(_, m)| m.starts_with("analysis: "))
        {
            return (p.clone(), true);
        }
        let spoken = doc
            .phones
            .iter()
            .filter(|p| !p.label.starts_with("sil") && p.label != "sp")
            .count();
        match &doc.phone_source {
            Some(PhoneSource::Transcript(_)) => {
                let misfits = doc
                    .analysis_warnings
                    .iter()
                    .filter(|w| w.contains("does not fit"))
                    .count();
                if misfits > 0 {
                    (
                        format!(
                            "Aligned {spoken} phones; {misfits} warning(s): the transcript may \
                             not fit the audio (see the inspector)"
                        ),
                        true,
                    )
                } else {
                    (
                        format!("Aligned {spoken} phones with the bundled model"),
                        false,
                    )
                }
            }
            _ => (format!("Analysed: {}", doc.source_line()), false),
        }
    }
}
