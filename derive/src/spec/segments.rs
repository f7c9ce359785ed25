//! The segment pass: each segment's length, direction, angle coordinate,
//! mass, centre of mass and inertia ([`super::mass`]), limits
//! ([`super::limits`]), joint ([`super::joints`]) and attachment, then the
//! attachment points against the parents' lengths.
//!
//! A segment's values are checked in one go, in this order, because the
//! angle and the joint's symbols enter the one namespace in spec order:
//! which of two equal symbols is the duplicate depends on it.

use super::context::{Ctx, Namespace};
use super::raw::{RawSegment, S};
use super::{joints, limits, mass, Direction, Segment, SegmentSpans};
use crate::rational::Rational;
use crate::units::Dim;
use std::ops::Range;

/// A value with the byte span it is written at.
pub(super) type Located = Option<(Rational, Range<usize>)>;

/// The checked segments in spec order (defaults where a value is in error).
pub(super) struct Segments {
    pub(super) segs: Vec<Segment>,
    /// Each segment's length, `None` where it is in error.
    pub(super) lengths: Vec<Option<Rational>>,
    /// (segment, parent, attachment along the parent) of the segments with
    /// an `attach` value, checked by [`attachments`].
    pub(super) attachments: Vec<(usize, usize, (Rational, Range<usize>))>,
}

/// Checks every segment's values, given its parent from
/// [`super::tree::parents`].
pub(super) fn segments(
    cx: &mut Ctx,
    ns: &mut Namespace,
    raw: &[S<RawSegment>],
    parent: &[Option<Option<usize>>],
) -> Segments {
    let mut segs: Vec<Segment> = Vec::new();
    let mut lengths: Vec<Option<Rational>> = vec![None; raw.len()];
    let mut attachments = Vec::new();
    for (i, s) in raw.iter().enumerate() {
        let sn = s.get_ref().name.get_ref().clone();
        let what = |f: &str| format!("segment \"{sn}\": {f}");
        let r = s.get_ref();
        let length = length(cx, r, &what);
        lengths[i] = length;
        let direction = direction(cx, r, &what);
        let angle = ns.declare(cx, &what("angle"), &r.angle, false);
        let (mass, com, inertia) = mass::mass(cx, s, &sn, length, &what);
        let limits = limits::limits(cx, &r.limits, &what);
        let joint = joints::joint(cx, ns, s, parent[i], &what);
        let attach = attach(cx, r, parent[i], &what);
        let spans = spans(cx, s);
        segs.push(Segment {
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
        });
        if let (Some(a), Some(Some(p))) = (attach, parent[i]) {
            attachments.push((i, p, a));
        }
    }
    Segments {
        segs,
        lengths,
        attachments,
    }
}

/// The length, > 0 m.
fn length(cx: &mut Ctx, r: &RawSegment, what: &impl Fn(&str) -> String) -> Option<Rational> {
    let length = cx
        .quantity(&what("length"), &r.length, Dim::LENGTH)
        .map(|q| q.value);
    length.filter(|&l| {
        if l <= Rational::ZERO {
            cx.err(r.length.span(), what("length must be > 0 m"));
        }
        l > Rational::ZERO
    })
}

/// Which way φ = 0 points: "up" or "down".
fn direction(cx: &mut Ctx, r: &RawSegment, what: &impl Fn(&str) -> String) -> Option<Direction> {
    match r.direction.get_ref().as_str() {
        "up" => Some(Direction::Up),
        "down" => Some(Direction::Down),
        d => {
            cx.err(
                r.direction.span(),
                what(&format!("direction \"{d}\" must be \"up\" or \"down\"")),
            );
            None
        }
    }
}

/// The attachment along the parent; the root has none.
fn attach(
    cx: &mut Ctx,
    r: &RawSegment,
    parent: Option<Option<usize>>,
    what: &impl Fn(&str) -> String,
) -> Located {
    let is_root = parent == Some(None);
    match (&r.attach, is_root) {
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
    }
}

/// Where the segment's values are written: mass, com and inertia at the
/// first part when they are combined from parts.
fn spans(cx: &Ctx, s: &S<RawSegment>) -> SegmentSpans {
    let r = s.get_ref();
    let first_part = r.part.first().map(|p| p.span());
    let value_span = |v: &Option<S<String>>| {
        v.as_ref()
            .map(|v| v.span())
            .or(first_part.clone())
            .unwrap_or_else(|| s.span())
    };
    SegmentSpans {
        name: cx.at(r.name.span()),
        angle: cx.at(r.angle.span()),
        mass: cx.at(value_span(&r.mass)),
        length: cx.at(r.length.span()),
        com: cx.at(value_span(&r.com)),
        inertia: cx.at(value_span(&r.inertia)),
        attach: cx.at(r.attach.as_ref().map_or(r.name.span(), |a| a.span())),
    }
}

/// The attachment points against the parents' lengths, all known once
/// every segment is checked: 0 ≤ attach ≤ parent length.
pub(super) fn attachments(
    cx: &mut Ctx,
    raw: &[S<RawSegment>],
    lengths: &[Option<Rational>],
    attachments: Vec<(usize, usize, (Rational, Range<usize>))>,
) {
    for (i, p, (a, sp)) in attachments {
        if let Some(pl) = lengths[p] {
            if a.is_negative() || a > pl {
                let sn = raw[i].get_ref().name.get_ref();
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
}
