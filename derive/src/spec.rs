//! The declarative body spec (`model-spec/*.toml`): parsing and checking.
//!
//! [`parse`] turns TOML text into a checked [`Model`] or a list of
//! [`SpecError`]s, each with the file, line and column of the offending
//! value. The format is documented in `docs/spec-format.md`.
//!
//! serde reads the text into the raw form ([`raw`]); [`check`] then runs
//! the passes, each a function of its own module that takes the raw parts
//! and what earlier passes checked, returns its checked part and reports
//! its errors into the one [`context::Ctx`]: [`header`], the [`tree`]
//! (names, parents, the root, no cycles, the order), the [`segments`]
//! (with their [`mass`], [`limits`] and [`joints`]), the [`contacts`], the
//! [`references`] and, on the reordered segments, the [`landing`]. The
//! errors are sorted by position at the end.

mod contacts;
mod context;
mod header;
mod joints;
mod landing;
mod limits;
mod mass;
mod names;
mod raw;
mod references;
mod segments;
mod tree;

use crate::rational::Rational;
use context::{Ctx, Namespace};
use raw::RawSpec;
use std::fmt;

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

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

pub use names::{check_ident, reserved, MAX_SEGMENTS, MAX_SPEC_BYTES};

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
/// Parses and checks a spec. `file` names it in errors and provenance.
/// A text longer than [`MAX_SPEC_BYTES`] is refused unread.
pub fn parse(file: &str, src: &str) -> Result<Model, SpecErrors> {
    if src.len() > MAX_SPEC_BYTES {
        return Err(too_large(file, Some(src.len())));
    }
    let mut cx = Ctx::new(file, src);
    let raw: RawSpec = match toml::from_str(src) {
        Ok(r) => r,
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            cx.err(span, e.message().trim_end_matches('.').to_string());
            return Err(cx.finish());
        }
    };
    let model = check(&mut cx, raw);
    if cx.errors.is_empty() {
        Ok(model.expect("no errors means a model"))
    } else {
        Err(cx.finish())
    }
}

/// The passes, in the order their errors were always found in (errors at
/// one position keep it); the model only when none reported an error.
fn check(cx: &mut Ctx, raw: RawSpec) -> Option<Model> {
    // All symbols share one namespace: coordinates, moments, reactions.
    let mut ns = Namespace::default();
    let h = header::header(cx, &mut ns, raw.model, raw.base);
    let index = tree::names(cx, &raw.segment, &h.base_name, &h.base_span)?;
    let parent = tree::parents(cx, &raw.segment, &index, &h.base_name);
    let order = tree::order(cx, &raw.segment, &parent, &h.base_name, &h.base_span);
    let segs = segments::segments(cx, &mut ns, &raw.segment, &parent);
    segments::attachments(cx, &raw.segment, &segs.lengths, segs.attachments);
    let mut contacts = contacts::contacts(
        cx,
        &mut ns,
        &raw.contact,
        &index,
        &segs.lengths,
        &h.base_span,
    );
    let mut references = references::references(cx, &raw.reference, &index);

    if !cx.errors.is_empty() {
        return None;
    }
    // Reorder segments topologically (parents first) and remap indices.
    let (segments, new_of) = tree::reorder(&order, &segs.segs);
    for c in &mut contacts {
        c.segment = new_of[c.segment];
    }
    for r in &mut references {
        r.segment = new_of[r.segment];
    }
    let landing = raw
        .landing
        .as_ref()
        .and_then(|l| landing::check_landing(cx, l, &segments, &contacts));
    if !cx.errors.is_empty() {
        return None;
    }
    Some(Model {
        name: h.name?,
        title: h.title,
        source: h.source,
        path: cx.file.to_string(),
        gravity: h.gravity?,
        base_name: h.base_name,
        base_x: h.base_x?,
        base_y: h.base_y?,
        segments,
        contacts,
        references,
        spans: h.spans,
        landing,
    })
}
