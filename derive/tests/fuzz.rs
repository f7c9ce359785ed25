//! Structure-aware mutation testing of the whole derivation: every input,
//! however hostile, gives a model and generated code or errors at
//! `file:line:col`, never a panic, and no case takes longer than a bound.
//!
//! The mutations know the spec format: they replace values by deep nesting,
//! huge and tiny numbers, long decimals, huge exponents and overflowing unit
//! exponents (keeping the unit, so that the values reach the derivation and
//! the code generator), insert bytes that are not UTF-8, make the parent
//! graph cyclic, duplicate names or make them collide with derived and
//! generated names, duplicate and drop whole tables, and edit characters.
//!
//! `cargo test` runs a few hundred cases. A longer run:
//!
//! ```sh
//! TOUCHDOWN_FUZZ_CASES=100000 cargo test --release -p touchdown-derive --test fuzz -- --nocapture
//! ```
//!
//! (`TOUCHDOWN_FUZZ_SEED` picks another sequence.) A failing case is
//! written to `target/fuzz-failures/` and named in the failure message.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

const BASES: &[&str] = &[
    include_str!("../../model-spec/gymnast.toml"),
    include_str!("../../model-spec/gymnast-rich.toml"),
    include_str!("../../model-spec/single-rod.toml"),
];

/// xorshift64* (Vigna), seeded.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
}

/// Byte ranges of the contents of the quoted strings `"…"` after `key = `.
fn values(src: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i + 2 < src.len() {
        if src[i] == b'=' && src[i + 1] == b' ' && src[i + 2] == b'"' {
            let start = i + 3;
            if let Some(len) = src[start..].iter().position(|&b| b == b'"' || b == b'\n') {
                out.push((start, start + len));
                i = start + len;
            }
        }
        i += 1;
    }
    out
}

/// A hostile number (the part of a value before its unit).
fn number(r: &mut Rng) -> String {
    // 1 to `max` random digits.
    fn digits(r: &mut Rng, max: usize) -> String {
        let n = 1 + r.below(max);
        (0..n)
            .map(|_| char::from(b'0' + r.below(10) as u8))
            .collect()
    }
    match r.below(16) {
        0 => {
            let k = *r.pick(&[2, 63, 64, 65, 200, 5000]);
            format!("{}{}{}", "(".repeat(k), r.below(9) + 1, ")".repeat(k))
        }
        1 => "(".repeat(*r.pick(&[65, 10_000, 200_000])),
        2 => r
            .pick(&[
                "1e38",
                "170141183460469231731687303715884105727",
                "1e30*1e30",
                "1e20",
                "99999999999999999999999999999999999999",
                "3e38",
                "1e300",
            ])
            .to_string(),
        3 => r
            .pick(&[
                "1e-38",
                "1e-30",
                "1/170141183460469231731687303715884105727",
                "1e-20",
                "0.00000000000000000000000000000000000001",
                "1e-45",
                "0",
            ])
            .to_string(),
        4 => format!("0.{}", digits(r, 80)),
        5 => format!("{}.{}", digits(r, 40), digits(r, 40)),
        6 => r
            .pick(&[
                "1^1000000000",
                "2^127",
                "2^126",
                "1.0000001^100",
                "(1/3)^80",
                "0^0",
                "(0-1)^4000000001",
                "7^99999999999999999999",
                "2^",
            ])
            .to_string(),
        7 => r
            .pick(&[
                "(0-2^126)*2",
                "170141183460469231731687303715884105727+1",
                "0-170141183460469231731687303715884105727-1",
                "1/0",
                "1e-2147483648",
                "1.5e2147483647",
                "1e99999999999",
            ])
            .to_string(),
        8 => format!("{}e{}", 1 + r.below(9), r.below(90) as i64 - 45),
        9 => format!("1/{}", digits(r, 40)),
        10 => format!("{}*{}/{}", digits(r, 20), digits(r, 20), digits(r, 20)),
        11 => {
            let (i, e) = (r.below(10), r.below(40));
            format!("{i}.{}e-{e}", digits(r, 20))
        }
        12 => format!("{}/{}", digits(r, 12), digits(r, 12)),
        _ => {
            let i = r.below(3);
            format!("{i}.{}", digits(r, 6))
        }
    }
}

