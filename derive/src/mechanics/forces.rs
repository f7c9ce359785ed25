//! The generalized forces by virtual work: Q_q of the unknowns (R_x, R_y,
//! the ground moment and the joint moments m_i of the paper's eq. (2)) and
//! Q^load_q of the known loads, the right sides of the Lagrange equations.

use super::kappa;
use crate::algebra::{Poly, Var};
use crate::rational::Rational;
use crate::spec::Model;

/// (Q_q, Q^load_q) for every coordinate q (n angles, then X and Y), each
/// linear in the unknowns or the loads, numbered in the symbol table's
/// order. A contact's force (F_x, F_y) at point p does the virtual work
/// F·∂p/∂q δq; its moment acts on the contact segment. A joint moment acts
/// on the segment (+1) and, in the physical rotation sense, against its
/// parent (−κ_child κ_parent).
pub(super) fn generalized_forces(
    model: &Model,
    contact_points: &[[Poly; 2]],
) -> (Vec<Poly>, Vec<Poly>) {
    let n = model.segments.len();
    let nq = n + 2;
    // A contact's force (F_x, F_y) at point p does the virtual work
    // F·∂p/∂q δq; its moment acts on the contact segment.
    let mut force = vec![Poly::zero(); nq];
    let mut load_force = vec![Poly::zero(); nq];
    let (mut u, mut l) = (0, 0);
    for (c, cp) in model.contacts.iter().zip(contact_points) {
        let (target, counter) = if c.load {
            (&mut load_force, &mut l)
        } else {
            (&mut force, &mut u)
        };
        let var = |i: usize| {
            if c.load {
                Var::load(i)
            } else {
                Var::unknown(i)
            }
        };
        for (k, sym) in [&c.force_x, &c.force_y].into_iter().enumerate() {
            if sym.is_some() {
                for (q, f) in target.iter_mut().enumerate() {
                    *f = f.add(&cp[k].diff_coord(q).mul_var(var(*counter)));
                }
                *counter += 1;
            }
        }
        if c.moment.is_some() {
            target[c.segment] = target[c.segment].add(&Poly::var(var(*counter)));
            *counter += 1;
        }
    }
    for (k, s) in model.segments.iter().enumerate() {
        if s.joint.is_some() {
            let par = s.parent.unwrap();
            let m = Poly::var(Var::unknown(u));
            force[k] = force[k].add(&m);
            let kk = kappa(s.direction) * kappa(model.segments[par].direction);
            force[par] = force[par].add(&m.scale(Rational::int(-kk)));
            u += 1;
        }
    }
    (force, load_force)
}
