//! Live mode: the Live toggle's state, and what each frame does with the take's events. Once the
//! input is open the document is the take as it is heard: the face follows the latest frame
//! (through the same composition as playback, so γ, β and ΔM apply), the waveform and the track
//! grow. When the input ends, fails or is stopped, the take is written to the takes folder and
//! stays as the document's line, editable like any other; "Save take…" puts its WAV beside a
//! project.

use crate::app::ViewerApp;
use crate::document::Document;
use crate::live::{Level, LiveEvent, LiveInput, LiveSession, Opener};
use crate::project::Project;
use crate::source::{AudioData, TrackOrigin};
use crate::take::{self, Take};
use crate::waveform::Waveform;
use kuchipaku_analysis::acoustic::AcousticOptions;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The waveform's texture is redrawn this often while a take grows (s of audio).
const WAVEFORM_REFRESH_S: f64 = 0.25;
/// A take that was asked to stop and has not within this long is ended where it is.
const STOP_GRACE: Duration = Duration::from_secs(2);

/// The input as opened: rate (Hz), channels and the analyser's latency (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Opened {
    pub rate: u32,
    pub channels: usize,
    pub latency_s: f64,
}

/// What the Live toggle opens, the take running and the last block's level.
#[derive(Default)]
pub struct LiveMode {
    /// The input the toggle opens (the default device unless `--live-input` named a file).
    pub(crate) input: LiveInput,
    session: Option<Running>,
    /// The take's WAV in the takes folder while it is the unsaved line.
    unsaved_take: Option<PathBuf>,
    /// Where the playhead stays while the take goes on (s): the smoke run's moment, so its
    /// screenshot shows that frame however late the window's frame came.
    pub(crate) hold_s: Option<f64>,
}

struct Running {
    session: LiveSession,
    name: String,
    /// The project the take's document starts from: the open line's face, mapping,
    /// calibration and settings.
    template: Project,
    take: Option<Take>,
    opened: Option<Opened>,
    level: Level,
    stop_asked: Option<Instant>,
    /// Take length when the waveform's texture was last redrawn.
    drawn_s: f64,
    /// The app's document count once the take's document is open.
    serial: Option<u64>,
}

impl Running {
    /// Drains the session into the take: whether the input opened in these events, and
    /// `Some(error)` once it ended.
    fn take_events(&mut self) -> (bool, Option<Option<String>>) {
        let mut opened_now = false;
        let mut ended = None;
        for e in self.session.drain() {
            match e {
                LiveEvent::Opened {
                    rate,
                    channels,
                    latency_s,
                } => {
                    self.opened = Some(Opened {
                        rate,
                        channels,
                        latency_s,
                    });
                    self.take = Some(Take::new(rate, self.template.settings.fps));
                    opened_now = true;
                }
                LiveEvent::Block {
                    mono,
                    level,
                    frames,
                } => {
                    self.level = level;
                    if let Some(t) = &mut self.take {
                        t.samples.extend_from_slice(&mono);
                        t.frames.extend_from_slice(&frames);
                    }
                }
                LiveEvent::Ended { frames, error } => {
                    if let Some(t) = &mut self.take {
                        t.frames.extend_from_slice(&frames);
                    }
                    ended = Some(error);
                }
            }
        }
        (opened_now, ended)
    }
}

impl LiveMode {
    /// Whether a take is running (opening, recording or stopping).
    pub fn is_live(&self) -> bool {
        self.session.is_some()
    }

    /// The running take's input name.
    pub fn name(&self) -> Option<&str> {
        self.session.as_ref().map(|r| r.name.as_str())
    }

    /// The running input, once open.
    pub fn opened(&self) -> Option<Opened> {
        self.session.as_ref().and_then(|r| r.opened)
    }

    /// The last block's level (silence before the first).
    pub fn level(&self) -> Level {
        self.session.as_ref().map_or(Level::SILENT, |r| r.level)
    }

    /// The take so far, while one runs.
    pub fn take(&self) -> Option<&Take> {
        self.session.as_ref().and_then(|r| r.take.as_ref())
    }

    /// Whether stopping was asked and the input has not ended yet.
    pub fn is_stopping(&self) -> bool {
        self.session
            .as_ref()
            .is_some_and(|r| r.stop_asked.is_some())
    }

