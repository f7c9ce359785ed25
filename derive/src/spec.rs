//! The declarative body spec (`model-spec/*.toml`): parsing and checking.
//!
//! [`parse`] turns TOML text into a checked [`Model`] or a list of
//! [`SpecError`]s, each with the file, line and column of the offending
//! value. The format is documented in `docs/spec-format.md`.

use crate::rational::Rational;
use crate::units::{parse_quantity, Dim, Quantity};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;
use std::ops::Range;
use toml::Spanned;

/// A place in a spec: 1-based line and column (in characters).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Span {
    pub line: usize,
    pub col: usize,
}

impl fmt::Display for Span {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// One problem in a spec, located by file, line and column (1-based).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecError {
    pub file: String,
    pub line: usize,
    pub col: usize,
    pub message: String,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}",
            self.file, self.line, self.col, self.message
        )
    }
}

/// All problems found in one spec, in source order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecErrors(pub Vec<SpecError>);

impl fmt::Display for SpecErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for e in &self.0 {
            writeln!(f, "error: {e}")?;
        }
        let n = self.0.len();
        write!(f, "found {n} error{}", if n == 1 { "" } else { "s" })
    }
}

impl std::error::Error for SpecErrors {}

/// Which way a segment points when its angle is zero.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// φ = 0 points from the proximal joint along +y; the unit vector is
    /// (sin φ, cos φ), and φ grows as the distal end moves forward (+x).
    Up,
    /// φ = 0 points along −y; the unit vector is (sin φ, −cos φ).
    Down,
}

impl Direction {
    /// The sign σ of the vertical component: u = (sin φ, σ cos φ).
    pub fn sign(self) -> i64 {
        match self {
            Direction::Up => 1,
            Direction::Down => -1,
        }
    }
}

/// A joint between a segment and its parent segment.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    /// The symbol of the joint moment: the moment the parent exerts on the
    /// segment, positive in the sense of increasing φ of the segment.
    pub moment: String,
    /// Optional name of the joint's relative angle, for interchange with
    /// tools that use joint angles: φ_child − κ_child·κ_parent·φ_parent (rad),
    /// the coordinate the joint moment does work on (zero when both
    /// segments are at φ = 0; it grows with φ of the child).
    pub angle: Option<String>,
    /// Where the moment's symbol is written.
    pub span: Span,
}

/// Where a segment's name and values are written (for the parts of a
/// segment made of parts, mass, com and inertia point at the first part).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SegmentSpans {
    pub name: Span,
    pub angle: Span,
    pub mass: Span,
    pub length: Span,
    pub com: Span,
    pub inertia: Span,
    /// The `attach` value, or the name when there is none.
    pub attach: Span,
}

/// Where a contact's values are written (a reaction that is not named
/// points at the `segment` value).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ContactSpans {
    pub segment: Span,
    pub at: Span,
    pub force_x: Span,
    pub force_y: Span,
    pub moment: Span,
}

/// Where the model-wide values are written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ModelSpans {
    /// The `[model]` name.
    pub name: Span,
    pub gravity: Span,
    /// The `[base]` table.
    pub base: Span,
    pub base_x: Span,
    pub base_y: Span,
}

/// One rigid segment. Invariants (checked by [`parse`]): `mass > 0`,
/// `length > 0`, `0 ≤ com ≤ length`, `inertia ≥ 0`, `0 ≤ attach ≤ parent
/// length`, `limits.0 ≤ limits.1`; the root (parent `None`) has no joint and
/// every other segment has one.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    pub name: String,
    /// Index of the parent segment, `None` for the segment on the base point.
    /// Parents come before children in [`Model::segments`].
    pub parent: Option<usize>,
    /// Distance from the parent's proximal joint along the parent, or `None`
    /// for the parent's distal end (also `None` for the root).
    pub attach: Option<Rational>,
    pub direction: Direction,
    /// Name of the angle coordinate φ.
    pub angle: String,
    pub mass: Rational,
    pub length: Rational,
    /// Centre of mass, measured from the proximal joint along the segment.
    pub com: Rational,
    /// Moment of inertia about the centre of mass, for rotation in the plane.
    pub inertia: Rational,
    /// Admissible range of φ in radians (the paper's f_i ≤ 0).
    pub limits: Option<(f64, f64)>,
    pub joint: Option<Joint>,
    pub spans: SegmentSpans,
}

/// A point of a segment where the ground (or any known load) acts.
///
/// A *reaction* contact (`load == false`) names unknown reactions, solved
/// in closed form with the joint moments. A *load* contact (`load ==
/// true`, a force element: heel, toe, hand) has a known or modelled force
/// and moment, inputs of the equations of motion; its three inputs are
/// always named (`force_x`, `force_y`, `moment` are `Some`).
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// The contact's name (`None`: an unnamed reaction contact).
    pub name: Option<String>,
    /// Whether this is a force element with known loads.
    pub load: bool,
    pub segment: usize,
    /// Point of application, from the segment's proximal joint along it.
    pub at: Rational,
    pub force_x: Option<String>,
    pub force_y: Option<String>,
    /// The ground moment on the segment about the contact point, positive
    /// in the sense of increasing φ of the segment.
    pub moment: Option<String>,
    pub spans: ContactSpans,
}

impl Contact {
    /// How many of force x, force y and moment the contact names: its
    /// unknowns (a reaction contact) or its loads (a load contact).
    pub fn components(&self) -> usize {
        [&self.force_x, &self.force_y, &self.moment]
            .iter()
            .filter(|s| s.is_some())
            .count()
    }
}

/// A published value to set beside a derived mass coefficient.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    pub name: String,
    pub segment: usize,
    pub value: Rational,
    pub note: String,
}

