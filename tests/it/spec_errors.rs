//! Every malformed spec under tests/data/fail/ must be rejected with the
//! message its first line states (`# expect: …`). Adding a case is adding a
//! file.

use std::path::Path;

#[test]
fn malformed_specs_give_their_stated_errors() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fail");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 20, "only {} failing specs", files.len());
    for f in files {
        // Bytes, not text: some cases are not UTF-8 past their first line.
        let src = std::fs::read(&f).unwrap();
        let first = src.split(|&b| b == b'\n').next().unwrap_or_default();
        let expect = std::str::from_utf8(first)
            .ok()
            .and_then(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{} lacks an `# expect:` line", f.display()));
        let name = format!(
            "tests/data/fail/{}",
            f.file_name().unwrap().to_string_lossy()
        );
        match touchdown_derive::render_bytes(&name, &src) {
            Ok(_) => panic!("{name} was accepted"),
            Err(e) => {
                let text = e.to_string();
                assert!(
                    text.contains(expect),
                    "{name}:\n  expected: {expect}\n  got:      {text}"
                );
            }
        }
    }
}

#[test]
fn a_good_spec_with_parts_combines_them_exactly() {
    // Two point masses 1 kg at 0 m and 3 kg at 1 m: com 0.75 m,
    // inertia 1·0.75² + 3·0.25² = 0.75 kg·m².
    let src = r#"
[model]
name = "parts"
source = "test"
gravity = "9.81 m/s^2"
[base]
name = "b"
x = "X"
y = "Y"
[[segment]]
name = "rod"
parent = "b"
direction = "up"
angle = "q"
length = "1 m"
[[segment.part]]
name = "p"
mass = "1 kg"
com = "0 m"
inertia = "0 kg m^2"
[[segment.part]]
name = "r"
mass = "3 kg"
com = "1 m"
inertia = "0 kg m^2"
[[contact]]
segment = "rod"
at = "0 m"
force_x = "Rx"
force_y = "Ry"
moment = "Mg"
"#;
    let m = touchdown_derive::parse("parts.toml", src).unwrap();
    let s = &m.segments[0];
    assert_eq!(s.mass, touchdown_derive::Rational::int(4));
    assert_eq!(s.com, touchdown_derive::Rational::new(3, 4).unwrap());
    assert_eq!(s.inertia, touchdown_derive::Rational::new(3, 4).unwrap());
}

// The mutation test of the derivation (no panic, no hang on any input) is
// `derive/tests/fuzz.rs`.