    /// Whether `doc` is a finished take not saved beside a project yet.
    pub fn is_unsaved_take(&self, doc: &Document) -> bool {
        !self.is_live()
            && doc.track_origin == Some(TrackOrigin::Live)
            && doc
                .project
                .audio
                .as_ref()
                .is_none_or(|a| Some(a) == self.unsaved_take.as_ref())
    }
}

impl ViewerApp {
    /// Starts a take from `input` (the Live toggle, `--live`, `--live-input`).
    pub fn start_live(&mut self, input: LiveInput) {
        self.live.input = input.clone();
        let name = input.describe();
        self.start_live_from(name, Box::new(move || input.open()));
    }

    /// Starts a take from any source (`open` runs on the take's thread): tests drive the
    /// viewer with sources of their own through this. The open line is replaced by the take
    /// once the input opens; an input that cannot open leaves it as it is.
    pub fn start_live_from(&mut self, name: String, open: Opener) {
        if self.live.is_live() {
            return;
        }
        let opts = AcousticOptions {
            fps: self.doc.project.settings.fps,
            calibration: self.doc.calibration.calibration.clone(),
            ..AcousticOptions::default()
        };
        let p = &self.doc.project;
        let template = Project {
            calibration: p.calibration.clone(),
            face: p.face.clone(),
            mapping: p.mapping.clone(),
            settings: crate::project::Settings {
                loop_range: None,
                ..p.settings.clone()
            },
            ..Project::default()
        };
        self.info(format!("Live: opening {name}…"));
        self.live.session = Some(Running {
            session: LiveSession::start(open, opts),
            name,
            template,
            take: None,
            opened: None,
            level: Level::SILENT,
            stop_asked: None,
            drawn_s: 0.0,
            serial: None,
        });
    }

    /// Ends the take after the block being read; it then stays as the line.
    pub fn stop_live(&mut self) {
        if let Some(r) = &mut self.live.session {
            r.session.stop();
            r.stop_asked.get_or_insert_with(Instant::now);
        }
    }

    /// Takes the take's events: called once per frame.
    pub(crate) fn tick_live(&mut self, ctx: &egui::Context) {
        let Some(r) = &mut self.live.session else {
            return;
        };
        if r.serial.is_some_and(|s| s != self.doc_serial) {
            // Another line was opened mid-take: the take ends and is kept in the takes folder.
            r.session.stop();
            return self.finish_take(None, false);
        }
        let (opened_now, mut ended) = r.take_events();
        if ended.is_none() && r.stop_asked.is_some_and(|t| t.elapsed() > STOP_GRACE) {
            ended = Some(Some("the input did not stop when asked".into()));
        }
        if opened_now {
            let doc = Document::live(r.template.clone());
            let o = r.opened.unwrap_or(Opened {
                rate: 0,
                channels: 0,
                latency_s: 0.0,
            });
            let msg = format!("Live: {}, {} Hz × {}", r.name, o.rate, o.channels);
            self.set_document(doc);
            if let Some(r) = &mut self.live.session {
                r.serial = Some(self.doc_serial);
            }
            self.playback.pause();
            self.info(msg);
        }
        self.follow_take();
        match ended {
            Some(error) => self.finish_take(error, true),
            None => ctx.request_repaint(),
        }
    }

    /// The viewer is closing mid-take: what was heard so far is written to the takes folder.
    pub fn keep_take_on_exit(&mut self) {
        let Some(r) = &mut self.live.session else {
            return;
        };
        r.session.stop();
        r.take_events();
        self.finish_take(None, false);
    }

    /// The document shows the take so far: its track and waveform grow, the playhead (and so
    /// the face) sits on the latest frame.
    fn follow_take(&mut self) {
        let hold = self.live.hold_s;
        let Some(r) = &mut self.live.session else {
            return;
        };
        let Some(take) = &r.take else { return };
        let track = self
            .doc
            .track
            .get_or_insert_with(|| kuchipaku_analysis::Track::zeros(take.fps, 0, 0.0));
        take.extend_track(track);
        let d = take.duration();
        // The drawn part ends on a multiple of the refresh step, not where the latest batch of
        // blocks happened to end, so the picture depends on how much was heard, not on how
        // the input thread and the frames interleaved.
        let upto = (d / WAVEFORM_REFRESH_S).floor() * WAVEFORM_REFRESH_S;
        if self.doc.waveform.is_none() || upto > r.drawn_s {
            let n = ((upto * f64::from(take.rate)).round() as usize).min(take.samples.len());
            self.doc.waveform = Some(Waveform::new(&take.samples[..n], take.rate));
            self.doc.audio_generation += 1;
            r.drawn_s = upto;
        }
        if self.playback.is_playing() {
            self.playback.pause();
        }
        self.playback.set_duration(d);
        if let Some(f) = take.frames.last() {
            self.playback.seek(hold.map_or(f.time, |h| h.min(f.time)));
        }
    }

