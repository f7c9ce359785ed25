//! The mass coefficients M_i of the paper's eq. (14),
//! R_y = M(g + Ÿ) + Σ_i M_i d²(cos φ_i)/dt²: Σ_k m_k y_k = M·Y + Σ_i M_i cos φ_i
//! and Σ_k m_k x_k = M·X + Σ_i Mx_i sin φ_i.

use super::subtree::Subtree;
use super::{param, MassCoefficient, SegmentKinematics, Symbols};
use crate::algebra::{Poly, Var};
use crate::rational::Rational;
use crate::spec::Model;

/// The mass coefficients of the expanded form, from Σ m_k y_k and Σ m_k x_k:
/// M_i the coefficient of cos φ_i in Σ m_k y_k, Mx_i that of sin φ_i in
/// Σ m_k x_k (checked: Σ m_k y_k = M·Y + Σ_i M_i cos φ_i exactly).
pub(super) fn expanded(
    model: &Model,
    sy: &Symbols,
    kin: &[SegmentKinematics],
) -> Vec<MassCoefficient> {
    let p = |name: &str| param(sy, name);
    let n = model.segments.len();
    let m_total = Poly::sum(
        model
            .segments
            .iter()
            .map(|s| p(&format!("m_{}", s.name)))
            .collect::<Vec<_>>()
            .iter(),
    );
    let moment_y = Poly::sum(
        model
            .segments
            .iter()
            .enumerate()
            .map(|(i, s)| p(&format!("m_{}", s.name)).mul(&kin[i].cm[1]))
            .collect::<Vec<_>>()
            .iter(),
    );
    let moment_x = Poly::sum(
        model
            .segments
            .iter()
            .enumerate()
            .map(|(i, s)| p(&format!("m_{}", s.name)).mul(&kin[i].cm[0]))
            .collect::<Vec<_>>()
            .iter(),
    );
    let mass: Vec<MassCoefficient> = (0..n)
        .map(|i| MassCoefficient {
            segment: i,
            vertical: moment_y.coefficient(Var::cos(i)),
            horizontal: moment_x.coefficient(Var::sin(i)),
        })
        .collect();
    // Self-check of the decomposition: Σ m y = M·Y + Σ M_i cos φ_i exactly.
    let rebuilt = mass
        .iter()
        .fold(m_total.mul_var(Var::coord(n + 1)), |a, mc| {
            a.add(&mc.vertical.mul_var(Var::cos(mc.segment)))
        });
    assert_eq!(rebuilt, moment_y, "mass coefficients do not rebuild Σ m y");

    mass
}

/// The mass coefficients of the aggregated form: Σ m_k y_k = μ_root Y +
/// Σ_k σ_k B_k cos φ_k and Σ m_k x_k = μ_root X + Σ_k B_k sin φ_k, so M_k =
/// σ_k B_k and Mx_k = B_k.
pub(super) fn aggregated(model: &Model, st: &Subtree) -> Vec<MassCoefficient> {
    let n = model.segments.len();
    // Σ m_k y_k = μ_root Y + Σ_k σ_k B_k cos φ_k, Σ m_k x_k = μ_root X + Σ_k B_k sin φ_k.
    (0..n)
        .map(|k| MassCoefficient {
            segment: k,
            vertical: Poly::var(st.b[k]).scale(Rational::int(model.segments[k].direction.sign())),
            horizontal: Poly::var(st.b[k]),
        })
        .collect()
}
