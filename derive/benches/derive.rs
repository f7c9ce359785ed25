//! Derivation speed: `cargo bench -p touchdown-derive`.
//!
//! - `gymnast_derive`: parse + Lagrange equations + closed-form unknowns;
//! - `gymnast_derive_cse`: + code generation up to CSE (operation counts);
//! - `gymnast_codegen`: + the formatted Rust and audit text;
//! - `chain_derive/N`, `chain_codegen/N`: serial chains of N segments;
//! - `chain_scale_derive/N`, `chain_scale_render/N`: the same for N = 50,
//!   100, 200 (aggregated form, compact audit), 10 samples each;
//! - `generate_process`: the whole `touchdown-derive generate` process.

use divan::black_box;

fn main() {
    divan::main();
}

const GYMNAST: &str = include_str!("../../model-spec/gymnast.toml");

#[divan::bench]
fn gymnast_derive() -> usize {
    let m = touchdown_derive::parse("model-spec/gymnast.toml", black_box(GYMNAST)).unwrap();
    touchdown_derive::derive(&m).unwrap().solution.len()
}

#[divan::bench]
fn gymnast_derive_cse() -> usize {
    let m = touchdown_derive::parse("model-spec/gymnast.toml", black_box(GYMNAST)).unwrap();
    let eq = touchdown_derive::derive(&m).unwrap();
    touchdown_derive::code_stats(&eq).ops
}

#[divan::bench]
fn gymnast_codegen() -> usize {
    let g = touchdown_derive::render("model-spec/gymnast.toml", black_box(GYMNAST)).unwrap();
    g.rust.len() + g.audit.len()
}

/// A serial chain of `n` upright segments standing on its base point.
fn chain(n: usize) -> String {
    touchdown_derive::chain_spec(n)
}

#[divan::bench(args = [3, 5, 8, 12, 20])]
fn chain_derive(bencher: divan::Bencher, n: usize) {
    let spec = chain(n);
    bencher.bench(|| {
        let m = touchdown_derive::parse("chain.toml", black_box(&spec)).unwrap();
        touchdown_derive::derive(&m).unwrap().solution.len()
    });
}

#[divan::bench(args = [3, 5, 8, 12, 20])]
fn chain_codegen(bencher: divan::Bencher, n: usize) {
    let spec = chain(n);
    bencher.bench(|| {
        touchdown_derive::render("chain.toml", black_box(&spec))
            .unwrap()
            .stats
            .ops
    });
}

#[divan::bench(sample_count = 20, sample_size = 1)]
fn generate_process() {
    let dir = std::env::temp_dir().join(format!("touchdown-derive-bench-{}", std::process::id()));
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_touchdown-derive"))
        .args(["generate", "model-spec/gymnast.toml", "--out"])
        .arg(&dir)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
}

#[divan::bench(args = [50, 100, 200], sample_count = 10, sample_size = 1)]
fn chain_scale_derive(bencher: divan::Bencher, n: usize) {
    let spec = chain(n);
    bencher.bench(|| {
        let m = touchdown_derive::parse("chain.toml", black_box(&spec)).unwrap();
        touchdown_derive::derive(&m).unwrap().solution.len()
    });
}

#[divan::bench(args = [50, 100, 200], sample_count = 10, sample_size = 1)]
fn chain_scale_render(bencher: divan::Bencher, n: usize) {
    let spec = chain(n);
    bencher.bench(|| {
        let g = touchdown_derive::render("chain.toml", black_box(&spec)).unwrap();
        g.rust.len() + g.audit.len()
    });
}