/// A hostile unit.
fn unit(r: &mut Rng) -> String {
    r.pick(&[
        "m^127*m^127*m^3",
        "kg^-128/kg",
        "m^127/m^-128",
        "s^200",
        "m^-128",
        "kg*m^2",
        "m/s^2",
        "deg",
        "N·m",
        "kg m",
        "m",
        "kg",
        "",
        "m^0",
    ])
    .to_string()
}

/// A name that collides with something: derived parameters, generated
/// code, keywords, another name of the spec.
fn name(r: &mut Rng, src: &str) -> String {
    let existing: Vec<&str> = src
        .lines()
        .filter_map(|l| l.split_once("= \"").map(|(_, v)| v))
        .filter_map(|v| v.split('"').next())
        .filter(|v| !v.is_empty() && !v.contains(' '))
        .collect();
    match r.below(3) {
        0 if !existing.is_empty() => r.pick(&existing).to_string(),
        1 if !existing.is_empty() => {
            let seg = r.pick(&existing);
            format!("{}_{seg}", r.pick(&["m", "L", "c", "I", "a", "d"]))
        }
        _ => r
            .pick(&[
                "g", "t1", "s0", "c3", "q", "qd", "N", "MASS", "e_X_H", "fn", "self", "_x", "2a",
                "é", "",
            ])
            .to_string(),
    }
}

/// `[[segment]]` and `[[contact]]` tables: (start, end) byte ranges.
fn tables(src: &str) -> Vec<(usize, usize)> {
    let starts: Vec<usize> = src
        .match_indices("\n[")
        .map(|(i, _)| i + 1)
        .chain([src.len()])
        .collect();
    starts
        .windows(2)
        .filter(|w| {
            src[w[0]..].starts_with("[[segment]]") || src[w[0]..].starts_with("[[contact]]")
        })
        .map(|w| (w[0], w[1]))
        .collect()
}