/// A checked model: a planar tree of segments on a floating base point.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub name: String,
    pub title: String,
    pub source: String,
    /// The spec's path as given to [`parse`] (used in provenance lines).
    pub path: String,
    pub gravity: Rational,
    pub base_name: String,
    pub base_x: String,
    pub base_y: String,
    pub segments: Vec<Segment>,
    pub contacts: Vec<Contact>,
    pub references: Vec<Reference>,
    pub spans: ModelSpans,
    /// The paper's landing (eqs 8–14) for this spec: its `[landing]`
    /// section, checked at parse time (`check_landing`); `None` without the section.
    pub landing: Option<Landing>,
}

/// The paper's five roles (its rods φ1..φ5 of eqs 8–14), in this order.
pub const LANDING_ROLES: [&str; 5] = ["torso", "arms", "thigh", "shank", "foot"];

/// A spec's `[landing]` section, checked: which segment plays each of the
/// paper's roles ([`LANDING_ROLES`]), and the role every other segment is
/// locked to (its absolute angle follows the role's, so it moves rigidly
/// with the role's segment and its mass lumps into that role's M_i of
/// eq. 14).
#[derive(Clone, Debug, PartialEq)]
pub struct Landing {
    /// The segment (index into [`Model::segments`]) of each role.
    pub roles: [usize; 5],
    /// For every segment, the role (index into [`LANDING_ROLES`]) whose
    /// angle it follows: its own, or the one it is locked to.
    pub role_of: Vec<usize>,
    /// Where the section starts.
    pub span: Span,
}

impl Model {
    /// Total mass (kg): the exact sum rounded once, or the `f64` sum if the
    /// exact one does not fit.
    pub fn total_mass(&self) -> f64 {
        self.segments
            .iter()
            .try_fold(Rational::ZERO, |a, s| a.checked_add(s.mass))
            .map_or_else(
                || self.segments.iter().map(|s| s.mass.to_f64()).sum(),
                Rational::to_f64,
            )
    }
    /// Indices of the segments in the subtree of `k` (itself included).
    pub fn subtree(&self, k: usize) -> Vec<usize> {
        let mut out = vec![k];
        let mut i = 0;
        while i < out.len() {
            let p = out[i];
            out.extend(
                self.segments
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| s.parent == Some(p))
                    .map(|(c, _)| c),
            );
            i += 1;
        }
        out.sort_unstable();
        out
    }
    /// Segments from the root down to `k`.
    pub fn path_to(&self, k: usize) -> Vec<usize> {
        let mut p = vec![k];
        while let Some(q) = self.segments[*p.last().unwrap()].parent {
            p.push(q);
        }
        p.reverse();
        p
    }
}

// ----------------------------------------------------------------------------
// Raw TOML form

