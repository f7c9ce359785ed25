//! The subtree parameters of [`super::Form::Aggregated`]: for every segment k the
//! mass μ_k of its subtree, its first mass moment B_k along k about the
//! proximal joint and its moment of inertia J_k about that joint, each with
//! its exact definition in the spec's parameters. They let T, V (the
//! Lagrangian of the paper's eq. (2)) and the mass coefficients M_i of
//! eq. (14) be written in O(N²) terms.

use super::Symbols;
use crate::algebra::{Kind, Names, Poly, Var};
use crate::rational::Rational;
use crate::spec::Model;

/// The subtree parameters (μ, B, J) of every segment as variables.
pub(super) struct Subtree {
    pub(super) mu: Vec<Var>,
    pub(super) b: Vec<Var>,
    pub(super) j: Vec<Var>,
}

/// The definition and value of one subtree parameter.
pub(super) struct Definition {
    var: Var,
    definition: Poly,
    /// The exact value, `None` when it does not fit `i128`.
    exact: Option<Rational>,
    /// The value in `f64`, used when there is no exact one.
    approx: f64,
}

/// The definitions and values of the subtree parameters (children before
/// parents, so that every value is known when used), with `lever` the
/// attachment of each segment along its parent:
/// μ_k = m_k + Σ_children μ_ch, B_k = m_k c_k + Σ_children ℓ_ch μ_ch,
/// J_k = I_k + m_k c_k² + Σ_children ℓ_ch² μ_ch. [`define`] enters them
/// into the table.
pub(super) fn aggregate(model: &Model, sy: &Symbols, lever: &[Poly]) -> (Subtree, Vec<Definition>) {
    let n = model.segments.len();
    let var = |name: String| sy.lookup(&name).map(|v| v.index());
    let mut st = Subtree {
        mu: Vec::with_capacity(n),
        b: Vec::with_capacity(n),
        j: Vec::with_capacity(n),
    };
    let mut own = Vec::with_capacity(n);
    for s in &model.segments {
        let n = &s.name;
        let (Some(mu), Some(b), Some(j)) = (
            var(format!("mu_{n}")),
            var(format!("B_{n}")),
            var(format!("J_{n}")),
        ) else {
            unreachable!("subtree parameters are declared by `symbols::table`");
        };
        st.mu.push(Var::param(mu));
        st.b.push(Var::param(b));
        st.j.push(Var::param(j));
        let p = |pre: &str| Poly::var(sy.lookup(&format!("{pre}_{n}")).expect("segment parameter"));
        own.push([p("m"), p("c"), p("I")]);
    }
    let mut children = vec![Vec::new(); n];
    for (i, s) in model.segments.iter().enumerate() {
        if let Some(p) = s.parent {
            children[p].push(i);
        }
    }
    // The values found so far, by parameter index: (exact, f64), read
    // before the table's own (still zero for the subtree parameters).
    let mut found: Vec<Option<(Option<Rational>, f64)>> = vec![None; sy.params.len()];
    let mut definitions = Vec::with_capacity(3 * n);
    for i in (0..n).rev() {
        let [m, c, inertia] = &own[i];
        let mc = m.mul(c);
        let mut mu = m.clone();
        let mut b = mc.clone();
        let mut j = inertia.add(&mc.mul(c));
        for &ch in &children[i] {
            let muc = Poly::var(st.mu[ch]);
            let l = &lever[ch];
            mu = mu.add(&muc);
            b = b.add(&l.mul(&muc));
            j = j.add(&l.mul(l).mul(&muc));
        }
        for (v, def) in [(st.mu[i], mu), (st.b[i], b), (st.j[i], j)] {
            let exact = def.eval_exact(|w| {
                match found.get(w.index()).filter(|_| w.kind() == Kind::Param) {
                    Some(Some((e, _))) => *e,
                    _ => sy.param_value(w),
                }
            });
            let approx = def.eval(|w| match found[w.index()] {
                Some((Some(e), _)) => e.to_f64(),
                Some((None, a)) => a,
                None => sy.param_f64(w),
            });
            found[v.index()] = Some((exact, approx));
            definitions.push(Definition {
                var: v,
                definition: def,
                exact,
                approx,
            });
        }
    }
    (st, definitions)
}

/// Enters the subtree parameters' definitions and values into the table:
/// exact, or in `f64` (`Param::inexact`) when the exact value does not fit
/// `i128`.
pub(super) fn define(sy: &mut Symbols, definitions: Vec<Definition>) {
    for d in definitions {
        let p = &mut sy.params[d.var.index()];
        match d.exact {
            Some(value) => p.value = value,
            None => p.inexact = Some(d.approx),
        }
        p.definition = Some(d.definition);
    }
}
