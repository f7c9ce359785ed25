//! The rules of a spec's names and sizes, shared word for word by the
//! derivation (`touchdown-derive`'s `spec`) and the runtime's `touchdown
//! import`, which must refuse what the derivation would refuse: this file
//! is compiled into both (the runtime by `#[path]`), so it uses nothing but
//! `core` and `alloc`'s `String`.

/// The largest model: a serial chain of this many segments derives, with
/// its code (the equations of motion included) and audit, in about 46 s of
/// CPU and 3.9 GB (docs/performance.md, "Scale");
/// the symbol count stays within the algebra's 13-bit variable indices.
pub const MAX_SEGMENTS: usize = 500;

/// The largest spec `parse` reads: 1 MiB (the models here are a few
/// kilobytes; 1000 segments take about 300 KB).
pub const MAX_SPEC_BYTES: usize = 1 << 20;

/// Rust's keywords, strict, reserved and weak: a name becomes an identifier
/// of the generated code, so none of them.
pub const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen", "union",
];

/// Names the generated functions use themselves: their arguments, the
/// constants of the module, and (checked by [`reserved`]) the prefixes of
/// their local variables. A symbol with such a name would shadow them.
pub const GENERATED_NAMES: &[&str] = &[
    "q",
    "qd",
    "qdd",
    "libm",
    "NAME",
    "SPEC",
    "N",
    "SEGMENT_COUNT",
    "COORDINATES",
    "COORDINATE_UNITS",
    "UNKNOWNS",
    "UNKNOWN_UNITS",
    "SEGMENTS",
    "JOINTS",
    "PARENT",
    "ATTACH",
    "LENGTH",
    "COM",
    "MASS",
    "INERTIA",
    "DIRECTION",
    "ANGLE_MIN",
    "ANGLE_MAX",
    "CONTACT_SEGMENT",
    "CONTACT_AT",
    "TOTAL_MASS",
    "GRAVITY",
    "MASS_COEFFICIENTS",
    "MASS_COEFFICIENTS_X",
    "OPERATIONS",
    "inverse_dynamics",
    "inverse_dynamics_f32",
    "residuals",
    "tau",
    "loads",
    "about",
    "UNKNOWN_COUNT",
    "JOINT_COUNT",
    "LOAD_COUNT",
    "CONTACT_COUNT",
    "JOINT_MOMENTS",
    "JOINT_SEGMENTS",
    "JOINT_ANGLES",
    "LOADS",
    "LOAD_UNITS",
    "CONTACTS",
    "CONTACT_SEGMENTS",
    "CONTACT_POINTS_AT",
    "CONTACT_IS_LOAD",
    "CONTACT_LOAD_RANGES",
    "INVERSE_OUTPUTS",
    "INVERSE_OUTPUT_UNITS",
    "RESIDUAL_JACOBIAN_NNZ",
    "RESIDUAL_JACOBIAN_ROWS",
    "RESIDUAL_JACOBIAN_COLS",
    "EOM_OPERATIONS",
    "CLOSED_FORM",
    "LDL_ORDER",
    "LANDING_ROLES",
    "LANDING_SEGMENTS",
    "LANDING_ROLE_OF",
    "REACTION_UNKNOWNS",
    "JOINT_UNKNOWNS",
    "segment_ends",
];

/// Why an unknown (a moment or reaction, which the generated functions bind
/// as a local variable) may not have this name: `t1`, `s0`, `c0` are their
/// temporaries, sines and cosines, `e_q` their residuals (coordinates only
/// appear inside `e_q`, so they may have any name).
pub fn reserved(t: &str) -> Option<&'static str> {
    let numbered = |p: char| {
        t.strip_prefix(p)
            .is_some_and(|r| !r.is_empty() && r.bytes().all(|b| b.is_ascii_digit()))
    };
    if GENERATED_NAMES.contains(&t) {
        Some("is a name of the generated code")
    } else if numbered('t') || numbered('s') || numbered('c') {
        Some("is reserved for the generated code's temporaries (t1, s0, c0, …)")
    } else if t.starts_with("e_") {
        Some("starts with e_, reserved for the generated residuals")
    } else {
        None
    }
}

/// Names from the spec become Rust identifiers and LaTeX symbols: ASCII
/// letters, digits and `_`, starting with a letter, not a Rust keyword.
pub fn check_ident(t: &str) -> Result<(), String> {
    if t.is_empty() {
        return Err("is empty".into());
    }
    if !t.starts_with(|c: char| c.is_ascii_alphabetic()) {
        return Err("must start with an ASCII letter".into());
    }
    if !t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err("may hold only ASCII letters, digits and '_'".into());
    }
    if KEYWORDS.contains(&t) {
        return Err("is a Rust keyword".into());
    }
    Ok(())
}
