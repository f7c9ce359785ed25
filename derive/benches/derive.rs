//! Derivation speed: `cargo bench -p touchdown-derive`.
//!
//! - `gymnast_derive`: parse + Lagrange equations + closed-form unknowns;
//! - `gymnast_derive_cse`: + code generation up to CSE (operation counts);
//! - `gymnast_codegen`: + the formatted Rust and audit text;
//! - `chain_derive/N`: serial chains of N segments;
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
pub fn chain(n: usize) -> String {
    let mut s = String::from("[model]\nname = \"chain\"\nsource = \"bench\"\ngravity = \"9.81 m/s^2\"\n[base]\nname = \"b\"\nx = \"X\"\ny = \"Y\"\n");
    for i in 0..n {
        let parent = if i == 0 {
            "b".to_string()
        } else {
            format!("s{}", i - 1)
        };
        s.push_str(&format!(
            "[[segment]]\nname = \"s{i}\"\nparent = \"{parent}\"\ndirection = \"up\"\nangle = \"q{i}\"\nmass = \"{}.5 kg\"\nlength = \"0.{} m\"\ncom = \"0.2 m\"\ninertia = \"0.0{} kg m^2\"\n",
            1 + i % 3,
            4 + i % 5,
            1 + i % 7
        ));
        if i > 0 {
            s.push_str(&format!(
                "joint = {{ name = \"j{i}\", moment = \"m{i}\" }}\n"
            ));
        }
    }
    s.push_str("[[contact]]\nsegment = \"s0\"\nat = \"0 m\"\nforce_x = \"Rx\"\nforce_y = \"Ry\"\nmoment = \"Mg\"\n");
    s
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
