//! The kinetic and potential energy T and V, whose Lagrangian L = T − V
//! the Lagrange equations (2) are formed from (the paper prints neither).

use super::kinematics::Kinematics;
use super::subtree::Subtree;
use super::{param, Symbols};
use crate::algebra::{Poly, Var};
use crate::rational::Rational;
use crate::spec::Model;

/// T and V in the spec's parameters ([`super::Form::Expanded`]):
/// T = Σ_i (½ m_i |v_i|² + ½ I_i φ̇_i²) with v_i the velocity of the
/// centre of mass of segment i, V = Σ_i m_i g y_i with y_i its height.
pub(super) fn expanded(model: &Model, sy: &Symbols, kin: &Kinematics) -> (Poly, Poly) {
    let p = |name: &str| param(sy, name);
    let half = Rational::new(1, 2).unwrap();
    let kin = &kin.segments;
    let g = p("g");
    let mut t_parts = Vec::new();
    let mut v_parts = Vec::new();
    for (i, s) in model.segments.iter().enumerate() {
        let m = p(&format!("m_{}", s.name));
        let v = &kin[i].cm_velocity;
        let v2 = v[0].mul(&v[0]).add(&v[1].mul(&v[1]));
        t_parts.push(m.mul(&v2).scale(half));
        let w = Poly::var(Var::vel(i));
        t_parts.push(p(&format!("I_{}", s.name)).mul(&w.mul(&w)).scale(half));
        v_parts.push(m.mul(&g).mul(&kin[i].cm[1]));
    }
    let kinetic = Poly::sum(t_parts.iter());
    let potential = Poly::sum(v_parts.iter());
    (kinetic, potential)
}

/// T and V in the subtree parameters (see [`super::Form::Aggregated`]):
///
/// ```text
/// T = ½ μ_root |Ṗ|² + Σ_k B_k φ̇_k Ṗ·u_k' + ½ Σ_k J_k φ̇_k²
///     + Σ_{i ancestor of k} ℓ_{i→k} B_k (u_i'·u_k') φ̇_i φ̇_k,
/// V = g (μ_root Y + Σ_k σ_k B_k cos φ_k),
/// ```
///
/// with `lever` the attachments ℓ and `g` the parameter g.
pub(super) fn aggregated(model: &Model, st: &Subtree, lever: &[Poly], g: &Poly) -> (Poly, Poly) {
    let n = model.segments.len();
    let half = Rational::new(1, 2).unwrap();
    let root = model
        .segments
        .iter()
        .position(|s| s.parent.is_none())
        .expect("a checked model has a root");
    let sign = |i: usize| Rational::int(model.segments[i].direction.sign());
    let (xd, yd) = (Var::vel(n), Var::vel(n + 1));
    let mut t = vec![Poly::var(st.mu[root])
        .mul(&Poly::var(xd).pow(2).add(&Poly::var(yd).pow(2)))
        .scale(half)];
    let mut v = vec![g.mul(&Poly::var(st.mu[root])).mul_var(Var::coord(n + 1))];
    for k in 0..n {
        let (ck, sk) = (Poly::var(Var::cos(k)), Poly::var(Var::sin(k)));
        let bk = Poly::var(st.b[k]);
        // B_k φ̇_k Ṗ·u_k' with u_k' = (cos φ_k, −σ_k sin φ_k).
        let pu = ck.mul_var(xd).sub(&sk.mul_var(yd).scale(sign(k)));
        t.push(bk.mul_var(Var::vel(k)).mul(&pu));
        t.push(
            Poly::var(st.j[k])
                .mul(&Poly::var(Var::vel(k)).pow(2))
                .scale(half),
        );
        v.push(g.mul(&bk).mul(&ck).scale(sign(k)));
        // Every proper ancestor i of k, through the branch holding k.
        let mut branch = k;
        while let Some(i) = model.segments[branch].parent {
            if !lever[branch].is_zero() {
                let dot = Poly::var(Var::cos(i))
                    .mul(&ck)
                    .add(&Poly::var(Var::sin(i)).mul(&sk).scale(sign(i) * sign(k)));
                t.push(
                    lever[branch]
                        .mul(&bk)
                        .mul(&dot)
                        .mul_var(Var::vel(i))
                        .mul_var(Var::vel(k)),
                );
            }
            branch = i;
        }
    }
    (Poly::sum(t.iter()), Poly::sum(v.iter()))
}
