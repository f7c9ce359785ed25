//! A segment's limits: the admissible range of its angle, the paper's
//! constraints f_i(q̄) ≤ 0 of eq. (7), in radians (given in rad or deg).

use super::context::Ctx;
use super::raw::{RawLimits, S};
use crate::units::Dim;

/// The limits (min, max) in radians, min ≤ max; `None` when there are none
/// or they are in error.
pub(super) fn limits(
    cx: &mut Ctx,
    limits: &Option<S<RawLimits>>,
    what: &impl Fn(&str) -> String,
) -> Option<(f64, f64)> {
    limits.as_ref().and_then(|l| {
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
    })
}