type S<T> = Spanned<T>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    model: S<RawModel>,
    base: S<RawBase>,
    #[serde(default)]
    segment: Vec<S<RawSegment>>,
    #[serde(default)]
    contact: Vec<S<RawContact>>,
    #[serde(default)]
    reference: Vec<S<RawReference>>,
    #[serde(default)]
    landing: Option<S<RawLanding>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLanding {
    torso: S<String>,
    arms: S<String>,
    thigh: S<String>,
    shank: S<String>,
    foot: S<String>,
    /// Segment name → the role it is locked to.
    #[serde(default)]
    locked: BTreeMap<String, S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    name: S<String>,
    #[serde(default)]
    title: Option<S<String>>,
    source: S<String>,
    gravity: S<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBase {
    name: S<String>,
    x: S<String>,
    y: S<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    name: S<String>,
    parent: S<String>,
    #[serde(default)]
    attach: Option<S<String>>,
    direction: S<String>,
    angle: S<String>,
    #[serde(default)]
    mass: Option<S<String>>,
    length: S<String>,
    #[serde(default)]
    com: Option<S<String>>,
    #[serde(default)]
    inertia: Option<S<String>>,
    #[serde(default)]
    part: Vec<S<RawPart>>,
    #[serde(default)]
    limits: Option<S<RawLimits>>,
    #[serde(default)]
    joint: Option<S<RawJoint>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPart {
    name: S<String>,
    mass: S<String>,
    com: S<String>,
    inertia: S<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    min: S<String>,
    max: S<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    name: S<String>,
    moment: S<String>,
    #[serde(default)]
    angle: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawContact {
    #[serde(default)]
    name: Option<S<String>>,
    #[serde(default)]
    load: Option<S<bool>>,
    segment: S<String>,
    at: S<String>,
    #[serde(default)]
    force_x: Option<S<String>>,
    #[serde(default)]
    force_y: Option<S<String>>,
    #[serde(default)]
    moment: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawReference {
    name: S<String>,
    segment: S<String>,
    value: S<String>,
    #[serde(default)]
    note: Option<S<String>>,
}

// ----------------------------------------------------------------------------

struct Ctx<'a> {
    file: &'a str,
    src: &'a str,
    errors: Vec<(usize, SpecError)>,
    lines: LineIndex,
}

impl Ctx<'_> {
    fn at(&self, span: Range<usize>) -> Span {
        let (line, col) = self.lines.line_col(self.src, span.start);
        Span { line, col }
    }

    fn err(&mut self, span: Range<usize>, message: impl Into<String>) {
        let (line, col) = self.lines.line_col(self.src, span.start);
        self.errors.push((
            span.start,
            SpecError {
                file: self.file.to_string(),
                line,
                col,
                message: message.into(),
            },
        ));
    }

    /// A quantity of the given dimension; `None` (with an error) otherwise.
    fn quantity(&mut self, what: &str, s: &S<String>, dim: Dim) -> Option<Quantity> {
        match parse_quantity(s.get_ref()) {
            Err(e) => {
                let want = if what.contains("limit") {
                    "rad or deg".to_string()
                } else {
                    dim.unit_name()
                };
                self.err(
                    s.span(),
                    format!("{what}: {e} (expected a quantity in {want})"),
                );
                None
            }
            Ok(q) if q.dim != dim => {
                self.err(
                    s.span(),
                    format!(
                        "{what}: expected a quantity in {}, found {} (\"{}\")",
                        dim.unit_name(),
                        q.dim.unit_name(),
                        s.get_ref()
                    ),
                );
                None
            }
            Ok(q) if q.degrees && dim == Dim::NONE && !what.contains("limit") => {
                self.err(
                    s.span(),
                    format!("{what}: degrees are only allowed for angle limits"),
                );
                None
            }
            Ok(q) if !q.value.is_zero() && q.value.abs() < f32_min_positive() => {
                self.err(
                    s.span(),
                    format!(
                        "{what}: {:e} is too small for the f32 code: a nonzero value must be at least {:e} (f32::MIN_POSITIVE) in magnitude",
                        q.value.to_f64(),
                        f32::MIN_POSITIVE
                    ),
                );
                None
            }
            Ok(q) => Some(q),
        }
    }

    fn ident(&mut self, what: &str, s: &S<String>) -> Option<String> {
        let t = s.get_ref();
        match check_ident(t) {
            Ok(()) => Some(t.clone()),
            Err(e) => {
                self.err(s.span(), format!("{what} \"{t}\": {e}"));
                None
            }
        }
    }
}

/// `f32::MIN_POSITIVE` = 2^-126 exactly. The upper end of f32's range needs
/// no check: every `i128` rational is below 2^127 < `f32::MAX`.
fn f32_min_positive() -> Rational {
    Rational::new(1, 1 << 126).unwrap_or(Rational::ZERO)
}

/// Line and column of byte offsets in O(log n) each (a spec has thousands
/// of spans; scanning from the start for each would be quadratic).
struct LineIndex {
    /// Byte offset of the start of each line.
    starts: Vec<usize>,
    /// Characters before every `BLOCK`-th byte.
    chars: Vec<usize>,
}

const BLOCK: usize = 256;

impl LineIndex {
    fn new(src: &str) -> LineIndex {
        let b = src.as_bytes();
        let starts = std::iter::once(0)
            .chain(
                b.iter()
                    .enumerate()
                    .filter(|e| *e.1 == b'\n')
                    .map(|e| e.0 + 1),
            )
            .collect();
        let mut chars = Vec::with_capacity(b.len() / BLOCK + 1);
        let mut n = 0;
        for block in b.chunks(BLOCK) {
            chars.push(n);
            n += block.iter().filter(|&&c| c & 0xC0 != 0x80).count();
        }
        chars.push(n);
        LineIndex { starts, chars }
    }
    /// Characters before byte `x` (UTF-8 continuation bytes do not count).
    fn chars_before(&self, src: &str, x: usize) -> usize {
        let k = x / BLOCK;
        let tail = &src.as_bytes()[k * BLOCK..x];
        self.chars[k] + tail.iter().filter(|&&c| c & 0xC0 != 0x80).count()
    }
    fn line_col(&self, src: &str, offset: usize) -> (usize, usize) {
        let offset = offset.min(src.len());
        let line = self.starts.partition_point(|&s| s <= offset);
        let start = self.starts[line - 1];
        let col = self.chars_before(src, offset) - self.chars_before(src, start) + 1;
        (line, col)
    }
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen", "union",
];

/// The largest model: a serial chain of this many segments derives, with
/// its code (the equations of motion included) and audit, in about 46 s of
/// CPU and 3.9 GB (README, "Speed");
/// the symbol count stays within the algebra's 13-bit variable indices.
pub const MAX_SEGMENTS: usize = 500;

/// Names the generated functions use themselves: their arguments, the
/// constants of the module, and (checked by [`reserved`]) the prefixes of
/// their local variables. A symbol with such a name would shadow them.
const GENERATED_NAMES: &[&str] = &[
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

/// The largest spec [`parse`] reads: 1 MiB (the models here are a few
/// kilobytes; 1000 segments take about 300 KB).
pub const MAX_SPEC_BYTES: usize = 1 << 20;

/// The error for a spec longer than [`MAX_SPEC_BYTES`] (`len` bytes, or
/// `None` when only "more than the limit" is known).
pub fn too_large(file: &str, len: Option<usize>) -> SpecErrors {
    let size = len.map_or_else(|| "more than 1 MiB".to_string(), |n| format!("{n} bytes"));
    SpecErrors(vec![SpecError {
        file: file.to_string(),
        line: 1,
        col: 1,
        message: format!("the spec is {size}; at most {MAX_SPEC_BYTES} bytes (1 MiB) are read"),
    }])
}

/// Checks that a spec's bytes are UTF-8 text of at most [`MAX_SPEC_BYTES`];
/// otherwise the error names the line and column of the first invalid byte.
pub fn decode<'a>(file: &str, bytes: &'a [u8]) -> Result<&'a str, SpecErrors> {
    if bytes.len() > MAX_SPEC_BYTES {
        return Err(too_large(file, Some(bytes.len())));
    }
    std::str::from_utf8(bytes).map_err(|e| {
        let ok = e.valid_up_to();
        // The prefix is valid UTF-8 by definition of `valid_up_to`.
        let prefix = std::str::from_utf8(&bytes[..ok]).unwrap_or_default();
        let (line, col) = line_col(prefix, ok);
        SpecErrors(vec![SpecError {
            file: file.to_string(),
            line,
            col,
            message: format!(
                "invalid UTF-8 (byte 0x{:02X}): a spec must be UTF-8 text",
                bytes[ok]
            ),
        }])
    })
}

/// [`parse`] of raw bytes: [`decode`], then parse.
pub fn parse_bytes(file: &str, bytes: &[u8]) -> Result<Model, SpecErrors> {
    parse(file, decode(file, bytes)?)
}

/// Parses and checks a spec. `file` names it in errors and provenance.
/// A text longer than [`MAX_SPEC_BYTES`] is refused unread.
pub fn parse(file: &str, src: &str) -> Result<Model, SpecErrors> {
    if src.len() > MAX_SPEC_BYTES {
        return Err(too_large(file, Some(src.len())));
    }
    let mut cx = Ctx {
        file,
        src,
        errors: Vec::new(),
        lines: LineIndex::new(src),
    };
    let raw: RawSpec = match toml::from_str(src) {
        Ok(r) => r,
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            cx.err(span, e.message().trim_end_matches('.').to_string());
            return Err(finish(cx));
        }
    };
    let model = check(&mut cx, raw);
    if cx.errors.is_empty() {
        Ok(model.expect("no errors means a model"))
    } else {
        Err(finish(cx))
    }
}

