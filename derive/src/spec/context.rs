//! What every pass of [`super::check`] shares: the error sink [`Ctx`] (each
//! error at the file, line and column of its value), the value readers that
//! report into it, and the one [`Namespace`] of the spec's symbols.

use super::raw::S;
use super::{check_ident, reserved, Span, SpecError, SpecErrors};
use crate::rational::Rational;
use crate::units::{parse_quantity, Dim, Quantity};
use std::collections::BTreeMap;
use std::ops::Range;

/// The spec being checked and the errors found so far, each with the byte
/// offset it is sorted by.
pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
    src: &'a str,
    pub(super) errors: Vec<(usize, SpecError)>,
    lines: LineIndex,
}

impl<'a> Ctx<'a> {
    pub(super) fn new(file: &'a str, src: &'a str) -> Ctx<'a> {
        Ctx {
            file,
            src,
            errors: Vec::new(),
            lines: LineIndex::new(src),
        }
    }

    /// The errors in source order (a stable sort: errors at one offset keep
    /// the order the passes found them in).
    pub(super) fn finish(mut self) -> SpecErrors {
        self.errors.sort_by_key(|e| e.0);
        SpecErrors(self.errors.into_iter().map(|e| e.1).collect())
    }

    pub(super) fn at(&self, span: Range<usize>) -> Span {
        let (line, col) = self.lines.line_col(self.src, span.start);
        Span { line, col }
    }

    pub(super) fn err(&mut self, span: Range<usize>, message: impl Into<String>) {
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
    pub(super) fn quantity(&mut self, what: &str, s: &S<String>, dim: Dim) -> Option<Quantity> {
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

    pub(super) fn ident(&mut self, what: &str, s: &S<String>) -> Option<String> {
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

/// All symbols share one namespace: coordinates, moments, reactions. A
/// symbol belongs to its first declaration; a later one is an error there.
#[derive(Default)]
pub(super) struct Namespace {
    symbols: BTreeMap<String, Range<usize>>,
}

impl Namespace {
    /// Declares a symbol. Unknowns (`local`) become local variables of the
    /// generated functions, so they may not take its reserved names.
    pub(super) fn declare(
        &mut self,
        cx: &mut Ctx,
        what: &str,
        s: &S<String>,
        local: bool,
    ) -> Option<String> {
        let id = cx.ident(what, s)?;
        if let Some(why) = reserved(&id).filter(|_| local) {
            cx.err(s.span(), format!("{what} \"{id}\": {why}"));
            return None;
        }
        if self.symbols.insert(id.clone(), s.span()).is_some() {
            cx.err(
                s.span(),
                format!("{what} \"{id}\": the symbol is already used"),
            );
            return None;
        }
        Some(id)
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
