//! The transcript in the viewer, driven through its UI with egui_kittest: type what the bundled
//! sample says, press Align, and the phone lane, the track and the source line follow; a kanji
//! and an empty text are named; a transcript of another sentence is aligned with a warning; the
//! transcript is saved, autosaved, undone and re-aligned when the project opens.

mod common;

use common::*;
use egui::accesskit::Role;
use egui::{Key, Modifiers};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kuchipaku_viewer::source::{PhoneSource, check_transcript};
use kuchipaku_viewer::{PhonesFrom, Project, ViewerApp};

/// What the bundled sample says (`assets/sample/spk1_s01.txt`).
const SAMPLE_TEXT: &str = "ままがぱんおたべるのー sp いもーとわぼんやりみていた";
/// Another sentence of the corpus (`tests/corpus/wav/spk0_s02.txt`), about as long.
const OTHER_TEXT: &str = "あおいうみおみにーくので sp ぼーしとみずぎおもっていきます";

/// Types `text` into the transcript field (replacing what is there) and leaves the field.
fn type_transcript(h: &mut Harness<'_, ViewerApp>, text: &str) {
    h.get_by_role(Role::MultilineTextInput).focus();
    h.step();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.step();
    h.key_press(Key::Delete);
    h.step();
    if !text.is_empty() {
        h.get_by_role(Role::MultilineTextInput).type_text(text);
    }
    h.step();
    h.key_press(Key::Escape);
    h.step();
}

/// Steps the UI until the background analysis has finished and the app has taken its result.
fn settle(h: &mut Harness<'_, ViewerApp>) {
    // A bound only so that a hung worker fails the test instead of the CI run.
    for _ in 0..6000 {
        if h.state().document().analyzing().is_none() {
            h.run_steps(2);
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.step();
    }
    panic!("the analysis did not finish");
}

/// The lane's phones without silences and pauses.
fn spoken(app: &ViewerApp) -> Vec<String> {
    app.document()
        .phones
        .iter()
        .map(|p| p.label.clone())
        .filter(|p| !p.starts_with("sil") && p != "sp")
        .collect()
}

fn press_align(h: &mut Harness<'_, ViewerApp>) {
    h.get_by_label("Align").click();
    h.run_steps(2);
}

#[test]
fn typing_the_transcript_and_align_put_its_phones_in_the_lane() {
    let fx = fixture(Line {
        alignment: true,
        face: false,
    });
    let mut h = harness(&fx);
    let file_phones = spoken(h.state());
    let file_timing = h.state().document().phones.clone();
    let file_track = h.state().document().track.clone().expect("track");
    assert!(
        h.state()
            .document()
            .source_line()
            .starts_with("Phones from the alignment file spk1_s01.julius.lab; calibration: "),
        "{}",
        h.state().document().source_line()
    );

    type_transcript(&mut h, SAMPLE_TEXT);
    assert_eq!(h.state().document().project.transcript, SAMPLE_TEXT);
    assert_eq!(h.state().history().undo_label(), Some("Edit transcript"));
    assert_eq!(
        h.state().document().phone_source,
        Some(PhoneSource::Alignment(
            fx.dir.path().join("spk1_s01.julius.lab")
        )),
        "typing alone aligns nothing"
    );

    press_align(&mut h);
    settle(&mut h);
    let app = h.state();
    let expected = check_transcript(SAMPLE_TEXT).expect("kana");
    assert_eq!(spoken(app), expected);
    // The same phones as the Julius alignment beside the audio, at the built-in aligner's times.
    assert_eq!(spoken(app), file_phones);
    assert_ne!(app.document().phones, file_timing);
    assert_eq!(
        app.document().phone_source,
        Some(PhoneSource::Transcript(SAMPLE_TEXT.into()))
    );
    assert_eq!(app.document().project.phones_from, PhonesFrom::Transcript);
    assert!(
        app.document().source_line().starts_with(
            "Phones from the transcript, aligned with the bundled model; calibration: "
        ),
        "{}",
        app.document().source_line()
    );
    let (status, is_error) = app.status();
    assert!(
        status.starts_with(&format!("Aligned {} phones", expected.len())) && !is_error,
        "{status}"
    );
    assert!(app.document().transcript_error.is_none());
    // The mouth follows the new phones: the track is a different one.
    let track = app.document().track.as_ref().expect("track");
    assert_eq!(track.len(), file_track.len());
    assert_ne!(track.weights, file_track.weights);
    // Phones and mouth shapes agree: the closed shape peaks inside the aligned m's.
    let m = app
        .document()
        .phones
        .iter()
        .find(|p| p.label == "m")
        .expect("an m");
    let mid = track.frame_at((m.start + m.end) / 2.0);
    assert!(track.weight(mid, "m_b_p") > 0.5, "{:?}", track.weights[mid]);

    h.snapshot("transcript_aligned");

    // Undo takes the phones back to the alignment file; redo aligns again.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run_steps(2);
    settle(&mut h);
    assert_eq!(
        h.state().document().project.phones_from,
        PhonesFrom::Alignment
    );
    assert!(matches!(
        h.state().document().phone_source,
        Some(PhoneSource::Alignment(_))
    ));
    assert_eq!(h.state().document().phones, file_timing);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Y);
    h.run_steps(2);
    settle(&mut h);
    assert_eq!(spoken(h.state()), expected);
}