fn finish(mut cx: Ctx) -> SpecErrors {
    cx.errors.sort_by_key(|e| e.0);
    SpecErrors(cx.errors.into_iter().map(|e| e.1).collect())
}

fn check(cx: &mut Ctx, raw: RawSpec) -> Option<Model> {
    let m = raw.model.into_inner();
    let name = cx.ident("model name", &m.name);
    let gravity = cx
        .quantity("gravity", &m.gravity, Dim::ACCEL)
        .map(|q| q.value);
    if let Some(g) = gravity {
        if g.is_negative() {
            cx.err(
                m.gravity.span(),
                "gravity: must be ≥ 0 (it points along −y)",
            );
        }
    }
    let base_span = raw.base.span();
    let b = raw.base.into_inner();
    let model_spans = ModelSpans {
        name: cx.at(m.name.span()),
        gravity: cx.at(m.gravity.span()),
        base: cx.at(base_span.clone()),
        base_x: cx.at(b.x.span()),
        base_y: cx.at(b.y.span()),
    };
    let base_name = b.name.get_ref().clone();
    // All symbols share one namespace: coordinates, moments, reactions.
    let mut symbols: BTreeMap<String, Range<usize>> = BTreeMap::new();
    // Unknowns (`local`) become local variables of the generated functions.
    let mut symbol = |cx: &mut Ctx, what: &str, s: &S<String>, local: bool| -> Option<String> {
        let id = cx.ident(what, s)?;
        if let Some(why) = reserved(&id).filter(|_| local) {
            cx.err(s.span(), format!("{what} \"{id}\": {why}"));
            return None;
        }
        if symbols.insert(id.clone(), s.span()).is_some() {
            cx.err(
                s.span(),
                format!("{what} \"{id}\": the symbol is already used"),
            );
            return None;
        }
        Some(id)
    };
    let base_x = symbol(cx, "base coordinate", &b.x, false);
    let base_y = symbol(cx, "base coordinate", &b.y, false);

    // Segment names, then parents.
    let mut index: BTreeMap<String, usize> = BTreeMap::new();
    for (i, s) in raw.segment.iter().enumerate() {
        let s = s.get_ref();
        if let Some(n) = cx.ident("segment name", &s.name) {
            if n == base_name {
                cx.err(
                    s.name.span(),
                    format!("segment \"{n}\": the name is taken by the base point"),
                );
            } else if index.contains_key(&n) {
                cx.err(
                    s.name.span(),
                    format!("segment \"{n}\": duplicate segment name"),
                );
            } else {
                index.insert(n.clone(), i);
            }
        }
    }
    if raw.segment.is_empty() {
        cx.err(base_span.clone(), "the model has no [[segment]]");
    }
    if raw.segment.len() > MAX_SEGMENTS {
        cx.err(
            raw.segment[MAX_SEGMENTS].span(),
            format!(
                "the model has {} segments; at most {MAX_SEGMENTS} are supported",
                raw.segment.len()
            ),
        );
        return None;
    }
    let n = raw.segment.len();
    let mut parent: Vec<Option<Option<usize>>> = vec![None; n];
    for (i, s) in raw.segment.iter().enumerate() {
        let s = s.get_ref();
        let p = s.parent.get_ref();
        if *p == base_name {
            parent[i] = Some(None);
        } else if let Some(&j) = index.get(p) {
            if j == i {
                cx.err(
                    s.parent.span(),
                    format!(
                        "segment \"{}\": a segment cannot be its own parent",
                        s.name.get_ref()
                    ),
                );
            } else {
                parent[i] = Some(Some(j));
            }
        } else {
            cx.err(
                s.parent.span(),
                format!(
                    "segment \"{}\": unknown parent \"{p}\" (not a segment, nor the base point \"{base_name}\")",
                    s.name.get_ref()
                ),
            );
        }
    }
    // Exactly one root; no cycles.
    let roots: Vec<usize> = (0..n).filter(|&i| parent[i] == Some(None)).collect();
    if n > 0 && roots.is_empty() && parent.iter().all(|p| p.is_some()) {
        cx.err(
            base_span.clone(),
            format!("no segment has the base point \"{base_name}\" as parent"),
        );
    }
    for &r in roots.iter().skip(1) {
        cx.err(
            raw.segment[r].get_ref().parent.span(),
            format!(
                "segment \"{}\": only one segment may hang on the base point (\"{}\" does); attach it to that segment with `attach`",
                raw.segment[r].get_ref().name.get_ref(),
                raw.segment[roots[0]].get_ref().name.get_ref()
            ),
        );
    }
    let mut order: Vec<usize> = Vec::new();
    if parent.iter().all(|p| p.is_some()) {
        // Topological order from the root; what is not reached is on a cycle.
        let mut placed = vec![false; n];
        let mut frontier: Vec<usize> = roots.clone();
        while let Some(i) = frontier.first().copied() {
            frontier.remove(0);
            if placed[i] {
                continue;
            }
            placed[i] = true;
            order.push(i);
            frontier.extend((0..n).filter(|&c| parent[c] == Some(Some(i))));
        }
        if let Some(i) = placed.iter().position(|p| !p) {
            {
                let s = raw.segment[i].get_ref();
                cx.err(
                    s.parent.span(),
                    format!("segment \"{}\": the parent chain is a cycle and never reaches the base point", s.name.get_ref()),
                );
            }
        }
    }

    // Segment data.
    let mut segs: Vec<Option<Segment>> = Vec::new();
    let mut lengths: Vec<Option<Rational>> = vec![None; n];
    let mut attachments: Vec<(usize, usize, (Rational, Range<usize>))> = Vec::new();
    for (i, s) in raw.segment.iter().enumerate() {
        let sn = s.get_ref().name.get_ref().clone();
        let what = |f: &str| format!("segment \"{sn}\": {f}");
        let r = s.get_ref();
        let length = cx
            .quantity(&what("length"), &r.length, Dim::LENGTH)
            .map(|q| q.value);
        let length = length.filter(|&l| {
            if l <= Rational::ZERO {
                cx.err(r.length.span(), what("length must be > 0 m"));
            }
            l > Rational::ZERO
        });
        lengths[i] = length;
        let direction = match r.direction.get_ref().as_str() {
            "up" => Some(Direction::Up),
            "down" => Some(Direction::Down),
            d => {
                cx.err(
                    r.direction.span(),
                    what(&format!("direction \"{d}\" must be \"up\" or \"down\"")),
                );
                None
            }
        };
        let angle = symbol(cx, &what("angle"), &r.angle, false);
        // Mass, com and inertia: given directly or combined from parts.
        let (mass, com, inertia) = if r.part.is_empty() {
            let need = |cx: &mut Ctx, f: &str, v: &Option<S<String>>, dim| match v {
                Some(v) => cx.quantity(&what(f), v, dim).map(|q| (q.value, v.span())),
                None => {
                    cx.err(
                        s.span(),
                        what(&format!("missing field `{f}` (or give [[segment.part]]s)")),
                    );
                    None
                }
            };
            (
                need(cx, "mass", &r.mass, Dim::MASS),
                need(cx, "com", &r.com, Dim::LENGTH),
                need(cx, "inertia", &r.inertia, Dim::INERTIA),
            )
        } else {
            for (f, v) in [("mass", &r.mass), ("com", &r.com), ("inertia", &r.inertia)] {
                if let Some(v) = v {
                    cx.err(
                        v.span(),
                        what(&format!(
                            "`{f}` is computed from the parts; remove it or the parts"
                        )),
                    );
                }
            }
            combine_parts(cx, &sn, &r.part)
        };
        if let Some((m, sp)) = &mass {
            if *m <= Rational::ZERO {
                cx.err(sp.clone(), what("mass must be > 0 kg"));
            }
        }
        if let (Some((c, sp)), Some(l)) = (&com, length) {
            if c.is_negative() || *c > l {
                cx.err(
                    sp.clone(),
                    what(&format!(
                        "centre of mass {} m lies outside the segment [0, {} m]",
                        c.to_f64(),
                        l.to_f64()
                    )),
                );
            }
        }
        if let Some((j, sp)) = &inertia {
            if j.is_negative() {
                cx.err(sp.clone(), what("inertia must be ≥ 0 kg·m^2"));
            }
        }
        let limits = r.limits.as_ref().and_then(|l| {
            let lim = l.get_ref();
            let lo = cx.quantity(&what("lower limit"), &lim.min, Dim::NONE);
            let hi = cx.quantity(&what("upper limit"), &lim.max, Dim::NONE);
            let (lo, hi) = (lo?.radians(), hi?.radians());
            if lo > hi {
                cx.err(
                    l.span(),
                    what(&format!("limits have min {lo:.4} rad > max {hi:.4} rad")),
                );
                return None;
            }
            Some((lo, hi))
        });
        let is_root = parent[i] == Some(None);
        let joint = match (&r.joint, is_root) {
            (Some(j), true) => {
                cx.err(j.span(), what("the segment on the base point has no joint (the base is a point); remove `joint`"));
                None
            }
            (None, false) if parent[i].is_some() => {
                cx.err(
                    s.span(),
                    what("missing field `joint` (every segment but the root has a joint)"),
                );
                None
            }
            (Some(j), false) => {
                let j = j.get_ref();
                let jn = cx.ident(&what("joint name"), &j.name);
                let mo = symbol(cx, &what("joint moment"), &j.moment, true);
                let angle = j
                    .angle
                    .as_ref()
                    .and_then(|a| symbol(cx, &what("joint angle"), a, true));
                let span = cx.at(j.moment.span());
                jn.zip(mo).map(|(name, moment)| Joint {
                    name,
                    moment,
                    angle,
                    span,
                })
            }
            _ => None,
        };
        let attach = match (&r.attach, is_root) {
            (Some(a), true) => {
                cx.err(
                    a.span(),
                    what("the segment on the base point cannot have `attach`"),
                );
                None
            }
            (Some(a), false) => cx
                .quantity(&what("attach"), a, Dim::LENGTH)
                .map(|q| (q.value, a.span())),
            _ => None,
        };
        let first_part = r.part.first().map(|p| p.span());
        let value_span = |v: &Option<S<String>>| {
            v.as_ref()
                .map(|v| v.span())
                .or(first_part.clone())
                .unwrap_or_else(|| s.span())
        };
        let spans = SegmentSpans {
            name: cx.at(r.name.span()),
            angle: cx.at(r.angle.span()),
            mass: cx.at(value_span(&r.mass)),
            length: cx.at(r.length.span()),
            com: cx.at(value_span(&r.com)),
            inertia: cx.at(value_span(&r.inertia)),
            attach: cx.at(r.attach.as_ref().map_or(r.name.span(), |a| a.span())),
        };
        segs.push(Some(Segment {
            name: sn.clone(),
            parent: parent[i].flatten(),
            attach: attach.as_ref().map(|a| a.0),
            direction: direction.unwrap_or(Direction::Up),
            angle: angle.unwrap_or_default(),
            mass: mass.map_or(Rational::ONE, |m| m.0),
            length: length.unwrap_or(Rational::ONE),
            com: com.map_or(Rational::ZERO, |c| c.0),
            inertia: inertia.map_or(Rational::ZERO, |j| j.0),
            limits,
            joint,
            spans,
        }));
        if let (Some(a), Some(Some(p))) = (attach, parent[i]) {
            attachments.push((i, p, a));
        }
    }
    // Attachment points against the parents' lengths, all known by now.
    for (i, p, (a, sp)) in attachments {
        if let Some(pl) = lengths[p] {
            if a.is_negative() || a > pl {
                let sn = raw.segment[i].get_ref().name.get_ref();
                cx.err(
                    sp,
                    format!(
                        "segment \"{sn}\": attach point {} m lies outside the parent [0, {} m]",
                        a.to_f64(),
                        pl.to_f64()
                    ),
                );
            }
        }
    }

    // Contacts.
    if raw.contact.is_empty() {
        cx.err(
            base_span.clone(),
            "the model has no [[contact]]: the ground reaction needs a contact",
        );
    }
    let mut contacts = Vec::new();
    let mut contact_names: BTreeMap<String, ()> = BTreeMap::new();
    for c in &raw.contact {
        let r = c.get_ref();
        let load = r.load.as_ref().is_some_and(|l| *l.get_ref());
        let name = r.name.as_ref().and_then(|n| {
            let id = cx.ident("contact name", n)?;
            if contact_names.insert(id.clone(), ()).is_some() {
                cx.err(
                    n.span(),
                    format!("contact \"{id}\": duplicate contact name"),
                );
                return None;
            }
            Some(id)
        });
        if load && r.name.is_none() {
            cx.err(
                c.span(),
                "contact: a load contact (`load = true`) needs a `name`",
            );
        }
        let seg = match index.get(r.segment.get_ref()) {
            Some(&i) => Some(i),
            None => {
                cx.err(
                    r.segment.span(),
                    format!("contact: unknown segment \"{}\"", r.segment.get_ref()),
                );
                None
            }
        };
        let at = cx
            .quantity("contact: at", &r.at, Dim::LENGTH)
            .map(|q| q.value);
        if let (Some(i), Some(a)) = (seg, at) {
            if let Some(l) = lengths[i] {
                if a.is_negative() || a > l {
                    cx.err(
                        r.at.span(),
                        format!(
                            "contact: point {} m lies outside segment \"{}\" [0, {} m]",
                            a.to_f64(),
                            r.segment.get_ref(),
                            l.to_f64()
                        ),
                    );
                }
            }
        }
        // The names of the reactions (unknowns) or of the loads (inputs);
        // a load contact's default names are NAME_fx, NAME_fy, NAME_m.
        let mut component = |field: &Option<S<String>>, what: &str, suffix: &str| match field {
            Some(s) => symbol(cx, &format!("contact {what}"), s, true),
            None if load => {
                let id = format!("{}_{suffix}", name.as_deref()?);
                let sp = r.name.as_ref().map_or(c.span(), |n| n.span());
                symbol(cx, &format!("contact {what}"), &S::new(sp, id), true)
            }
            None => None,
        };
        let fx = component(&r.force_x, "force_x", "fx");
        let fy = component(&r.force_y, "force_y", "fy");
        let mo = component(&r.moment, "moment", "m");
        if !load && r.force_x.is_none() && r.force_y.is_none() && r.moment.is_none() {
            cx.err(
                c.span(),
                "contact: names no unknown reaction (give force_x, force_y and/or moment, or make it a load contact with `load = true`)",
            );
        }
        let name_at = |v: &Option<S<String>>| v.as_ref().map_or(r.segment.span(), |v| v.span());
        let spans = ContactSpans {
            segment: cx.at(r.segment.span()),
            at: cx.at(r.at.span()),
            force_x: cx.at(name_at(&r.force_x)),
            force_y: cx.at(name_at(&r.force_y)),
            moment: cx.at(name_at(&r.moment)),
        };
        if let (Some(segment), Some(at)) = (seg, at) {
            // An unnamed contact's point is the derived parameter d_SEG: one
            // per segment, so a second unnamed point inside the same segment
            // needs a name (which makes it d_NAME).
            let inner = |a: Rational| !a.is_zero() && Some(a) != lengths[segment];
            if inner(at) && name.is_none() {
                if let Some(first) = contacts.iter().find(|c: &&Contact| {
                    c.segment == segment && c.name.is_none() && inner(c.at) && c.at != at
                }) {
                    cx.err(
                        r.at.span(),
                        format!(
                            "contact: segment \"{}\" already has a contact at {} m ({}); the derived parameter d_{} can name only one point inside a segment (name the contact to give it its own, d_NAME)",
                            r.segment.get_ref(),
                            first.at.to_f64(),
                            first.spans.at,
                            r.segment.get_ref()
                        ),
                    );
                }
            }
            if !load || (fx.is_some() && fy.is_some() && mo.is_some()) {
                contacts.push(Contact {
                    name,
                    load,
                    segment,
                    at,
                    force_x: fx,
                    force_y: fy,
                    moment: mo,
                    spans,
                });
            }
        }
    }
    let mut references = Vec::new();
    for rf in &raw.reference {
        let r = rf.get_ref();
        let seg = index.get(r.segment.get_ref()).copied();
        if seg.is_none() {
            cx.err(
                r.segment.span(),
                format!("reference: unknown segment \"{}\"", r.segment.get_ref()),
            );
        }
        let v = cx.quantity("reference value", &r.value, Dim::MASS_LENGTH);
        if let (Some(segment), Some(v)) = (seg, v) {
            references.push(Reference {
                name: r.name.get_ref().clone(),
                segment,
                value: v.value,
                note: r
                    .note
                    .as_ref()
                    .map(|n| n.get_ref().clone())
                    .unwrap_or_default(),
            });
        }
    }

    if !cx.errors.is_empty() {
        return None;
    }
    // Reorder segments topologically (parents first) and remap indices.
    let mut new_of = vec![0; n];
    for (k, &i) in order.iter().enumerate() {
        new_of[i] = k;
    }
    let segments: Vec<Segment> = order
        .iter()
        .map(|&i| {
            let mut s = segs[i].clone().unwrap();
            s.parent = s.parent.map(|p| new_of[p]);
            s
        })
        .collect();
    for c in &mut contacts {
        c.segment = new_of[c.segment];
    }
    for r in &mut references {
        r.segment = new_of[r.segment];
    }
    let landing = raw
        .landing
        .as_ref()
        .and_then(|l| check_landing(cx, l, &segments, &contacts));
    if !cx.errors.is_empty() {
        return None;
    }
    Some(Model {
        name: name?,
        title: m.title.map(|t| t.into_inner()).unwrap_or_default(),
        source: m.source.into_inner(),
        path: cx.file.to_string(),
        gravity: gravity?,
        base_name,
        base_x: base_x?,
        base_y: base_y?,
        segments,
        contacts,
        references,
        spans: model_spans,
        landing,
    })
}

