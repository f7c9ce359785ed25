//! The derive command line: exit codes and outputs.

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let out = Command::new(env!("CARGO_BIN_EXE_touchdown-derive"))
        .args(args)
        .current_dir(root)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn audit_prints_every_step_with_units() {
    let (code, out, _) = run(&["audit", "model-spec/gymnast.toml"]);
    assert_eq!(code, 0);
    for needle in [
        "## Lagrange equations (2)",
        "\\frac{\\partial L}",
        "## Closed-form unknowns",
        "## Mass coefficients",
        "[\\mathrm{N\\cdot m}]",
        "## Dimension checks",
        "✓ kinetic energy T [N·m]",
    ] {
        assert!(out.contains(needle), "audit lacks {needle}");
    }
}

#[test]
fn a_bad_spec_exits_2_with_file_line_column() {
    let (code, _, err) = run(&["audit", "tests/data/fail/zero-mass.toml"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("tests/data/fail/zero-mass.toml:17:8: segment \"a\": mass must be > 0 kg"),
        "{err}"
    );
    assert!(err.contains("found 1 error"));
}

#[test]
fn generate_writes_both_files_and_check_sees_staleness() {
    let dir = std::env::temp_dir().join(format!("touchdown-derive-test-{}", std::process::id()));
    let d = dir.to_string_lossy().to_string();
    let (code, out, err) = run(&["generate", "model-spec/single-rod.toml", "--out", &d]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("single_rod"));
    assert!(dir.join("single_rod.rs").exists() && dir.join("single_rod.md").exists());
    // A hand edit is caught by check.
    let specs_dir = dir.join("specs");
    std::fs::create_dir_all(&specs_dir).unwrap();
    let spec = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../model-spec/single-rod.toml"
    ))
    .unwrap();
    std::fs::write(specs_dir.join("single-rod.toml"), spec).unwrap();
    let s = specs_dir.to_string_lossy().to_string();
    let (code, _, _) = run(&["generate-all", "--specs", &s, "--out", &d]);
    assert_eq!(code, 0);
    let (code, _, _) = run(&["check", "--specs", &s, "--out", &d]);
    assert_eq!(code, 0);
    let p = dir.join("single_rod.rs");
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, text.replace("pub const", "pub  const")).unwrap();
    let (code, _, err) = run(&["check", "--specs", &s, "--out", &d]);
    assert_eq!(code, 1);
    assert!(
        err.contains("stale") && err.contains("cargo run -p touchdown-derive -- generate-all"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(run(&[]).0, 2);
    assert_eq!(run(&["generate", "model-spec/gymnast.toml"]).0, 2);
    assert_eq!(run(&["audit", "no/such/file.toml"]).0, 2);
    let (code, out, err) = run(&["generate-all", "--frobnicate"]);
    assert_eq!(code, 2);
    assert!(out.is_empty() && err.contains("--frobnicate"), "{err}");
}

#[test]
fn help_goes_to_stdout_with_exit_0_and_documents_every_option() {
    let (code, out, err) = run(&["--help"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
    for needle in ["audit", "generate", "generate-all", "check", "Exit codes"] {
        assert!(out.contains(needle), "--help lacks {needle}: {out}");
    }
    for (cmd, needles) in [
        (
            "generate",
            &["<SPEC>", "--out <DIR>", "Output directory"][..],
        ),
        (
            "generate-all",
            &[
                "--specs <DIR>",
                "[default: model-spec]",
                "[default: generated]",
            ][..],
        ),
        ("check", &["--specs <DIR>", "exit 1"][..]),
    ] {
        let (code, out, _) = run(&[cmd, "--help"]);
        assert_eq!(code, 0);
        for n in needles {
            assert!(out.contains(n), "{cmd} --help lacks {n}: {out}");
        }
    }
}

#[test]
fn a_spec_beyond_the_segment_limit_exits_2_with_its_position() {
    let dir = std::env::temp_dir().join(format!("touchdown-derive-limit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("chain.toml");
    let n = touchdown_derive::MAX_SEGMENTS + 1;
    std::fs::write(&spec, touchdown_derive::chain_spec(n)).unwrap();
    let (code, out, err) = run(&["audit", &spec.to_string_lossy()]);
    assert_eq!(code, 2);
    assert!(out.is_empty());
    assert!(
        err.contains(&format!(
            // Ten lines a segment after an eight-line head (the bench chain).
            "chain.toml:{}:1: the model has {n} segments; at most {} are supported",
            10 * (n - 1) + 8,
            n - 1
        )),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_file_beyond_1_mib_or_not_utf8_exits_2_naming_the_place() {
    // 20 MiB: refused after reading 1 MiB + 1 byte (it was read and parsed whole).
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("huge-spec.toml");
    std::fs::write(&path, vec![b'#'; 20 << 20]).unwrap();
    let p = path.to_string_lossy().to_string();
    let (code, _, err) = run(&["audit", &p]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!(
            "{p}:1:1: the spec is 20971520 bytes; at most 1048576 bytes (1 MiB) are read"
        )),
        "{err}"
    );
    let _ = std::fs::remove_file(&path);
    let (code, _, err) = run(&["audit", "tests/data/fail/non-utf8.toml"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("tests/data/fail/non-utf8.toml:4:14: invalid UTF-8 (byte 0xE9)"),
        "{err}"
    );
}

/// A spec whose contacts are all load contacts has no closed form; its code
/// is still generated (the equations of motion), not a panic. Made from
/// `gymnast-rich.toml` without its reaction contact and `[landing]`.
#[test]
fn a_spec_with_load_contacts_only_is_generated() {
    let rich = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../model-spec/gymnast-rich.toml"
    ))
    .unwrap();
    let head = rich.find("[[contact]]").unwrap();
    let next = head + 1 + rich[head + 1..].find("[[contact]]").unwrap();
    let landing = rich.find("[landing]").unwrap();
    let spec = format!("{}{}", &rich[..head], &rich[next..landing]);
    assert!(!spec.contains("R_y") && spec.contains("heel"), "{spec}");
    let dir = std::env::temp_dir().join(format!("touchdown-derive-loads-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("loads-only.toml");
    std::fs::write(&path, spec).unwrap();
    let d = dir.join("out").to_string_lossy().to_string();
    let (code, _, err) = run(&["generate", &path.to_string_lossy(), "--out", &d]);
    assert_eq!(code, 0, "{err}");
    let code_text = std::fs::read_to_string(dir.join("out/gymnast_rich.rs")).unwrap();
    assert!(code_text.contains("CLOSED_FORM") && code_text.contains("= None;"));
    assert!(code_text.contains("pub fn forward_dynamics"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every line of an error starts with `error: `, as clap's own do, and a
/// FIFO or a device is refused unread (a FIFO would block the open).
#[test]
fn errors_start_with_error_and_special_files_are_refused_unread() {
    let (code, _, err) = run(&["audit", "tests/data/fail/zero-mass.toml"]);
    assert_eq!(code, 2);
    assert!(err.lines().all(|l| l.starts_with("error: ")), "{err}");
    let (code, _, err) = run(&["audit", "no-such-spec.toml"]);
    assert_eq!(code, 2);
    assert!(err.starts_with("error: no-such-spec.toml: "), "{err}");
    let (code, _, err) = run(&["audit", "/dev/zero"]);
    assert_eq!(code, 2);
    assert!(err.contains("/dev/zero: is not a regular file"), "{err}");
    let fifo = std::env::temp_dir().join(format!("touchdown-derive-fifo-{}", std::process::id()));
    if Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        let (code, _, err) = run(&["audit", &fifo.to_string_lossy()]);
        let _ = std::fs::remove_file(&fifo);
        assert_eq!(code, 2);
        assert!(err.contains("is not a regular file (a FIFO"), "{err}");
    }
}