#[test]
fn a_kanji_or_an_empty_transcript_is_named_and_the_phones_stay() {
    let fx = fixture(Line {
        alignment: true,
        face: false,
    });
    let mut h = harness(&fx);
    let file_phones = spoken(h.state());
    type_transcript(&mut h, "ままが猫");
    press_align(&mut h);
    let app = h.state();
    assert!(app.document().analyzing().is_none(), "nothing to align");
    let (status, is_error) = app.status();
    assert!(is_error);
    assert!(
        status.starts_with("transcript: character 4 `猫`: kanji need a reading"),
        "{status}"
    );
    assert_eq!(app.document().transcript_error.as_deref(), Some(status));
    assert_eq!(app.document().project.phones_from, PhonesFrom::Alignment);
    assert_eq!(spoken(app), file_phones);
    // The message is in the inspector too, not only in the status bar.
    assert_eq!(h.get_all_by_label(status).count(), 2);

    type_transcript(&mut h, "");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Enter);
    h.run_steps(2);
    let (status, is_error) = h.state().status();
    assert!(is_error);
    assert_eq!(
        status,
        "transcript: the transcript is empty: type what the line says, in kana or romaji"
    );
    assert_eq!(spoken(h.state()), file_phones);
}

#[test]
fn a_transcript_of_another_sentence_is_aligned_with_a_warning() {
    let fx = fixture(Line {
        alignment: true,
        face: false,
    });
    let mut h = harness(&fx);
    type_transcript(&mut h, OTHER_TEXT);
    // Ctrl+Enter aligns too.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Enter);
    h.run_steps(2);
    settle(&mut h);
    let app = h.state();
    assert_eq!(spoken(app), check_transcript(OTHER_TEXT).expect("kana"));
    let misfits: Vec<&String> = app
        .document()
        .analysis_warnings
        .iter()
        .filter(|w| w.starts_with("phone `") && w.contains("does not fit the audio"))
        .collect();
    assert!(
        !misfits.is_empty(),
        "{:?}",
        app.document().analysis_warnings
    );
    let (status, is_error) = app.status();
    assert!(
        is_error && status.contains("may not fit the audio"),
        "{status}"
    );
    // The warnings are listed in the inspector.
    let first = app.document().analysis_warnings[0].clone();
    assert_eq!(h.get_all_by_label(&first).count(), 1);

    // Back to the alignment file: its phones, no warnings, and the text is kept.
    h.get_by_label("Use the alignment file").click();
    h.run_steps(2);
    settle(&mut h);
    let app = h.state();
    assert_eq!(app.document().project.phones_from, PhonesFrom::Alignment);
    assert!(matches!(
        app.document().phone_source,
        Some(PhoneSource::Alignment(_))
    ));
    assert!(app.document().analysis_warnings.is_empty());
    assert_eq!(app.document().project.transcript, OTHER_TEXT);
    assert!(h.query_by_label(&first).is_none(), "the warnings are gone");
}

#[test]
fn the_transcript_is_saved_autosaved_and_realigned_when_the_project_opens() {
    let fx = fixture(Line {
        alignment: true,
        face: false,
    });
    let mut h = harness(&fx);
    type_transcript(&mut h, SAMPLE_TEXT);
    // Autosave writes the typed text to the recovery file.
    fx.clock.advance(10.0);
    h.run_steps(2);
    let recovery = kuchipaku_viewer::project::recovery_path(&fx.project);
    let rec = std::fs::read_to_string(&recovery).expect("recovery file");
    assert!(rec.contains(SAMPLE_TEXT), "{rec}");

    press_align(&mut h);
    settle(&mut h);
    let aligned = h.state().document().phones.clone();
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run_steps(2);
    let text = std::fs::read_to_string(&fx.project).expect("project");
    assert!(text.contains("\"phones_from\": \"transcript\""), "{text}");
    let back = Project::load(&fx.project).expect("load");
    assert_eq!(back.transcript, SAMPLE_TEXT);
    drop(h);

    // Reopened, the project aligns its transcript again before the first frame.
    let h2 = harness(&fx);
    let app = h2.state();
    assert_eq!(app.document().project.transcript, SAMPLE_TEXT);
    assert_eq!(
        app.document().phone_source,
        Some(PhoneSource::Transcript(SAMPLE_TEXT.into()))
    );
    assert_eq!(app.document().phones, aligned);
    assert!(!app.document().is_dirty());
}