/// Checks a `[landing]` section against the (checked, reordered) segments
/// and contacts: every role names a segment, no segment plays two roles,
/// every other segment is locked to a role and hangs rigidly from it (its
/// parent is the role's segment or locked to the same role), and the body
/// has the paper's shape (Fig. 3): the thigh hangs from the base point (the
/// hip A), the shank from the thigh's distal end (the knee B), the foot
/// from the shank's (the ankle D); torso and arms point `up`, the leg
/// segments `down`; the reaction contact is on the foot at the ankle (0 m)
/// and names R_x, R_y and the ground moment.
fn check_landing(
    cx: &mut Ctx,
    raw: &S<RawLanding>,
    segments: &[Segment],
    contacts: &[Contact],
) -> Option<Landing> {
    let at = raw.span();
    let l = raw.get_ref();
    let fields = [&l.torso, &l.arms, &l.thigh, &l.shank, &l.foot];
    let find = |name: &str| segments.iter().position(|s| s.name == name);
    let mut roles = [usize::MAX; 5];
    let mut ok = true;
    for (r, f) in fields.iter().enumerate() {
        let role = LANDING_ROLES[r];
        match find(f.get_ref()) {
            None => {
                cx.err(
                    f.span(),
                    format!("landing: {role} = \"{}\": unknown segment", f.get_ref()),
                );
                ok = false;
            }
            Some(i) => {
                if let Some(other) = roles[..r].iter().position(|&j| j == i) {
                    cx.err(
                        f.span(),
                        format!(
                            "landing: segment \"{}\" already plays the role {}; each role needs its own segment",
                            f.get_ref(),
                            LANDING_ROLES[other]
                        ),
                    );
                    ok = false;
                }
                roles[r] = i;
            }
        }
    }
    if !ok {
        return None;
    }
    let mut role_of: Vec<Option<usize>> = vec![None; segments.len()];
    for (r, &i) in roles.iter().enumerate() {
        role_of[i] = Some(r);
    }
    for (seg, role) in &l.locked {
        let Some(r) = LANDING_ROLES.iter().position(|n| n == role.get_ref()) else {
            cx.err(
                role.span(),
                format!(
                    "landing: locked {seg} = \"{}\": not a role (one of {})",
                    role.get_ref(),
                    LANDING_ROLES.join(", ")
                ),
            );
            ok = false;
            continue;
        };
        match find(seg) {
            None => {
                cx.err(
                    role.span(),
                    format!("landing: locked segment \"{seg}\": unknown segment"),
                );
                ok = false;
            }
            Some(i) if roles.contains(&i) => {
                cx.err(
                    role.span(),
                    format!("landing: segment \"{seg}\" plays a role and cannot be locked"),
                );
                ok = false;
            }
            Some(i) => role_of[i] = Some(r),
        }
    }
    if !ok {
        return None;
    }
    let free: Vec<&str> = segments
        .iter()
        .zip(&role_of)
        .filter(|(_, r)| r.is_none())
        .map(|(s, _)| s.name.as_str())
        .collect();
    if !free.is_empty() {
        cx.err(
            at.clone(),
            format!(
                "landing: segment{} {} neither play{} a role nor {} locked to one (add {} to `locked`, e.g. locked = {{ {} = \"torso\" }})",
                if free.len() == 1 { "" } else { "s" },
                free.iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(", "),
                if free.len() == 1 { "s" } else { "" },
                if free.len() == 1 { "is" } else { "are" },
                if free.len() == 1 { "it" } else { "them" },
                free[0]
            ),
        );
        return None;
    }
    let role_of: Vec<usize> = role_of.into_iter().map(|r| r.unwrap_or(0)).collect();
    // A locked segment moves rigidly with its role's segment only if the
    // chain between them is locked too.
    for (seg, role) in &l.locked {
        let i = find(seg).unwrap_or(0);
        let r = role_of[i];
        let rigid = segments[i]
            .parent
            .is_some_and(|p| p == roles[r] || (role_of[p] == r && !roles.contains(&p)));
        if !rigid {
            cx.err(
                role.span(),
                format!(
                    "landing: locked segment \"{seg}\" must hang from the {} segment \"{}\" or from a segment locked to {} (it would not move rigidly with it)",
                    LANDING_ROLES[r], segments[roles[r]].name, LANDING_ROLES[r]
                ),
            );
            ok = false;
        }
    }
    // The paper's shape.
    let attach = |i: usize| match (segments[i].parent, segments[i].attach) {
        (None, _) => Rational::ZERO,
        (Some(p), None) => segments[p].length,
        (Some(_), Some(a)) => a,
    };
    let at_base = |i: usize| {
        let mut k = Some(i);
        while let Some(j) = k {
            if segments[j].parent.is_some() && !attach(j).is_zero() {
                return false;
            }
            k = segments[j].parent;
        }
        true
    };
    let [torso, _, thigh, shank, foot] = roles;
    let span_of = |r: usize| fields[r].span();
    if segments[torso].parent.is_some() {
        cx.err(
            span_of(0),
            format!(
                "landing: the torso \"{}\" must be the segment on the base point (the hip A of eqs 8–10)",
                segments[torso].name
            ),
        );
        ok = false;
    }
    if !at_base(thigh) {
        cx.err(
            span_of(2),
            format!(
                "landing: the thigh \"{}\" must start at the base point (the hip A of eqs 8–10): its parent chain must be attached at 0 m",
                segments[thigh].name
            ),
        );
        ok = false;
    }
    for (r, child, parent, joint) in [(3, shank, thigh, "knee B"), (4, foot, shank, "ankle D")] {
        if segments[child].parent != Some(parent) || attach(child) != segments[parent].length {
            cx.err(
                span_of(r),
                format!(
                    "landing: the {} \"{}\" must hang from the distal end of the {} \"{}\" (the {joint} of eqs 8–10)",
                    LANDING_ROLES[r], segments[child].name, LANDING_ROLES[r - 1], segments[parent].name
                ),
            );
            ok = false;
        }
    }
    for (r, want) in [
        (0, Direction::Up),
        (1, Direction::Up),
        (2, Direction::Down),
        (3, Direction::Down),
        (4, Direction::Down),
    ] {
        if segments[roles[r]].direction != want {
            cx.err(
                span_of(r),
                format!(
                    "landing: the {} \"{}\" must point {} (direction = \"{}\"), as in the paper's Fig. 3",
                    LANDING_ROLES[r],
                    segments[roles[r]].name,
                    if want == Direction::Up { "up" } else { "down" },
                    if want == Direction::Up { "up" } else { "down" }
                ),
            );
            ok = false;
        }
    }
    let reaction = contacts.iter().find(|c| !c.load);
    let good = reaction.is_some_and(|c| {
        c.segment == foot
            && c.at.is_zero()
            && c.force_x.is_some()
            && c.force_y.is_some()
            && c.moment.is_some()
    });
    if !good {
        cx.err(
            at.clone(),
            format!(
                "landing: the paper's landing needs a reaction [[contact]] on the foot \"{}\" at \"0 m\" (the ankle D) naming force_x, force_y and moment",
                segments[foot].name
            ),
        );
        ok = false;
    }
    ok.then(|| Landing {
        roles,
        role_of,
        span: cx.at(at),
    })
}

