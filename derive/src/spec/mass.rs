//! A segment's mass, centre of mass and moment of inertia: given directly,
//! or combined exactly from its `[[segment.part]]`s (parallel-axis theorem),
//! and their ranges (mass > 0, 0 ≤ com ≤ length, inertia ≥ 0).

use super::context::Ctx;
use super::raw::{RawPart, RawSegment, S};
use super::segments::Located;
use crate::rational::Rational;
use crate::units::Dim;

/// Mass, com and inertia of segment `seg` of checked `length`, each with
/// where it is written (the first part for combined values).
pub(super) fn mass(
    cx: &mut Ctx,
    s: &S<RawSegment>,
    seg: &str,
    length: Option<Rational>,
    what: &impl Fn(&str) -> String,
) -> (Located, Located, Located) {
    let r = s.get_ref();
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
        combine_parts(cx, seg, &r.part)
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
    (mass, com, inertia)
}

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
