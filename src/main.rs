//! The `touchdown` binary: see `touchdown --help`.

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = touchdown::cli::Cli::parse();
    match touchdown::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
