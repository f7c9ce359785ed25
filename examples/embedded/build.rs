//! Generates the gymnast model into `OUT_DIR`, as any downstream crate
//! would for its own spec (see the README, "Using the generated code in
//! another crate").

fn main() {
    let built = touchdown_derive::Builder::new()
        .spec("../../model-spec/gymnast.toml")
        .compile();
    if let Err(e) = built {
        // One readable error instead of a panic backtrace.
        for line in e.to_string().lines() {
            println!("cargo:warning={line}");
        }
        std::process::exit(1);
    }
}
