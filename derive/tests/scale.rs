//! Scale: the sizes of a large derivation grow as N² (not N³), and a spec
//! beyond the segment limit is refused at parse time. Speed itself is
//! measured by the benchmarks (`cargo bench -p touchdown-derive`), not here.

use touchdown_derive::{
    chain_spec, code_stats, derive, parse, render, Form, EXPANDED_MAX_SEGMENTS, MAX_SEGMENTS,
};

/// Terms of T and of all Lagrange left sides, and operations after CSE.
fn sizes(n: usize) -> (usize, usize, usize) {
    let model = parse("chain.toml", &chain_spec(n)).unwrap();
    let eq = derive(&model).unwrap();
    assert_eq!(eq.form, Form::Aggregated);
    let e = eq.lagrange.iter().map(|l| l.lhs.terms().len()).sum();
    (eq.kinetic.terms().len(), e, code_stats(&eq).ops)
}

#[test]
fn a_100_segment_chain_stays_within_its_sizes() {
    let n = 100;
    let (t, e, ops) = sizes(n);
    // With symbolic parameters expanded, T had 0.42 N³ terms (420 000 here).
    assert!(t <= n * n + 2 * n + 2, "T has {t} terms");
    assert!(
        e <= 4 * n * n + 4 * n + 3,
        "the Lagrange equations have {e} terms"
    );
    assert!(ops <= 33 * n * n / 10, "{ops} operations after CSE");
    // Quadratic, not cubic: doubling N at most quadruples every size.
    let (t2, e2, ops2) = sizes(n / 2);
    assert!(
        4 * t2 + 2 * n >= t && 4 * e2 + 4 * n >= e,
        "{t2} → {t}, {e2} → {e}"
    );
    assert!(41 * ops2 >= 10 * ops, "{ops2} → {ops} operations");
}

#[test]
fn the_code_and_audit_of_a_100_segment_chain_stay_within_their_sizes() {
    let g = render("chain.toml", &chain_spec(100)).unwrap();
    // The code is O(N²) statements; the audit is compact beyond
    // EXPANDED_MAX_SEGMENTS: O(N) lines, no expansion of an equation.
    // With the equations of motion (f64 only beyond 20 segments): ~3.1 MB.
    assert!(g.rust.len() < 3_500_000, "{} bytes of Rust", g.rust.len());
    assert!(g.audit.len() < 300_000, "{} bytes of audit", g.audit.len());
    assert!(g.audit.contains("## Subtree parameters"));
    assert!(
        g.audit.lines().count() < 40 * 100,
        "{} lines",
        g.audit.lines().count()
    );
    // A model at the threshold keeps the full audit of every expansion.
    let small = render("chain.toml", &chain_spec(EXPANDED_MAX_SEGMENTS)).unwrap();
    assert!(!small.audit.contains("## Subtree parameters"));
    assert!(small.audit.contains("In the form $\\sum_k M_{"));
}

#[test]
fn a_spec_beyond_the_segment_limit_is_refused_with_its_position() {
    let src = chain_spec(MAX_SEGMENTS + 1);
    let err = parse("chain.toml", &src).unwrap_err();
    assert_eq!(err.0.len(), 1, "{err}");
    let e = &err.0[0];
    assert_eq!(
        e.message,
        format!(
            "the model has {} segments; at most {MAX_SEGMENTS} are supported",
            MAX_SEGMENTS + 1
        )
    );
    // The position is that of the first segment too many.
    let header = src
        .match_indices("[[segment]]")
        .nth(MAX_SEGMENTS)
        .map(|(i, _)| src[..i].lines().count() + 1)
        .unwrap();
    assert!(
        (header..=header + 1).contains(&e.line),
        "error at line {} for the segment at line {header}",
        e.line
    );
    assert!(parse("chain.toml", &chain_spec(MAX_SEGMENTS)).is_ok());
}

/// The chain at the limit derives and generates: run with
/// `cargo test --release -p touchdown-derive --test scale -- --ignored`
/// (about 46 s of CPU and 3.9 GB; too slow for the debug build of `cargo test`).
#[test]
#[ignore]
fn the_chain_at_the_segment_limit_derives() {
    let g = render("chain.toml", &chain_spec(MAX_SEGMENTS)).unwrap();
    let n = MAX_SEGMENTS;
    assert!(g.stats.ops <= 33 * n * n / 10, "{} operations", g.stats.ops);
    assert!(g.audit.contains("## Subtree parameters"));
}

#[test]
fn a_subtree_value_beyond_exact_arithmetic_is_folded_in_f64() {
    // Centres of mass with 20 decimals: m·c² of one segment needs 10^40 in
    // the denominator, beyond i128. The definitions stay exact and
    // dimension-checked; the values (and the code's constants) are f64, as
    // for any coefficient of the expanded form that overflows.
    let n = EXPANDED_MAX_SEGMENTS + 1;
    let src = chain_spec(n).replace("com = \"0.2 m\"", "com = \"0.12345678901234567891 m\"");
    let model = parse("chain.toml", &src).unwrap();
    let eq = derive(&model).unwrap();
    let j0 = eq.symbols.params.iter().find(|p| p.name == "J_s0").unwrap();
    let approx = j0.inexact.expect("J_s0 is beyond exact arithmetic");
    assert!(j0.definition.is_some());
    assert!(eq
        .dimension_checks
        .iter()
        .any(|(what, _)| what == "definition of J_s0"));
    // J_s0 = I + m c² + L² μ_s1, in f64 from the spec's numbers.
    let c = 0.123_456_789_012_345_68_f64;
    let mu1: f64 = model.segments[1..].iter().map(|s| s.mass.to_f64()).sum();
    let s0 = &model.segments[0];
    let want = s0.inertia.to_f64() + s0.mass.to_f64() * c * c + s0.length.to_f64().powi(2) * mu1;
    assert!((approx - want).abs() < 1e-12 * want, "{approx} vs {want}");
    let g = render("chain.toml", &src).unwrap();
    assert!(g.audit.contains("(beyond exact 128-bit arithmetic)"));
    assert!(g.rust.contains("pub fn inverse_dynamics"));
}