fn mutate(r: &mut Rng, base: &str) -> Vec<u8> {
    let mut src: Vec<u8> = base.as_bytes().to_vec();
    // Half the cases get one mutation, so that many reach the derivation.
    let edits = if r.chance(50) { 1 } else { 2 + r.below(3) };
    for _ in 0..edits {
        let text = String::from_utf8_lossy(&src).into_owned();
        // Byte offsets into `text` are offsets into `src` only for UTF-8.
        let exact = text.len() == src.len();
        match r.below(12) {
            // A value: a hostile number with its own unit (so that it goes
            // on into the derivation), or with a hostile unit.
            0..=3 => {
                let vs = values(&src);
                if vs.is_empty() {
                    continue;
                }
                let (a, b) = *r.pick(&vs);
                let old = String::from_utf8_lossy(&src[a..b]).into_owned();
                let old_unit = old.split_once(' ').map(|(_, u)| u.to_string());
                let u = match old_unit {
                    Some(u) if r.chance(75) => u,
                    _ => unit(r),
                };
                let v = format!("{} {u}", number(r));
                src.splice(a..b, v.into_bytes());
            }
            // A name: collisions and reserved names.
            4 => {
                let vs: Vec<(usize, usize)> = values(&src)
                    .into_iter()
                    .filter(|&(a, b)| !src[a..b].contains(&b' '))
                    .collect();
                if vs.is_empty() {
                    continue;
                }
                let (a, b) = *r.pick(&vs);
                let n = name(r, &text);
                src.splice(a..b, n.into_bytes());
            }
            // A parent: cycles and self-parents.
            5 if exact => {
                let parents: Vec<usize> = text
                    .match_indices("parent = \"")
                    .map(|(i, _)| i + 10)
                    .collect();
                let names: Vec<&str> = text
                    .lines()
                    .filter_map(|l| l.strip_prefix("name = \""))
                    .filter_map(|v| v.split('"').next())
                    .collect();
                if parents.is_empty() || names.is_empty() {
                    continue;
                }
                let a = *r.pick(&parents);
                let b = a + src[a..].iter().position(|&c| c == b'"').unwrap_or(0);
                let n = r.pick(&names).to_string();
                src.splice(a..b, n.into_bytes());
            }
            // Duplicate or drop a whole table.
            6 if exact => {
                let ts = tables(&text);
                if ts.is_empty() {
                    continue;
                }
                let (a, b) = *r.pick(&ts);
                if r.chance(60) {
                    let copy = src[a..b].to_vec();
                    let at = *r.pick(&[a, b, src.len()]);
                    src.splice(at..at, copy);
                } else {
                    src.drain(a..b);
                }
            }
            // Bytes that are not UTF-8.
            7 => {
                const BAD: &[&[u8]] = &[
                    &[0xFF],
                    &[0xC3],
                    &[0xED, 0xA0, 0x80],
                    &[0xF4, 0x90, 0x80, 0x80],
                    &[0xE2, 0x82],
                    &[0],
                ];
                let bad: &&[u8] = r.pick(BAD);
                let bad = *bad;
                let at = r.below(src.len() + 1);
                src.splice(at..at, bad.iter().copied());
            }
            // Size: just above the limit, or a huge value.
            8 if r.chance(3) => {
                let n = touchdown_derive::MAX_SPEC_BYTES + 1
                    - src.len().min(touchdown_derive::MAX_SPEC_BYTES);
                src.extend(std::iter::repeat_n(b'#', n));
            }
            // Character edits (the old mutation test).
            _ => {
                let alphabet = b"\"=[]{}.,-+*/^()0123456789 abcmkgsN#\n_e";
                for _ in 0..1 + r.below(4) {
                    let len = src.len();
                    if len == 0 {
                        break;
                    }
                    let i = r.below(len);
                    match r.below(3) {
                        0 => {
                            src.remove(i);
                        }
                        1 => src.insert(i, *r.pick(alphabet)),
                        _ => {
                            let j = r.below(len);
                            src.swap(i, j);
                        }
                    }
                }
            }
        }
    }
    src
}

#[derive(Default, Debug)]
struct Outcome {
    accepted: usize,
    rejected: usize,
    panics: usize,
    slow: usize,
    unspanned: usize,
    wrong: usize,
    slowest: Duration,
}

/// Every error line must start with `file:line:col: ` (line and col ≥ 1).
fn spanned(file: &str, text: &str) -> bool {
    text.lines().filter(|l| !l.starts_with("found ")).all(|l| {
        let l = l.strip_prefix("error: ").unwrap_or(l);
        let Some(rest) = l.strip_prefix(file).and_then(|r| r.strip_prefix(':')) else {
            return false;
        };
        let mut it = rest.splitn(3, ':');
        let num = |s: Option<&str>| {
            s.and_then(|s| s.parse::<usize>().ok())
                .is_some_and(|n| n >= 1)
        };
        num(it.next()) && num(it.next()) && it.next().is_some_and(|m| m.starts_with(' '))
    })
}

