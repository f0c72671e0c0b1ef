//! Live mode driven through the viewer with egui_kittest (wgpu on lavapipe in CI): a file fed
//! as if live moves the face and grows the take, which equals the offline analysis once it
//! ends; an input that fails mid-take keeps the take; a saved take opens again; no device is a
//! message, not a crash.
//!
//! The takes are driven deterministically: the test's source hands out a block only when the
//! test allows it, so the snapshots show the take at a known length.

mod common;

use common::*;
use egui::Pos2;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use kuchipaku_analysis::acoustic::{AcousticOptions, analyze_acoustic_file};
use kuchipaku_live::{FileSource, LiveError, Pace, Source};
use kuchipaku_viewer::live::{BLOCK_S, LiveInput, Opener};
use kuchipaku_viewer::source::TrackOrigin;
use kuchipaku_viewer::{Project, ViewerApp};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// Samples per block of the 16 kHz test file.
const BLOCK: usize = 160;

fn wav() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample/spk1_s01.wav")
}

/// Steps the UI until `done` holds (the take's thread runs beside it).
fn step_until(h: &mut Harness<'_, ViewerApp>, what: &str, done: impl Fn(&ViewerApp) -> bool) {
    let deadline = Instant::now() + Duration::from_secs(60);
    while !done(h.state()) {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        h.step();
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// The sample line with the bundled face, whose face and mapping a take starts from.
fn live_line() -> Fixture {
    fixture(Line {
        alignment: false,
        face: true,
    })
}

/// The one take kept in the config folder's `takes/`, read back.
fn kept_take(fx: &Fixture) -> kuchipaku_analysis::audio::Audio {
    let takes: Vec<PathBuf> = std::fs::read_dir(fx.dir.path().join("config/takes"))
        .expect("the takes folder")
        .map(|e| e.expect("entry").path())
        .collect();
    assert_eq!(takes.len(), 1, "{takes:?}");
    kuchipaku_analysis::audio::read_audio(&takes[0]).expect("the take")
}

fn heard_blocks(app: &ViewerApp) -> usize {
    app.live().take().map_or(0, |t| t.samples.len() / BLOCK)
}

/// Blocks the test allows its source to hand out.
#[derive(Clone, Default)]
struct Gate(Arc<(Mutex<usize>, Condvar)>);

impl Gate {
    fn allow(&self, blocks: usize) {
        let (n, cv) = &*self.0;
        *n.lock().expect("gate") += blocks;
        cv.notify_all();
    }

    /// The sample file, block by block as the gate allows (as fast as allowed).
    fn opener(&self) -> Opener {
        let gate = self.clone();
        Box::new(move || {
            Ok(Box::new(Gated {
                inner: FileSource::open(&wav(), BLOCK_S, Pace::Fast)?,
                gate,
            }) as Box<dyn Source>)
        })
    }
}

struct Gated {
    inner: FileSource,
    gate: Gate,
}

impl Source for Gated {
    fn rate(&self) -> u32 {
        self.inner.rate()
    }
    fn channels(&self) -> usize {
        self.inner.channels()
    }
    fn read(&mut self, block: &mut Vec<f32>) -> Result<bool, LiveError> {
        let (n, cv) = &*self.gate.0;
        let mut allowed = n.lock().expect("gate");
        while *allowed == 0 {
            let (a, timeout) = cv
                .wait_timeout(allowed, Duration::from_secs(30))
                .expect("gate");
            allowed = a;
            if timeout.timed_out() {
                return Ok(false);
            }
        }
        *allowed -= 1;
        drop(allowed);
        self.inner.read(block)
    }
}

#[test]
fn a_file_as_live_moves_the_face_grows_the_take_and_equals_the_offline_analysis() {
    let fx = live_line();
    let mut h = harness(&fx);
    let gate = Gate::default();
    h.state_mut()
        .start_live_from("spk1_s01.wav (test)".into(), gate.opener());
    gate.allow(80);
    step_until(&mut h, "0.8 s heard", |a| heard_blocks(a) == 80);
    h.run_steps(2);
    let early_frames = h.state().document().track.as_ref().map_or(0, |t| t.len());
    let early_wave = h
        .state()
        .document()
        .waveform
        .as_ref()
        .map_or(0.0, |w| w.duration());
    // The face sits on the latest frame: the playhead is its centre.
    let t = h.state_mut().playhead();
    assert!(
        (t - (early_frames as f64 - 0.5) / 60.0).abs() < 1e-9,
        "{t} vs {early_frames}"
    );
    // 0.8 s at 60 fps is 48 frames, less the analyser's look-ahead.
    assert!((40..48).contains(&early_frames), "{early_frames} frames");
    assert!(h.state().live().level().peak_db > -60.0, "a voice is heard");
    assert!(h.query_by_label_contains("dBFS").is_some(), "the meter");
    let early = h.render().expect("render");
    h.snapshot("live_early");

    gate.allow(100);
    step_until(&mut h, "1.8 s heard", |a| heard_blocks(a) == 180);
    h.run_steps(2);
    let late_frames = h.state().document().track.as_ref().map_or(0, |t| t.len());
    let late_wave = h
        .state()
        .document()
        .waveform
        .as_ref()
        .map_or(0.0, |w| w.duration());
    assert!(
        late_frames >= early_frames + 55,
        "{early_frames} → {late_frames}"
    );
    assert!(late_wave > early_wave + 0.9, "{early_wave} → {late_wave}");
    let late = h.render().expect("render");
    h.snapshot("live_late");
    let face = egui::Rect::from_min_max(Pos2::new(300.0, 150.0), Pos2::new(700.0, 330.0));
    let d = region_diff(&early, &late, face);
    assert!(d > 0.5, "the face did not move (mean diff {d})");

    // The rest of the file: the take ends by itself and stays as the line.
    gate.allow(1000);
    step_until(&mut h, "the end of the take", |a| !a.live().is_live());
    h.run_steps(2);
    let app = h.state();
    assert!(!app.status().1, "{:?}", app.status());
    assert_eq!(app.document().track_origin, Some(TrackOrigin::Live));
    assert!(app.document().is_dirty(), "a take is unsaved work");
    assert!(app.live().is_unsaved_take(app.document()));
    let audio = app.document().audio.as_ref().expect("the take's audio");
    let original = kuchipaku_analysis::audio::read_audio(&wav()).expect("sample");
    assert_eq!(audio.rate, original.sample_rate);
    assert_eq!(
        *audio.samples, original.samples,
        "every sample heard is kept"
    );
    let take_wav = app
        .document()
        .project
        .audio
        .clone()
        .expect("written to the takes folder");
    assert!(take_wav.starts_with(fx.dir.path().join("config/takes")));
    assert!(
        app.document().face.is_some(),
        "the line's face is the take's"
    );

    let live = app.document().track.as_ref().expect("the take's track");
    let offline = analyze_acoustic_file(
        &wav(),
        &AcousticOptions {
            fps: 60.0,
            ..AcousticOptions::default()
        },
    )
    .expect("offline analysis");
    assert_eq!(live.len(), offline.len(), "frames");
    let mut worst = 0f32;
    for (a, b) in live.weights.iter().zip(&offline.weights) {
        for (x, y) in a.iter().zip(b) {
            worst = worst.max((x - y).abs());
        }
    }
    assert!(worst <= 1e-6, "largest difference {worst}");
    for (a, b) in live.loudness_db.iter().zip(&offline.loudness_db) {
        assert!((a - b).abs() <= 1e-4, "loudness {a} vs {b}");
    }
}

/// The sample file until `blocks` blocks are out, then the device "goes away".
struct Vanishing {
    inner: FileSource,
    blocks: usize,
}

impl Source for Vanishing {
    fn rate(&self) -> u32 {
        self.inner.rate()
    }
    fn channels(&self) -> usize {
        self.inner.channels()
    }
    fn read(&mut self, block: &mut Vec<f32>) -> Result<bool, LiveError> {
        if self.blocks == 0 {
            return Err(LiveError::Device(kuchipaku_audio::Error::Stopped {
                device: "hw:7".into(),
                operation: "read",
                message: "No such device".into(),
            }));
        }
        self.blocks -= 1;
        self.inner.read(block)
    }
}

#[test]
fn an_input_that_fails_mid_take_is_a_message_and_the_take_so_far_is_kept() {
    let fx = live_line();
    let mut h = harness(&fx);
    h.state_mut().start_live_from(
        "a device that goes away".into(),
        Box::new(|| {
            Ok(Box::new(Vanishing {
                inner: FileSource::open(&wav(), BLOCK_S, Pace::Fast)?,
                blocks: 120,
            }) as Box<dyn Source>)
        }),
    );
    step_until(&mut h, "the take to end", |a| {
        !a.live().is_live() && a.document().track_origin == Some(TrackOrigin::Live)
    });
    h.run_steps(2);
    let app = h.state();
    let (msg, is_error) = app.status();
    assert!(is_error, "{msg}");
    assert!(
        msg.contains("ALSA device \"hw:7\" stopped: read failed (No such device)"),
        "{msg}"
    );
    assert!(msg.contains("take so far (1.2 s) is kept"), "{msg}");
    assert!(!msg.contains("panicked"));
    let audio = app.document().audio.as_ref().expect("the take so far");
    assert_eq!(audio.samples.len(), 120 * BLOCK);
    // Every frame of the 1.2 s heard, the analyser's look-ahead flushed: ceil(1.2 · 60).
    assert_eq!(app.document().track.as_ref().map(|t| t.len()), Some(72));
    assert!(app.live().is_unsaved_take(app.document()));
    assert!(
        h.query_by_label_contains("No such device").is_some(),
        "the status bar says it"
    );
}

#[test]
fn a_saved_take_is_a_wav_and_a_project_that_open_again() {
    let fx = live_line();
    let mut h = harness(&fx);
    h.state_mut().start_live_from(
        "spk1_s01.wav, fast".into(),
        Box::new(
            || Ok(Box::new(FileSource::open(&wav(), BLOCK_S, Pace::Fast)?) as Box<dyn Source>),
        ),
    );
    step_until(&mut h, "the take to end", |a| {
        !a.live().is_live() && a.document().track_origin == Some(TrackOrigin::Live)
    });
    h.run_steps(2);
    // The Live section offers Save take…; Save (as any line) goes the same way.
    assert!(h.query_by_label("Save take…").is_some());
    let in_takes = h
        .state()
        .document()
        .project
        .audio
        .clone()
        .expect("take file");
    let live_track = h.state().document().track.clone().expect("track");
    let out = fx.dir.path().join("saved/take1.kuchipaku.json");
    std::fs::create_dir_all(out.parent().expect("dir")).expect("mkdir");
    {
        let app = h.state_mut();
        // γ edited on the take before saving.
        app.edit("γ key", |p| {
            p.scene.gamma.insert(kuchipaku_morph::Key {
                t: 1.0,
                value: 1.3,
                interp: kuchipaku_morph::Interp::Smooth,
            });
        });
        app.save_as(&out);
    }
    h.run_steps(2);
    let app = h.state();
    assert!(!app.status().1, "{:?}", app.status());
    assert!(!app.document().is_dirty());
    assert!(!app.live().is_unsaved_take(app.document()));
    let beside = fx.dir.path().join("saved/take1.wav");
    assert_eq!(
        app.document().project.audio.as_deref(),
        Some(beside.as_path())
    );
    assert!(!in_takes.exists(), "the takes folder's copy is moved");
    // The track is still the live one (not analysed again).
    assert_eq!(app.document().track.as_ref(), Some(&live_track));
    let back = kuchipaku_analysis::audio::read_audio(&beside).expect("the saved WAV");
    let original = kuchipaku_analysis::audio::read_audio(&wav()).expect("sample");
    assert_eq!(back.sample_rate, 16_000);
    assert_eq!(back.samples, original.samples);

    let saved = Project::load(&out).expect("the saved project");
    assert_eq!(saved.audio.as_deref(), Some(beside.as_path()));
    let real = |p: Option<PathBuf>| p.map(|p| std::fs::canonicalize(p).expect("exists"));
    assert_eq!(
        real(saved.face),
        real(Project::load(&fx.project).expect("fixture").face)
    );
    assert_eq!(saved.scene.gamma.keys.len(), 1);

    let h2 = harness_at(&fx, &out);
    let doc = &h2.state().document();
    assert!(doc.problems.is_empty(), "{:?}", doc.problems);
    assert_eq!(doc.path.as_deref(), Some(out.as_path()));
    assert!((doc.duration() - original.samples.len() as f64 / 16_000.0).abs() < 1e-9);
    assert!(doc.track.as_ref().is_some_and(|t| !t.is_empty()));
    assert_eq!(doc.project.scene.gamma.keys.len(), 1);
}

#[test]
fn no_input_device_is_a_message_and_the_line_stays_open() {
    let fx = live_line();
    let mut h = harness(&fx);
    h.state_mut().start_live(LiveInput::Device {
        library: "libkuchipaku-no-such-library.so.2".into(),
        device: "default".into(),
    });
    step_until(&mut h, "the input to fail", |a| !a.live().is_live());
    h.run_steps(2);
    let app = h.state();
    let (msg, is_error) = app.status();
    assert!(is_error, "{msg}");
    assert!(
        msg.contains("libkuchipaku-no-such-library.so.2 could not be loaded"),
        "{msg}"
    );
    assert_eq!(app.document().path.as_deref(), Some(fx.project.as_path()));
    assert_eq!(app.document().track_origin, Some(TrackOrigin::Pipeline));
}

#[test]
fn the_live_toggle_records_the_chosen_input_until_it_is_pressed_again() {
    let fx = live_line();
    let mut h = harness(&fx);
    h.state_mut().set_live_input(LiveInput::File(wav()));
    h.get_by_label("Live").click();
    step_until(&mut h, "0.3 s heard", |a| heard_blocks(a) >= 30);
    assert!(h.state().live().is_live());
    h.get_by_label("Live").click();
    step_until(&mut h, "the take to end", |a| !a.live().is_live());
    h.run_steps(2);
    let app = h.state();
    let d = app.document().audio.as_ref().map_or(0.0, |a| a.duration());
    assert!((0.3..3.0).contains(&d), "stopped mid-file: {d} s");
    assert_eq!(app.document().track_origin, Some(TrackOrigin::Live));
    assert!(!app.status().1, "{:?}", app.status());
}

#[test]
fn opening_another_line_mid_take_ends_the_take_and_keeps_it_in_the_takes_folder() {
    let fx = live_line();
    let mut h = harness(&fx);
    let gate = Gate::default();
    h.state_mut()
        .start_live_from("spk1_s01.wav (test)".into(), gate.opener());
    gate.allow(50);
    step_until(&mut h, "0.5 s heard", |a| heard_blocks(a) == 50);
    let project = fx.project.clone();
    h.state_mut().open(&project);
    step_until(&mut h, "the take to end", |a| !a.live().is_live());
    gate.allow(1000);
    h.run_steps(2);
    let app = h.state();
    assert_eq!(app.document().path.as_deref(), Some(fx.project.as_path()));
    let (msg, is_error) = app.status();
    assert!(
        !is_error && msg.contains("the take (0.5 s) is kept as"),
        "{msg}"
    );
    assert_eq!(kept_take(&fx).samples.len(), 50 * BLOCK);
}

#[test]
fn closing_the_viewer_mid_take_keeps_the_take_in_the_takes_folder() {
    let fx = live_line();
    let mut h = harness(&fx);
    let gate = Gate::default();
    h.state_mut()
        .start_live_from("spk1_s01.wav (test)".into(), gate.opener());
    gate.allow(30);
    step_until(&mut h, "0.3 s heard", |a| heard_blocks(a) == 30);
    h.state_mut().on_exit();
    gate.allow(1000);
    assert!(!h.state().live().is_live());
    assert_eq!(kept_take(&fx).samples.len(), 30 * BLOCK);
}

#[test]
fn a_capture_device_records_a_take_through_alsa() {
    // ALSA's `null` device: a real capture stream (opening, the rate and channel request,
    // blocking reads) that hears silence, so no sound card is needed.
    let fx = live_line();
    let mut h = harness(&fx);
    h.state_mut().start_live(LiveInput::Device {
        library: kuchipaku_audio::LIBRARY.into(),
        device: "null".into(),
    });
    step_until(&mut h, "the device to open or fail", |a| {
        heard_blocks(a) >= 30 || !a.live().is_live()
    });
    let (msg, _) = h.state().status();
    if msg.contains("could not be loaded") {
        let why = format!("skipped: {msg} (install libasound2 to run this test)");
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "{why}, and CI must run it"
        );
        eprintln!("{why}");
        return;
    }
    let opened = h.state().live().opened().expect("the device opened");
    h.state_mut().stop_live();
    step_until(&mut h, "the take to end", |a| !a.live().is_live());
    h.run_steps(2);
    let app = h.state();
    assert!(!app.status().1, "{:?}", app.status());
    let audio = app.document().audio.as_ref().expect("the take");
    assert_eq!(audio.rate, opened.rate);
    assert!(audio.duration() >= 0.3, "{} s", audio.duration());
    assert!(audio.samples.iter().all(|s| *s == 0.0), "silence");
    let track = app.document().track.as_ref().expect("its track");
    assert_eq!(
        track.len(),
        (audio.duration() * 60.0 - 1e-9).ceil() as usize
    );
    // The frames are the offline analysis of the audio kept.
    let kept = app
        .document()
        .project
        .audio
        .as_ref()
        .expect("the take's file");
    let offline = analyze_acoustic_file(
        kept,
        &AcousticOptions {
            fps: 60.0,
            ..AcousticOptions::default()
        },
    )
    .expect("offline analysis");
    assert_eq!(track.len(), offline.len());
    let worst = track
        .weights
        .iter()
        .flatten()
        .zip(offline.weights.iter().flatten())
        .map(|(a, b)| (a - b).abs())
        .fold(0f32, f32::max);
    assert!(worst <= 1e-6, "largest difference {worst}");
}
