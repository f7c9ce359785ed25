//! The Lagrange equations, the paper's eq. (2) Ψ_k(q_j, q̇_j, q̈_j, R_x, R_y,
//! m_i) = 0: for every coordinate q,
//! d/dt(∂L/∂q̇) − ∂L/∂q = Q_q + Q^load_q with L = T − V.

use super::LagrangeEquation;
use crate::algebra::{Poly, Var};
use std::collections::BTreeMap;

/// The equation of every coordinate q (in order: the angles, then X and Y)
/// from T, V and the generalized forces (`force` of the unknowns,
/// `load_force` of the loads, one per coordinate): the momentum ∂T/∂q̇, its
/// rate d/dt(∂T/∂q̇), ∂L/∂q = ∂T/∂q − ∂V/∂q and the left side
/// E_q = d/dt(∂L/∂q̇) − ∂L/∂q.
pub(super) fn lagrange(
    kinetic: &Poly,
    potential: &Poly,
    force: Vec<Poly>,
    load_force: Vec<Poly>,
) -> Vec<LagrangeEquation> {
    // Each derivative reads only the terms holding its variable (the others
    // differentiate to zero).
    let (at_t, at_v) = (kinetic.occurrences(), potential.occurrences());
    let part = |p: &Poly, at: &BTreeMap<Var, Vec<usize>>, vars: &[Var]| {
        let mut pos: Vec<usize> = vars
            .iter()
            .filter_map(|v| at.get(v))
            .flatten()
            .copied()
            .collect();
        pos.sort_unstable();
        pos.dedup();
        p.select(&pos)
    };
    let mut lagrange = Vec::with_capacity(force.len());
    for (q, (force, load_force)) in force.into_iter().zip(load_force).enumerate() {
        let momentum = part(kinetic, &at_t, &[Var::vel(q)]).diff(Var::vel(q));
        let momentum_rate = momentum.dt();
        let angle = [Var::coord(q), Var::cos(q), Var::sin(q)];
        let dl_dq = part(kinetic, &at_t, &angle)
            .diff_coord(q)
            .sub(&part(potential, &at_v, &angle).diff_coord(q));
        let lhs = momentum_rate.sub(&dl_dq);
        lagrange.push(LagrangeEquation {
            coord: q,
            momentum,
            momentum_rate,
            dl_dq,
            lhs,
            force,
            load_force,
        });
    }
    lagrange
}
