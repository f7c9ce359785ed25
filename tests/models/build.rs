//! Generates every spec of `tests/data/specs/` into `OUT_DIR`, as a
//! downstream crate would (the README, "Using the generated code in
//! another crate").

fn main() {
    let built = touchdown_derive::Builder::new()
        .spec_dir("../data/specs")
        .compile();
    if let Err(e) = built {
        for line in e.to_string().lines() {
            println!("cargo:warning={line}");
        }
        std::process::exit(1);
    }
}
