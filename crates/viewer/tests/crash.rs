//! SIGKILL right after edits: the saved project is never corrupt, and the recovery file holds
//! every edit older than one autosave interval.
//!
//! The test re-runs its own binary as a child (`crash_child`, ignored in normal runs) that edits
//! through the UI (playhead, `I`, and `Ctrl+S` now and then) and prints each edit; the parent
//! kills it with SIGKILL mid-stream and inspects the files.

use egui::{Key, Modifiers, Vec2};
use egui_kittest::Harness;
use kuchipaku_viewer::playback::{Playback, SystemTime};
use kuchipaku_viewer::project::{self, Project};
use kuchipaku_viewer::{AppConfig, ViewerApp};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const CHILD_ENV: &str = "KUCHIPAKU_CRASH_CHILD";
const INTERVAL_S: f64 = 0.5;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn key_time(i: usize) -> f64 {
    0.05 + i as f64 * 0.02
}

#[test]
#[ignore = "run by sigkill_loses_at_most_the_autosave_interval as a child process"]
fn crash_child() {
    let Some(path) = std::env::var_os(CHILD_ENV).map(PathBuf::from) else {
        return;
    };
    let config = AppConfig {
        path: Some(path.clone()),
        config_dir: path.with_file_name("config"),
        playback: Playback::silent(Box::new(SystemTime::default()), "test"),
        clock: Box::new(SystemTime::default()),
    };
    let app = ViewerApp::new(config, None);
    let mut h = Harness::builder()
        .with_size(Vec2::new(1280.0, 720.0))
        .build_ui_state(|ui, app: &mut ViewerApp| app.ui(ui), app);
    h.run_steps(2);
    for i in 0..10_000 {
        h.state_mut().seek(key_time(i));
        h.key_press(Key::I);
        h.step();
        if i % 25 == 24 {
            h.key_press_modifiers(Modifiers::COMMAND, Key::S);
            h.step();
        }
        println!("edit {i}");
        std::thread::sleep(Duration::from_millis(15));
        h.step();
    }
}

#[test]
fn sigkill_loses_at_most_the_autosave_interval() {
    let dir = tempfile::tempdir().expect("tempdir");
    for f in [
        "spk1_s01.wav",
        "spk1_s01.julius.lab",
        "ict_face_arkit.mapping.json",
    ] {
        std::fs::copy(data(f), dir.path().join(f)).expect("copy");
    }
    let path = dir.path().join("crash.kuchipaku.json");
    let mut p = Project {
        audio: Some(dir.path().join("spk1_s01.wav")),
        alignment: Some(dir.path().join("spk1_s01.julius.lab")),
        mapping: Some(dir.path().join("ict_face_arkit.mapping.json")),
        ..Project::default()
    };
    p.settings.autosave_interval_s = INTERVAL_S;
    p.settings.snap_to_frames = false;
    p.save(&path).expect("save");

    let exe = std::env::current_exe().expect("test binary");
    let mut child = Command::new(exe)
        .args([
            "--exact",
            "crash_child",
            "--ignored",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ENV, &path)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn child");
    let stdout = child.stdout.take().expect("stdout");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if let Some(n) = line
                .strip_prefix("edit ")
                .and_then(|n| n.trim().parse::<usize>().ok())
                && tx.send((n, Instant::now())).is_err()
            {
                break;
            }
        }
    });
    // Let it make ~80 edits (a few saves among them), then kill it right after one.
    let mut edits: Vec<(usize, Instant)> = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(120);
    while edits.len() < 80 && Instant::now() < deadline {
        if let Ok(e) = rx.recv_timeout(Duration::from_secs(5)) {
            edits.push(e);
        }
    }
    child.kill().expect("SIGKILL");
    let killed = Instant::now();
    let _ = child.wait();
    assert!(
        edits.len() >= 40,
        "the child made only {} edits",
        edits.len()
    );

    // The project file is whole (atomic saves), whatever instant the kill hit.
    let saved = Project::load(&path).expect("the saved project must never be corrupt");
    let rec = project::recovery_path(&path);
    let recovered = if rec.exists() {
        let text = std::fs::read_to_string(&rec).expect("read recovery");
        Some(Project::from_json(&text, &path).expect("the recovery file must never be corrupt"))
    } else {
        None
    };
    // Newest state on disk: the recovery file when it holds more, else the project.
    let best = match &recovered {
        Some(r) if r.scene.gamma.keys.len() >= saved.scene.gamma.keys.len() => r,
        _ => &saved,
    };
    let slack = Duration::from_secs_f64(INTERVAL_S + 0.25);
    let must_have: Vec<usize> = edits
        .iter()
        .filter(|(_, at)| killed.duration_since(*at) > slack)
        .map(|(n, _)| *n)
        .collect();
    assert!(!must_have.is_empty());
    for n in &must_have {
        let t = key_time(*n);
        assert!(
            best.scene.gamma.keys.iter().any(|k| (k.t - t).abs() < 1e-6),
            "edit {n} (key at {t} s) was made more than {INTERVAL_S} s before the kill but is lost; \
             {} keys on disk, {} edits",
            best.scene.gamma.keys.len(),
            edits.len()
        );
    }
    let lost = edits.len() - best.scene.gamma.keys.len().min(edits.len());
    println!(
        "killed after {} edits: {} on disk, {} lost (all within the last {INTERVAL_S} s)",
        edits.len(),
        best.scene.gamma.keys.len(),
        lost
    );
}
