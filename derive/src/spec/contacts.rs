//! The contact pass: the points where the ground (or a known load) acts,
//! and the names of their unknown reactions (R_x, R_y and a moment, the
//! paper's eq. (2)) or of their known loads (a load contact).

use super::context::{Ctx, Namespace};
use super::raw::{RawContact, S};
use super::{Contact, ContactSpans};
use crate::rational::Rational;
use crate::units::Dim;
use std::collections::BTreeMap;
use std::ops::Range;

/// Checks every contact against the segments (`index` by name, their
/// checked `lengths`) and declares its reactions or loads.
pub(super) fn contacts(
    cx: &mut Ctx,
    ns: &mut Namespace,
    raw: &[S<RawContact>],
    index: &BTreeMap<String, usize>,
    lengths: &[Option<Rational>],
    base_span: &Range<usize>,
) -> Vec<Contact> {
    if raw.is_empty() {
        cx.err(
            base_span.clone(),
            "the model has no [[contact]]: the ground reaction needs a contact",
        );
    }
    let mut contacts = Vec::new();
    let mut contact_names: BTreeMap<String, ()> = BTreeMap::new();
    for c in raw {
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
            Some(s) => ns.declare(cx, &format!("contact {what}"), s, true),
            None if load => {
                let id = format!("{}_{suffix}", name.as_deref()?);
                let sp = r.name.as_ref().map_or(c.span(), |n| n.span());
                ns.declare(cx, &format!("contact {what}"), &S::new(sp, id), true)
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
    contacts
}
