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
        let src = std::fs::read_to_string(&f).unwrap();
        let expect = src
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{} lacks an `# expect:` line", f.display()));
        let name = format!(
            "tests/data/fail/{}",
            f.file_name().unwrap().to_string_lossy()
        );
        match touchdown_derive::render(&name, &src) {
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

#[test]
fn mutated_specs_never_panic() {
    // Deterministic random edits of a real spec: every result is a model
    // or an error, never a panic.
    let base = include_str!("../../model-spec/gymnast.toml");
    let mut rng = crate::ne::Rng(0xC0FFEE);
    let alphabet: Vec<char> = "\"=[]{}.,-+*/^()0123456789 abcmkgsN#\n_".chars().collect();
    for case in 0..1500 {
        let mut chars: Vec<char> = base.chars().collect();
        for _ in 0..1 + (rng.next() * 4.0) as usize {
            let i = (rng.next() * chars.len() as f64) as usize;
            match (rng.next() * 3.0) as u32 {
                0 => {
                    chars.remove(i.min(chars.len() - 1));
                }
                1 => chars.insert(i, alphabet[(rng.next() * alphabet.len() as f64) as usize]),
                _ => {
                    let last = chars.len() - 1;
                    let j = (rng.next() * chars.len() as f64) as usize;
                    chars.swap(i.min(last), j.min(last));
                }
            }
        }
        let src: String = chars.into_iter().collect();
        let r = std::panic::catch_unwind(|| {
            touchdown_derive::render("m.toml", &src).map(|g| g.stats.ops)
        });
        assert!(r.is_ok(), "case {case} panicked on:\n{src}");
    }
}
