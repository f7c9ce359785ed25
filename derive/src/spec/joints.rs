//! A segment's joint with its parent: its name, the symbol of its moment
//! (an unknown m_i of the paper's eq. (2)) and of its optional relative
//! angle. The root, on the base point, has none; every other segment has
//! one.

use super::context::{Ctx, Namespace};
use super::raw::{RawSegment, S};
use super::Joint;

/// The joint of segment `s` whose parent is `parent` (as
/// [`super::tree::parents`] gives it). Called by the segment pass right
/// after the segment's angle, so that the symbols are declared in spec
/// order.
pub(super) fn joint(
    cx: &mut Ctx,
    ns: &mut Namespace,
    s: &S<RawSegment>,
    parent: Option<Option<usize>>,
    what: &impl Fn(&str) -> String,
) -> Option<Joint> {
    let r = s.get_ref();
    let is_root = parent == Some(None);
    match (&r.joint, is_root) {
        (Some(j), true) => {
            cx.err(j.span(), what("the segment on the base point has no joint (the base is a point); remove `joint`"));
            None
        }
        (None, false) if parent.is_some() => {
            cx.err(
                s.span(),
                what("missing field `joint` (every segment but the root has a joint)"),
            );
            None
        }
        (Some(j), false) => {
            let j = j.get_ref();
            let jn = cx.ident(&what("joint name"), &j.name);
            let mo = ns.declare(cx, &what("joint moment"), &j.moment, true);
            let angle = j
                .angle
                .as_ref()
                .and_then(|a| ns.declare(cx, &what("joint angle"), a, true));
            let span = cx.at(j.moment.span());
            jn.zip(mo).map(|(name, moment)| Joint {
                name,
                moment,
                angle,
                span,
            })
        }
        _ => None,
    }
}