type Located = Option<(Rational, Range<usize>)>;

/// Mass, centre of mass and inertia of a segment made of parts
/// (parallel-axis theorem, exact).
fn combine_parts(cx: &mut Ctx, seg: &str, parts: &[S<RawPart>]) -> (Located, Located, Located) {
    let mut ok = true;
    let mut data = Vec::new();
    for p in parts {
        let r = p.get_ref();
        let what = |f: &str| format!("segment \"{seg}\", part \"{}\": {f}", r.name.get_ref());
        let m = cx.quantity(&what("mass"), &r.mass, Dim::MASS);
        let c = cx.quantity(&what("com"), &r.com, Dim::LENGTH);
        let j = cx.quantity(&what("inertia"), &r.inertia, Dim::INERTIA);
        match (m, c, j) {
            (Some(m), Some(c), Some(j)) => {
                if m.value <= Rational::ZERO {
                    cx.err(r.mass.span(), what("mass must be > 0 kg"));
                    ok = false;
                }
                if j.value.is_negative() {
                    cx.err(r.inertia.span(), what("inertia must be ≥ 0 kg·m^2"));
                    ok = false;
                }
                data.push((m.value, c.value, j.value));
            }
            _ => ok = false,
        }
    }
    if !ok {
        return (None, None, None);
    }
    let span = parts[0].span();
    // Σm, Σm·c / Σm and Σ(I + m(c − com)²), exactly; values too long to
    // combine in i128 are an error, not a rounding.
    let combined = (|| {
        let mass = data
            .iter()
            .try_fold(Rational::ZERO, |a, d| a.checked_add(d.0))?;
        let moment = data
            .iter()
            .try_fold(Rational::ZERO, |a, d| a.checked_add(d.0.checked_mul(d.1)?))?;
        let com = moment.checked_div(mass)?;
        let inertia = data.iter().try_fold(Rational::ZERO, |a, d| {
            let off = d.1.checked_add(-com)?;
            a.checked_add(d.2)?
                .checked_add(d.0.checked_mul(off.checked_mul(off)?)?)
        })?;
        Some((mass, com, inertia))
    })();
    let Some((mass, com, inertia)) = combined else {
        cx.err(span, format!("segment \"{seg}\": the parts' values are too long to combine exactly; shorten their decimals"));
        return (None, None, None);
    };
    (
        Some((mass, span.clone())),
        Some((com, span.clone())),
        Some((inertia, span)),
    )
}
