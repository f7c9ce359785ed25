//! The reference pass: published values (the paper's M_i of eq. (14)) to
//! set beside the derived mass coefficients.

use super::context::Ctx;
use super::raw::{RawReference, S};
use super::Reference;
use crate::units::Dim;
use std::collections::BTreeMap;

/// Checks every reference's segment and value (kg·m).
pub(super) fn references(
    cx: &mut Ctx,
    raw: &[S<RawReference>],
    index: &BTreeMap<String, usize>,
) -> Vec<Reference> {
    let mut references = Vec::new();
    for rf in raw {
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

    references
}
