//! Prints the spec of the bench chain of N segments (`chain_spec`), for
//! measuring the whole process:
//!
//! ```sh
//! cargo run --release -p touchdown-derive --example chain -- 100 > /tmp/chain100.toml
//! /usr/bin/time -v target/release/touchdown-derive generate /tmp/chain100.toml --out /tmp/out
//! ```

use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let n = std::env::args()
        .nth(1)
        .and_then(|a| a.parse::<usize>().ok());
    let Some(n) = n.filter(|&n| n >= 1) else {
        eprintln!("usage: chain N   (N ≥ 1 segments)");
        return ExitCode::from(2);
    };
    let _ = std::io::stdout()
        .lock()
        .write_all(touchdown_derive::chain_spec(n).as_bytes());
    ExitCode::SUCCESS
}