/// A consistency check of the generated constants against an independent
/// `f64` computation: the total mass is the sum of the segment masses, the
/// mass coefficients M_i follow from the masses, centres of mass and
/// attachments, and every number is finite.
fn consistent(rust: &str) -> bool {
    // `pub const NAME: TYPE = VALUE;`, the value possibly over several lines.
    let value = |name: &str| -> Option<&str> {
        let start = rust.find(&format!("pub const {name}:"))?;
        let rest = &rust[start..];
        let v = rest.split_once("= ")?.1;
        Some(&v[..v.find(';')?])
    };
    let numbers = |name: &str| -> Option<Vec<f64>> {
        value(name)?
            .trim_matches(['[', ']', ' ', '\n'])
            .split(',')
            .map(str::trim)
            .filter(|x| !x.is_empty())
            .map(|x| x.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect()
    };
    let parents: Option<Vec<Option<usize>>> = value("PARENT").map(|v| {
        v.split(|c: char| !c.is_ascii_alphanumeric())
            .filter(|t| !t.is_empty() && *t != "Some")
            .map(|t| t.parse().ok())
            .collect()
    });
    let (Some(mass), Some(total), Some(parent)) = (numbers("MASS"), numbers("TOTAL_MASS"), parents)
    else {
        return false;
    };
    let (Some(com), Some(attach), Some(dir)) =
        (numbers("COM"), numbers("ATTACH"), numbers("DIRECTION"))
    else {
        return false;
    };
    let (Some(mv), Some(mx)) = (numbers("MASS_COEFFICIENTS"), numbers("MASS_COEFFICIENTS_X"))
    else {
        return false;
    };
    let sum: f64 = mass.iter().sum();
    let n = mass.len();
    if [
        com.len(),
        attach.len(),
        dir.len(),
        mv.len(),
        mx.len(),
        parent.len(),
    ] != [n; 6]
    {
        return false;
    }
    // M_i = σ_i (m_i c_i + Σ_k m_k a_ik) over the segments k below i, with
    // a_ik the attachment on i of the child of i towards k (an independent
    // f64 computation from the generated geometry).
    let below = |i: usize, k: usize| -> Option<usize> {
        let mut c = k;
        while let Some(p) = parent[c] {
            if p == i {
                return Some(c);
            }
            c = p;
        }
        None
    };
    let coefficients_agree = (0..n).all(|i| {
        let mut want = mass[i] * com[i];
        let mut scale = want.abs();
        for (k, &m) in mass.iter().enumerate() {
            if let Some(child) = below(i, k) {
                want += m * attach[child];
                scale += (m * attach[child]).abs();
            }
        }
        let tol = 1e-9 * scale + f64::MIN_POSITIVE;
        (mx[i] - want).abs() <= tol && (mv[i] - dir[i] * want).abs() <= tol
    });
    numbers("GRAVITY").is_some()
        && !rust.contains("NaN")
        && mass.iter().all(|&m| m > 0.0)
        && total.len() == 1
        && (total[0] - sum).abs() <= 1e-12 * sum
        && coefficients_agree
}

fn run_case(file: &str, src: &[u8], out: &mut Outcome) -> Result<(), String> {
    let r = catch_unwind(AssertUnwindSafe(|| -> Result<String, String> {
        let model = touchdown_derive::parse_bytes(file, src).map_err(|e| e.to_string())?;
        let eq = touchdown_derive::derive(&model).map_err(|e| e.to_string())?;
        let (rust, stats) = touchdown_derive::emit_rust(&eq).map_err(|e| e.to_string())?;
        let audit = touchdown_derive::emit_audit(&eq, &stats);
        assert!(audit.contains("## Dimension checks"));
        Ok(rust)
    }));
    match r {
        Err(_) => {
            out.panics += 1;
            Err("panicked".into())
        }
        Ok(Err(e)) => {
            out.rejected += 1;
            if spanned(file, &e) {
                Ok(())
            } else {
                out.unspanned += 1;
                Err(format!("error without file:line:col: {e}"))
            }
        }
        Ok(Ok(rust)) => {
            out.accepted += 1;
            if consistent(&rust) {
                Ok(())
            } else {
                out.wrong += 1;
                Err("inconsistent generated constants".into())
            }
        }
    }
}

#[test]
fn hostile_specs_never_panic_hang_or_lose_their_place() {
    let cases: usize = std::env::var("TOUCHDOWN_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if cfg!(debug_assertions) { 300 } else { 1500 });
    let seed: u64 = std::env::var("TOUCHDOWN_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5EED_7D0C);
    // The five-rod gymnast derives and generates in ~0.1 s in debug.
    let bound = Duration::from_secs(if cfg!(debug_assertions) { 10 } else { 2 });
    let mut rng = Rng(seed | 1);
    let mut out = Outcome::default();
    let mut failures = Vec::new();
    let t_all = Instant::now();
    for case in 0..cases {
        let base = *rng.pick(BASES);
        let src = mutate(&mut rng, base);
        let t0 = Instant::now();
        let mut res = run_case("m.toml", &src, &mut out);
        let dt = t0.elapsed();
        out.slowest = out.slowest.max(dt);
        if dt > bound {
            out.slow += 1;
            res = Err(format!("took {dt:?} (bound {bound:?})"));
        }
        if let Err(why) = res {
            let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-failures");
            let _ = std::fs::create_dir_all(&dir);
            let path = dir.join(format!("case-{seed}-{case}.toml"));
            let _ = std::fs::write(&path, &src);
            failures.push(format!("case {case}: {why} ({})", path.display()));
        }
    }
    eprintln!(
        "fuzz: {cases} cases (seed {seed}) in {:?}: {} accepted, {} rejected; {} panics, {} slower than {bound:?} (slowest {:?}), {} errors without file:line:col, {} inconsistent results",
        t_all.elapsed(),
        out.accepted,
        out.rejected,
        out.panics,
        out.slow,
        out.slowest,
        out.unspanned,
        out.wrong
    );
    assert!(
        failures.is_empty(),
        "{} failing cases:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // The mutations must reach the derivation, not stop at the parser.
    assert!(
        out.accepted * 20 >= cases,
        "only {} of {cases} mutated specs were accepted",
        out.accepted
    );
}

#[test]
fn the_size_limit_names_the_file_and_reads_no_further() {
    let big = vec![b'#'; touchdown_derive::MAX_SPEC_BYTES + 1];
    let e = touchdown_derive::parse_bytes("big.toml", &big)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(
            "big.toml:1:1: the spec is 1048577 bytes; at most 1048576 bytes (1 MiB) are read"
        ),
        "{e}"
    );
    let text = "#".repeat(20 << 20);
    let t0 = Instant::now();
    let e = touchdown_derive::parse("big.toml", &text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("the spec is 20971520 bytes"), "{e}");
    assert!(t0.elapsed() < Duration::from_millis(100));
    // A spec just under the limit is parsed (and here rejected for content).
    let mut ok = b"[model]\n".to_vec();
    ok.resize(touchdown_derive::MAX_SPEC_BYTES, b'\n');
    let e = touchdown_derive::parse_bytes("ok.toml", &ok)
        .unwrap_err()
        .to_string();
    assert!(!e.contains("1 MiB"), "{e}");
}

#[test]
fn a_decimal_with_a_denominator_beyond_3e37_gives_the_right_constants() {
    // m = 1.2345678901234567891e-19 kg has the denominator 10^38: the old
    // decimal expansion overflowed (panic in debug, a wrong MASS in release).
    // Expected f64 from Python: float(Fraction(12345678901234567891, 10**38))
    // = 1.2345678901234568e-19.
    let src = include_str!("../../model-spec/single-rod.toml");
    let line = src
        .lines()
        .find(|l| l.starts_with("mass = "))
        .expect("single-rod has a mass");
    let src = src.replace(line, "mass = \"1.2345678901234567891e-19 kg\"");
    let model = touchdown_derive::parse("rod.toml", &src).unwrap();
    let eq = touchdown_derive::derive(&model).unwrap();
    let (rust, _) = touchdown_derive::emit_rust(&eq).unwrap();
    let value = |name: &str| -> f64 {
        let line = rust
            .lines()
            .find(|l| l.starts_with(&format!("pub const {name}:")))
            .unwrap();
        let v = line.split_once("= ").unwrap().1;
        v.trim_end_matches(';')
            .trim_matches(['[', ']'])
            .parse()
            .unwrap()
    };
    assert_eq!(value("MASS"), 1.2345678901234568e-19);
    assert_eq!(value("TOTAL_MASS"), 1.2345678901234568e-19);
}

/// The single rod with `extra` more contacts, or a chain of `n` attached
/// segments.
fn big_spec(extra_contacts: usize, chain: usize) -> String {
    let base = include_str!("../../model-spec/single-rod.toml");
    let i = base.find("[[contact]]").unwrap();
    let (head, contact) = base.split_at(i);
    let mut s = head.replace("\"body\"", "\"s0\"");
    for k in 1..chain {
        s.push_str(&format!(
            "[[segment]]\nname = \"s{k}\"\nparent = \"s{}\"\nattach = \"0.5 m\"\ndirection = \"up\"\nangle = \"q{k}\"\nmass = \"1 kg\"\nlength = \"1 m\"\ncom = \"0.5 m\"\ninertia = \"0.1 kg m^2\"\njoint = {{ name = \"j{k}\", moment = \"m{k}\" }}\n\n",
            k - 1
        ));
    }
    s.push_str(&contact.replace("\"body\"", "\"s0\""));
    for k in 0..extra_contacts {
        s.push_str(
            &contact
                .replace("\"body\"", "\"s0\"")
                .replace("R_x", &format!("Rx{k}"))
                .replace("R_y", &format!("Ry{k}"))
                .replace("M_g", &format!("Mg{k}")),
        );
    }
    s
}

#[test]
fn thousands_of_contacts_are_refused_quickly_at_their_place() {
    // 15 003 unknowns: refused before any derivation (the virtual work of
    // so many unknowns overflowed the 12-bit variable index: a panic), and
    // the spans cost O(log n) each (they were quadratic: 14 s in debug).
    let src = big_spec(5000, 1);
    assert!(src.len() < touchdown_derive::MAX_SPEC_BYTES);
    let t0 = Instant::now();
    let model = touchdown_derive::parse("many.toml", &src).unwrap();
    let e = touchdown_derive::derive(&model).unwrap_err().to_string();
    assert!(
        e.starts_with("many.toml:30033:10: the unknowns are under-determined: 15003 unknowns"),
        "{e}"
    );
    assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
}

#[test]
fn more_parameters_than_the_core_indexes_are_an_error_not_a_panic() {
    // 900 attached segments would need 1 + 5·900 − 1 parameters; the
    // segment limit (500, within the 13-bit indices) refuses the spec at
    // parse time, at the first segment too many, before any derivation.
    let src = big_spec(0, 900);
    let e = catch_unwind(|| touchdown_derive::parse("chain.toml", &src).map(|_| ()))
        .expect("no panic")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!(
            "the model has 900 segments; at most {} are supported",
            touchdown_derive::MAX_SEGMENTS
        )),
        "{e}"
    );
    assert!(e.contains("chain.toml:"), "{e}");
}

#[test]
fn the_consistency_oracle_accepts_the_real_models_and_catches_a_wrong_constant() {
    for rust in [
        include_str!("../../generated/gymnast.rs"),
        include_str!("../../generated/gymnast_rich.rs"),
        include_str!("../../generated/single_rod.rs"),
    ] {
        assert!(consistent(rust));
    }
    let rust = include_str!("../../generated/gymnast.rs");
    // M_3 of the gymnast, one digit off in the 8th place; and a total mass off.
    assert!(!consistent(
        &rust.replace("-7.71893347896,", "-7.71893357896,")
    ));
    let total = rust
        .lines()
        .find(|l| l.starts_with("pub const TOTAL_MASS"))
        .unwrap();
    assert!(!consistent(
        &rust.replace(total, "pub const TOTAL_MASS: f64 = 79.6;")
    ));
}