    /// The take ended (`error`: why, when it failed): written to the takes folder, it becomes
    /// the line (`as_line`; else the line open now stays). Nothing heard is dropped; an input
    /// that never opened leaves the line as it is.
    fn finish_take(&mut self, error: Option<String>, as_line: bool) {
        let Some(r) = self.live.session.take() else {
            return;
        };
        let take = match r.take {
            Some(t) if !t.samples.is_empty() => t,
            _ => {
                match error {
                    Some(e) => self.live_error(format!("Live: {e}")),
                    None => self.info(format!("Live: {} gave no audio", r.name)),
                }
                return;
            }
        };
        let mut project = r.template;
        let dir = self.config_dir.join("takes");
        let wav = take::fresh_take_path(&dir);
        let written = std::fs::create_dir_all(&dir)
            .map_err(|e| crate::ViewerError::Io {
                path: dir.clone(),
                source: e,
            })
            .and_then(|()| Take::write_wav(&wav, &take.samples, take.rate));
        if written.is_ok() {
            project.audio = Some(wav.clone());
        }
        let secs = take.duration();
        if !as_line {
            match written {
                Ok(()) => {
                    let msg = format!("Live: the take ({secs:.1} s) is kept as {}", wav.display());
                    log::info!("{msg}");
                    self.info(msg);
                }
                Err(e) => self.live_error(format!("Live: the take could not be kept: {e}")),
            }
            return;
        }
        let mut doc = Document::from_take(project, take.track());
        if let Err(e) = &written {
            // The take stays in memory: Save take… can still write it.
            let samples = Arc::new(take.samples.clone());
            doc.waveform = Some(Waveform::new(&samples, take.rate));
            doc.spectrogram = crate::spectrogram::Spectrogram::new(&samples, take.rate);
            doc.audio = Some(AudioData {
                samples,
                rate: take.rate,
            });
            log::warn!("live: {e}");
        }
        // A take is unsaved work until it is saved beside a project.
        doc.saved = Project::default();
        self.live.unsaved_take = written.is_ok().then(|| wav.clone());
        self.set_document(doc);
        match (error, written) {
            (Some(e), _) => self.live_error(format!(
                "Live input failed: {e}. The take so far ({secs:.1} s) is kept as the line"
            )),
            (None, Err(e)) => self.live_error(format!(
                "The take ({secs:.1} s) is kept in memory only: {e}. Save take… to write it"
            )),
            (None, Ok(())) => self.info(format!(
                "Take of {secs:.1} s kept as the line ({}); Save take… writes it beside a project",
                wav.display()
            )),
        }
    }

    /// Saves the take as `project_path` with its audio beside it (`take1.kuchipaku.json` +
    /// `take1.wav`), both written atomically.
    pub fn save_take(&mut self, project_path: &Path) {
        let Some(audio) = self.doc.audio.clone() else {
            self.live_error("Save take: the take has no audio");
            return;
        };
        let wav = take::wav_beside(project_path);
        if let Err(e) = Take::write_wav(&wav, &audio.samples, audio.rate) {
            self.live_error(e.to_string());
            return;
        }
        let old = self.live.unsaved_take.take();
        self.doc.move_audio(wav);
        self.save_as(project_path);
        if self.doc.is_dirty() {
            // The project could not be written: the take is still unsaved.
            self.live.unsaved_take = self.doc.project.audio.clone();
        } else if let Some(old) = old {
            let _ = std::fs::remove_file(old);
        }
    }

    fn live_error(&mut self, msg: impl Into<String>) {
        let msg = msg.into();
        log::warn!("{msg}");
        self.status = (msg, true);
    }
}
