//! Kinematics: the positions of the joints, centres of mass and contact
//! points of the rod system (the paper's Fig. 3, generalized to a tree),
//! and the centres of mass' velocities, in the coordinates q̄ = (φ_1, …,
//! φ_n, X, Y) that the Lagrange equations (2) are written in. The paper
//! prints no formula for them.

use super::symbols::contact_param;
use super::{param, SegmentKinematics, Symbols};
use crate::algebra::{Poly, Var};
use crate::rational::Rational;
use crate::spec::Model;

/// The positions of a model.
pub(super) struct Kinematics {
    pub(super) segments: Vec<SegmentKinematics>,
    /// The attachment of each segment along its parent (zero for the root).
    pub(super) lever: Vec<Poly>,
    /// Each contact's point (x, y) (m).
    pub(super) contact_points: Vec<[Poly; 2]>,
}

/// With the unit vectors u_i = (sin φ_i, σ_i cos φ_i): the root's proximal
/// joint is the base point (X, Y); a child's is its parent's proximal joint
/// plus a·u_parent (a the attachment, L_parent by default); the centre of
/// mass of i is its proximal joint plus c_i·u_i, a contact point its
/// segment's proximal joint plus d·u_i; the velocity is d/dt of the
/// position.
pub(super) fn kinematics(model: &Model, sy: &Symbols) -> Kinematics {
    let n = model.segments.len();
    let p = |name: &str| param(sy, name);

    // Unit vectors u_i = (sin φ_i, σ_i cos φ_i).
    let unit: Vec<[Poly; 2]> = model
        .segments
        .iter()
        .enumerate()
        .map(|(i, s)| {
            [
                Poly::var(Var::sin(i)),
                Poly::var(Var::cos(i)).scale(Rational::int(s.direction.sign())),
            ]
        })
        .collect();
    let along = |i: usize, d: &Poly| [unit[i][0].mul(d), unit[i][1].mul(d)];
    let plus = |a: &[Poly; 2], b: &[Poly; 2]| [a[0].add(&b[0]), a[1].add(&b[1])];

    let mut kin: Vec<SegmentKinematics> = Vec::with_capacity(n);
    // The attachment of each segment along its parent (zero for the root).
    let mut lever: Vec<Poly> = Vec::with_capacity(n);
    for (i, s) in model.segments.iter().enumerate() {
        let proximal = match s.parent {
            None => {
                lever.push(Poly::zero());
                [Poly::var(Var::coord(n)), Poly::var(Var::coord(n + 1))]
            }
            Some(par) => {
                let pn = &model.segments[par].name;
                let a = match s.attach {
                    None => p(&format!("L_{pn}")),
                    Some(a) if a.is_zero() => Poly::zero(),
                    Some(a) if a == model.segments[par].length => p(&format!("L_{pn}")),
                    Some(_) => p(&format!("a_{}", s.name)),
                };
                let r = plus(&kin[par].proximal, &along(par, &a));
                lever.push(a);
                r
            }
        };
        let cm = plus(&proximal, &along(i, &p(&format!("c_{}", s.name))));
        let cm_velocity = [cm[0].dt(), cm[1].dt()];
        kin.push(SegmentKinematics {
            proximal,
            cm,
            cm_velocity,
        });
    }
    let contact_points: Vec<[Poly; 2]> = model
        .contacts
        .iter()
        .map(|c| {
            let s = &model.segments[c.segment];
            let d = if c.at.is_zero() {
                Poly::zero()
            } else if c.at == s.length {
                p(&format!("L_{}", s.name))
            } else {
                p(&contact_param(model, c))
            };
            plus(&kin[c.segment].proximal, &along(c.segment, &d))
        })
        .collect();
    Kinematics {
        segments: kin,
        lever,
        contact_points,
    }
}
