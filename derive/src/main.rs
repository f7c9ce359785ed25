//! `touchdown-derive`: the command line of the derivation step.
//!
//! ```text
//! touchdown-derive audit SPEC                         print the audit of one spec
//! touchdown-derive generate SPEC --out DIR            write DIR/NAME.rs and DIR/NAME.md
//! touchdown-derive generate-all [--specs D] [--out D] every spec (default model-spec → generated)
//! touchdown-derive check [--specs D] [--out D]        exit 1 when the generated files are stale
//! ```
//! Exit codes: 0 success, 1 stale files (check), 2 bad input or usage.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use touchdown_derive::{generate, generate_dir, render_path, Check, GenerateError};

/// Derives the exact planar Lagrange equations of a body spec, solves them
/// for the ground reaction and the joint moments, and generates `no_std`
/// Rust and an audit of every step.
///
/// Exit codes: 0 success, 1 stale generated files (`check`), 2 bad input
/// or usage (the message names the file, line and column).
#[derive(Parser, Debug)]
#[command(name = "touchdown-derive", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Print the audit of one spec to stdout: Markdown with LaTeX, every
    /// step from T and V to the closed-form unknowns and the dimension
    /// checks (what `generated/NAME.md` holds).
    Audit {
        /// The spec file (TOML, see docs/spec-format.md).
        spec: PathBuf,
    },
    /// Write DIR/NAME.rs (the generated module) and DIR/NAME.md (its audit)
    /// of one spec, each only when its contents change.
    Generate {
        /// The spec file (TOML, see docs/spec-format.md).
        spec: PathBuf,
        /// Output directory (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Generate every *.toml of a directory, and remove generated files
    /// whose spec is gone. With the defaults this refreshes `generated/`.
    GenerateAll {
        /// Directory of the specs.
        #[arg(long, value_name = "DIR", default_value = "model-spec")]
        specs: PathBuf,
        /// Output directory.
        #[arg(long, value_name = "DIR", default_value = "generated")]
        out: PathBuf,
    },
    /// Write nothing; exit 1 and name the stale files and the command that
    /// refreshes them when DIR does not hold what `generate-all` would write.
    Check {
        /// Directory of the specs.
        #[arg(long, value_name = "DIR", default_value = "model-spec")]
        specs: PathBuf,
        /// Directory of the generated files.
        #[arg(long, value_name = "DIR", default_value = "generated")]
        out: PathBuf,
    },
}

/// Writes to stdout; a closed pipe (`… | head`) just ends the output.
fn emit(text: &str) {
    use std::io::Write;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}

/// Prints an error on stderr as clap prints its own: every line of it
/// (one per error of a spec) starting with `error: `.
fn report(msg: impl std::fmt::Display) {
    for line in msg.to_string().lines() {
        if line.starts_with("error: ") {
            eprintln!("{line}");
        } else {
            eprintln!("error: {line}");
        }
    }
}

fn fail(msg: impl std::fmt::Display) -> ExitCode {
    report(msg);
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version print to stdout and exit 0; usage
            // errors go to stderr with exit code 2.
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let root = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
    let result = match cli.cmd {
        Cmd::Audit { spec } => {
            render_path(&spec.display().to_string(), &spec).map(|g| emit(&g.audit))
        }
        Cmd::Generate { spec, out } => generate(&spec, &root, &out, Check::No).map(|g| {
            emit(&format!(
                "wrote {}/{}.rs and .md ({} operations)\n",
                out.display(),
                g.name,
                g.stats.ops
            ));
        }),
        Cmd::GenerateAll { specs, out } => generate_dir(&specs, &root, &out, Check::No).map(|gs| {
            for g in gs {
                emit(&format!(
                    "{} → {}/{}.rs, .md ({} operations)\n",
                    g.spec,
                    out.display(),
                    g.name,
                    g.stats.ops
                ));
            }
        }),
        Cmd::Check { specs, out } => match generate_dir(&specs, &root, &out, Check::Yes) {
            Ok(gs) => {
                emit(&format!(
                    "{} model(s) fresh in {}\n",
                    gs.len(),
                    out.display()
                ));
                Ok(())
            }
            Err(e @ GenerateError::Stale { .. }) => {
                report(e);
                return ExitCode::from(1);
            }
            Err(e) => Err(e),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(e),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_command_line_is_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }
}
