//! The code layout ARCHITECTURE.md promises: no Rust file over 800 lines without its reason at
//! the top (`Over 800 lines on purpose: …` in its first lines), and the viewer's `app.rs`, the
//! window's state and layout, under 400 (its rooms live in `app/`).

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name();
        if p.is_dir() {
            // Build outputs and vendored trees are not ours.
            if name != "target" && name != ".git" && name != "node_modules" {
                rust_files(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn lines(p: &Path) -> Vec<String> {
    std::fs::read_to_string(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn long_files_say_why_and_the_viewer_app_stays_small() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for d in ["crates", "src", "tests", "examples", "fuzz"] {
        rust_files(&root.join(d), &mut files);
    }
    assert!(files.len() > 50, "found only {} Rust files", files.len());
    let unexplained: Vec<String> = files
        .iter()
        .filter_map(|p| {
            let l = lines(p);
            let why = l
                .iter()
                .take(12)
                .any(|s| s.contains("Over 800 lines on purpose"));
            (l.len() > 800 && !why).then(|| format!("{} ({} lines)", p.display(), l.len()))
        })
        .collect();
    assert!(
        unexplained.is_empty(),
        "over 800 lines without a reason at the top: {unexplained:?}"
    );
    let app = lines(&root.join("crates/viewer/src/app.rs")).len();
    assert!(app < 400, "crates/viewer/src/app.rs has {app} lines");
}
