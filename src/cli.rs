//! Command-line definitions: flags here are part of kuchipaku's stable interface (scripts and
//! tests use them), so they only ever gain options.

mod align;
mod analyze;
mod calibrate;
mod error;
mod export;
mod face;
mod formants;
mod julius_prep;
mod live;
mod phones;
mod render;
mod viewer;

pub use error::CliError;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "kuchipaku",
    version,
    about = "口パク: speech → facial animation for 3D characters",
    long_about = "kuchipaku turns recorded speech into mouth-shape weights per animation frame \
(vowels a i u e o from formants, lip closures from audio or alignment files), composes them with \
the artist's curves on a glTF face, and renders, exports or edits the result.",
    after_help = "Example:\n  kuchipaku analyze assets/sample/spk1_s01.wav --fps 30 -o line.json\n  \
kuchipaku align line.wav line.txt -o line.lab\n  \
kuchipaku render --face assets/face/ict_face_arkit.glb --track line.json --frame 12 -o f.png"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// More messages on stderr: -v for progress notes, -vv for debugging detail. Warnings are
    /// always shown; `RUST_LOG` (e.g. `RUST_LOG=kuchipaku_analysis=debug`) overrides this.
    #[arg(short = 'v', long = "verbose", action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
}

/// Keeps headless runs quiet: without `XDG_RUNTIME_DIR` there is no Wayland session, yet Mesa's
/// Vulkan device-select layer still looks for one and prints `error: XDG_RUNTIME_DIR is invalid
/// or not set in the environment.` (twice) when wgpu opens Vulkan. `NODEVICE_SELECT=1` turns
/// that layer off there (it only picks among several GPUs by the Wayland/X session's one).
/// Call first thing in `main`, before any thread starts.
#[allow(unsafe_code)]
pub fn quiet_headless_gpu() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none()
        && std::env::var_os("NODEVICE_SELECT").is_none()
    {
        // SAFETY: called at the start of `main`, while the process has a single thread, so no
        // other thread reads or writes the environment concurrently.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
}

/// Sends the crates' `log` messages to stderr: warnings and errors by default, more with `-v`
/// (info) and `-vv` (debug), or whatever `RUST_LOG` says when it is set. Each message is one
/// line, `kuchipaku: warning: …`.
pub fn init_logger(verbose: u8) {
    let level = match verbose {
        0 => log::LevelFilter::Warn,
        1 => log::LevelFilter::Info,
        2 => log::LevelFilter::Debug,
        _ => log::LevelFilter::Trace,
    };
    let mut b = env_logger::Builder::new();
    // wgpu and naga warn about the environment (a debug build asks for Vulkan validation layers
    // that are not installed, extensions a driver lacks), not about the user's files: only their
    // errors show unless -vv or RUST_LOG asks for more.
    let gpu = if verbose >= 2 {
        level
    } else {
        log::LevelFilter::Error
    };
    b.filter_level(level)
        .filter_module("wgpu", gpu)
        .filter_module("wgpu_core", gpu)
        .filter_module("wgpu_hal", gpu)
        .filter_module("naga", gpu)
        // symphonia logs its probing of a file at error level; kuchipaku reports the file's
        // problem itself, in one line.
        .filter_module(
            "symphonia",
            if verbose >= 2 {
                level
            } else {
                log::LevelFilter::Off
            },
        )
        .format(|f, r| {
            use std::io::Write;
            let level = match r.level() {
                log::Level::Error => "error",
                log::Level::Warn => "warning",
                log::Level::Info => "note",
                log::Level::Debug => "debug",
                log::Level::Trace => "trace",
            };
            writeln!(f, "kuchipaku: {level}: {}", r.args())
        });
    if let Ok(spec) = std::env::var("RUST_LOG") {
        b.parse_filters(&spec);
    }
    // Only fails when a logger is already installed (never here).
    let _ = b.try_init();
}

#[derive(Debug, Subcommand)]
pub enum Command {
    Analyze(analyze::Args),
    Align(align::Args),
    Calibrate(calibrate::Args),
    Formants(formants::Args),
    Render(render::Args),
    Export(export::Args),
    Phones(phones::Args),
    #[command(name = "julius-prep")]
    JuliusPrep(julius_prep::Args),
    Live(live::Args),
    Viewer(viewer::Args),
}

pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Analyze(a) => analyze::run(a),
        Command::Align(a) => align::run(a),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Formants(a) => formants::run(a),
        Command::Render(a) => render::run(a),
        Command::Export(a) => export::run(a),
        Command::Phones(a) => phones::run(a),
        Command::JuliusPrep(a) => julius_prep::run(a),
        Command::Live(a) => live::run(a),
        Command::Viewer(a) => viewer::run(a),
    }
}
