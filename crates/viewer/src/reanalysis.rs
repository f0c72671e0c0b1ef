//! Running the analysis for a document: on the UI thread when a project opens, on a worker
//! thread for "Align" and later changes (60 s of audio aligns in about 0.4 s in a release build,
//! several seconds in a debug one), and what happens when the transcript cannot be aligned.

use crate::source::{self, Analysis, AnalysisRequest, PhoneSource};
use std::sync::mpsc;

/// The result of one run.
#[derive(Debug)]
pub struct Outcome {
    /// The analysis, or why the pipeline failed on these inputs (one line).
    pub analysis: Result<Analysis, String>,
    /// Why the transcript could not be aligned, when it was asked for; the analysis then took
    /// its phones from `fallback` instead.
    pub transcript_error: Option<String>,
}

/// Runs `req`. When it asks for a transcript that cannot be aligned (a kanji, an empty text, a
/// text far longer than the audio), the phones come from `fallback` (the alignment file or the
/// audio alone) and the transcript's error is returned beside the analysis.
pub fn run(req: &AnalysisRequest, fallback: &PhoneSource) -> Outcome {
    match source::analyze_pipeline(req) {
        Ok(a) => Outcome {
            analysis: Ok(a),
            transcript_error: None,
        },
        Err(e @ crate::ViewerError::Transcript(_)) => {
            let again = AnalysisRequest {
                phones: fallback.clone(),
                ..req.clone()
            };
            Outcome {
                analysis: source::analyze_pipeline(&again).map_err(|e| e.to_string()),
                transcript_error: Some(e.to_string()),
            }
        }
        Err(e) => Outcome {
            analysis: Err(e.to_string()),
            transcript_error: None,
        },
    }
}

/// A run on a worker thread. Dropping it abandons the result (the thread finishes on its own
/// and its answer goes nowhere).
pub struct Job {
    pub request: AnalysisRequest,
    rx: mpsc::Receiver<Outcome>,
}

impl Job {
    pub fn spawn(request: AnalysisRequest, fallback: PhoneSource) -> Self {
        let (tx, rx) = mpsc::channel();
        let req = request.clone();
        std::thread::spawn(move || {
            let _ = tx.send(run(&req, &fallback));
        });
        Self { request, rx }
    }

    /// The outcome, once the worker has finished.
    pub fn poll(&self) -> Option<Outcome> {
        match self.rx.try_recv() {
            Ok(o) => Some(o),
            Err(mpsc::TryRecvError::Empty) => None,
            Err(mpsc::TryRecvError::Disconnected) => Some(Self::lost()),
        }
    }

    /// Waits for the outcome.
    pub fn wait(self) -> Outcome {
        self.rx.recv().unwrap_or_else(|_| Self::lost())
    }

    /// The worker ended without an answer: only a panic in the analysis does that.
    fn lost() -> Outcome {
        Outcome {
            analysis: Err("the analysis stopped unexpectedly".into()),
            transcript_error: None,
        }
    }
}
