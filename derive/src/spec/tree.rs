//! The tree passes: segment names, parents, the one root on the base point,
//! no cycles, and the topological order (parents before children) the
//! [`super::Model`] lists its segments in.

use super::context::Ctx;
use super::raw::{RawSegment, S};
use super::{Segment, MAX_SEGMENTS};
use std::collections::BTreeMap;
use std::ops::Range;

/// The index of every well-named segment by its name (in spec order);
/// `None` when the model has more than [`MAX_SEGMENTS`] segments, after
/// which nothing more is checked.
pub(super) fn names(
    cx: &mut Ctx,
    segments: &[S<RawSegment>],
    base_name: &str,
    base_span: &Range<usize>,
) -> Option<BTreeMap<String, usize>> {
    let mut index: BTreeMap<String, usize> = BTreeMap::new();
    for (i, s) in segments.iter().enumerate() {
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
    if segments.is_empty() {
        cx.err(base_span.clone(), "the model has no [[segment]]");
    }
    if segments.len() > MAX_SEGMENTS {
        cx.err(
            segments[MAX_SEGMENTS].span(),
            format!(
                "the model has {} segments; at most {MAX_SEGMENTS} are supported",
                segments.len()
            ),
        );
        return None;
    }
    Some(index)
}

/// The parent of every segment (spec order): `Some(None)` for the base
/// point, `Some(Some(j))` for segment `j`, `None` where it is in error.
pub(super) fn parents(
    cx: &mut Ctx,
    segments: &[S<RawSegment>],
    index: &BTreeMap<String, usize>,
    base_name: &str,
) -> Vec<Option<Option<usize>>> {
    let mut parent: Vec<Option<Option<usize>>> = vec![None; segments.len()];
    for (i, s) in segments.iter().enumerate() {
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
    parent
}

/// Exactly one root, no cycles: the segments' topological order from the
/// root (spec indices), empty when a parent is in error.
pub(super) fn order(
    cx: &mut Ctx,
    segments: &[S<RawSegment>],
    parent: &[Option<Option<usize>>],
    base_name: &str,
    base_span: &Range<usize>,
) -> Vec<usize> {
    let n = segments.len();
    let roots: Vec<usize> = (0..n).filter(|&i| parent[i] == Some(None)).collect();
    if n > 0 && roots.is_empty() && parent.iter().all(|p| p.is_some()) {
        cx.err(
            base_span.clone(),
            format!("no segment has the base point \"{base_name}\" as parent"),
        );
    }
    for &r in roots.iter().skip(1) {
        cx.err(
            segments[r].get_ref().parent.span(),
            format!(
                "segment \"{}\": only one segment may hang on the base point (\"{}\" does); attach it to that segment with `attach`",
                segments[r].get_ref().name.get_ref(),
                segments[roots[0]].get_ref().name.get_ref()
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
            let s = segments[i].get_ref();
            cx.err(
                s.parent.span(),
                format!(
                    "segment \"{}\": the parent chain is a cycle and never reaches the base point",
                    s.name.get_ref()
                ),
            );
        }
    }
    order
}

/// The segments in topological `order`, their parents renumbered, and the
/// map from spec indices to the new ones (for the contacts and references).
pub(super) fn reorder(order: &[usize], segs: &[Segment]) -> (Vec<Segment>, Vec<usize>) {
    let mut new_of = vec![0; segs.len()];
    for (k, &i) in order.iter().enumerate() {
        new_of[i] = k;
    }
    let segments = order
        .iter()
        .map(|&i| {
            let mut s = segs[i].clone();
            s.parent = s.parent.map(|p| new_of[p]);
            s
        })
        .collect();
    (segments, new_of)
}
