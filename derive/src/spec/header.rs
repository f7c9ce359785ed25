//! The model header pass: the `[model]` table (name, title, source,
//! gravity) and the `[base]` point (its name and the two coordinates X, Y
//! of the paper's q̄ = (φ_1, …, φ_5, X_H, Y_H)).

use super::context::{Ctx, Namespace};
use super::raw::{RawBase, RawModel, S};
use super::ModelSpans;
use crate::rational::Rational;
use crate::units::Dim;
use std::ops::Range;

/// The checked header; a value is `None` where an error was reported.
pub(super) struct Header {
    pub(super) name: Option<String>,
    pub(super) title: String,
    pub(super) source: String,
    pub(super) gravity: Option<Rational>,
    pub(super) base_name: String,
    pub(super) base_x: Option<String>,
    pub(super) base_y: Option<String>,
    pub(super) spans: ModelSpans,
    /// The `[base]` table, where errors about the model as a whole point.
    pub(super) base_span: Range<usize>,
}

/// Checks the header and declares the base coordinates, the first symbols
/// of the namespace.
pub(super) fn header(
    cx: &mut Ctx,
    ns: &mut Namespace,
    model: S<RawModel>,
    base: S<RawBase>,
) -> Header {
    let m = model.into_inner();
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
    let base_span = base.span();
    let b = base.into_inner();
    let spans = ModelSpans {
        name: cx.at(m.name.span()),
        gravity: cx.at(m.gravity.span()),
        base: cx.at(base_span.clone()),
        base_x: cx.at(b.x.span()),
        base_y: cx.at(b.y.span()),
    };
    let base_name = b.name.get_ref().clone();
    let base_x = ns.declare(cx, "base coordinate", &b.x, false);
    let base_y = ns.declare(cx, "base coordinate", &b.y, false);
    Header {
        name,
        title: m.title.map(|t| t.into_inner()).unwrap_or_default(),
        source: m.source.into_inner(),
        gravity,
        base_name,
        base_x,
        base_y,
        spans,
        base_span,
    }
}
