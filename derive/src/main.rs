//! `touchdown-derive`: the command line of the derivation step.
//!
//! ```text
//! touchdown-derive audit SPEC                         print the audit of one spec
//! touchdown-derive generate SPEC --out DIR            write DIR/NAME.rs and DIR/NAME.md
//! touchdown-derive generate-all [--specs D] [--out D] every spec (default model-spec → generated)
//! touchdown-derive check [--specs D] [--out D]        exit 1 when the generated files are stale
//! ```
//! Exit codes: 0 success, 1 stale files (check), 2 bad input or usage.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use touchdown_derive::{generate, generate_dir, render_path, Check, GenerateError};

const USAGE: &str = "usage:
  touchdown-derive audit SPEC
  touchdown-derive generate SPEC --out DIR
  touchdown-derive generate-all [--specs DIR] [--out DIR]
  touchdown-derive check [--specs DIR] [--out DIR]";

/// Writes to stdout; a closed pipe (`… | head`) just ends the output.
fn emit(text: &str) {
    use std::io::Write;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}

fn fail(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("{msg}");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(cmd) = args.first().map(String::as_str) else {
        return fail(USAGE);
    };
    let mut positional = Vec::new();
    let mut out: Option<PathBuf> = None;
    let mut specs: Option<PathBuf> = None;
    let mut it = args[1..].iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" | "--specs" => {
                let Some(v) = it.next() else {
                    return fail(format!("{a} needs a directory\n{USAGE}"));
                };
                if a == "--out" {
                    out = Some(v.into());
                } else {
                    specs = Some(v.into());
                }
            }
            "-h" | "--help" => {
                emit(&format!("{USAGE}\n"));
                return ExitCode::SUCCESS;
            }
            s if s.starts_with('-') => return fail(format!("unknown option {s}\n{USAGE}")),
            s => positional.push(s.to_string()),
        }
    }
    let root = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
    let specs = specs.unwrap_or_else(|| "model-spec".into());
    let result = match (cmd, positional.as_slice()) {
        ("audit", [spec]) => render_path(spec, Path::new(spec)).map(|g| emit(&g.audit)),
        ("generate", [spec]) => match &out {
            Some(out) => generate(Path::new(spec), &root, out, Check::No).map(|g| {
                emit(&format!(
                    "wrote {}/{}.rs and .md ({} operations)\n",
                    out.display(),
                    g.name,
                    g.stats.ops
                ));
            }),
            None => return fail(format!("generate needs --out DIR\n{USAGE}")),
        },
        ("generate-all", []) => {
            let out = out.unwrap_or_else(|| "generated".into());
            generate_dir(&specs, &root, &out, Check::No).map(|gs| {
                for g in gs {
                    emit(&format!(
                        "{} → {}/{}.rs, .md ({} operations)\n",
                        g.spec,
                        out.display(),
                        g.name,
                        g.stats.ops
                    ));
                }
            })
        }
        ("check", []) => {
            let out = out.unwrap_or_else(|| "generated".into());
            match generate_dir(&specs, &root, &out, Check::Yes) {
                Ok(gs) => {
                    emit(&format!(
                        "{} model(s) fresh in {}\n",
                        gs.len(),
                        out.display()
                    ));
                    Ok(())
                }
                Err(e @ GenerateError::Stale { .. }) => {
                    eprintln!("{e}");
                    return ExitCode::from(1);
                }
                Err(e) => Err(e),
            }
        }
        _ => return fail(USAGE),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(e),
    }
}
