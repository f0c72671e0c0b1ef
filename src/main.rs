//! The `kuchipaku` command line. Each subcommand lives in `cli/<name>.rs`.

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    cli::quiet_headless_gpu();
    let args = cli::Cli::parse();
    cli::init_logger(args.verbose);
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("kuchipaku: {e}");
            ExitCode::from(2)
        }
    }
}
