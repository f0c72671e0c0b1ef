//! Runs the viewer: `cargo run -p kuchipaku-viewer --example viewer -- [PROJECT|AUDIO] [--exit-after S]`.

fn main() -> std::process::ExitCode {
    let mut opts = kuchipaku_viewer::ViewerOptions::default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "viewer" && opts.path.is_none() {
            // Accept `kuchipaku viewer …`-style arguments.
            continue;
        }
        if a == "--exit-after" {
            match args.next().and_then(|s| s.parse::<f64>().ok()) {
                Some(s) if s > 0.0 => opts.exit_after = Some(s),
                _ => {
                    eprintln!("--exit-after needs a positive number of seconds");
                    return std::process::ExitCode::from(2);
                }
            }
        } else {
            opts.path = Some(a.into());
        }
    }
    match kuchipaku_viewer::run(opts) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("kuchipaku viewer: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
