//! The `touchdown` binary: see `touchdown --help`.

use clap::Parser;
use std::io::Write;
use std::process::ExitCode;
use touchdown::cli::{json_error, Cli};

/// Prints an error on stderr, as JSON under `--json`, and returns its code.
fn fail(message: &str, code: u8, json: bool) -> ExitCode {
    if json {
        eprintln!("{}", json_error(message, code));
    } else {
        eprintln!("error: {message}");
    }
    ExitCode::from(code)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help, --version: stdout, exit 0.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // A usage error (exit 2): the command was not parsed, so look
            // for --json among the arguments.
            if std::env::args_os().skip(1).any(|a| a == "--json") {
                let text = e.to_string();
                let first = text.split("\n\n").next().unwrap_or(&text);
                let message = first.trim().trim_start_matches("error: ");
                return fail(message, 2, true);
            }
            let _ = e.print();
            return ExitCode::from(2);
        }
    };
    let json = cli.json();
    match touchdown::cli::run(cli) {
        Ok(text) => {
            // A closed pipe (`touchdown paper | head`) ends the output, not the program with a panic.
            match std::io::stdout().lock().write_all(text.as_bytes()) {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
                    fail(&format!("writing the output: {e}"), 1, json)
                }
                _ => ExitCode::SUCCESS,
            }
        }
        Err(e) => fail(&e.to_string(), e.exit_code(), json),
    }
}
