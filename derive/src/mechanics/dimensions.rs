//! The dimension checks of every derived expression: the definitions of
//! the subtree parameters, the positions and velocities, T and V, each
//! Lagrange equation (2) and generalized force, the coefficients of the
//! closed-form solution and the mass coefficients M_i of eq. (14). Each
//! must be one dimension throughout, the one its meaning requires; the
//! checks that passed are listed in the audit.

use super::{DeriveError, Equations};
use crate::algebra::Poly;
use crate::rational::Rational;
use crate::units::Dim;
#[allow(unused_imports)]
use core::ops::{Div, Mul};

/// Checks that `p` is in `want` throughout: on success (what, want) joins
/// `checks`, else the mismatch is an error at the spec's model name.
pub(crate) fn check_one(
    eq: &Equations,
    checks: &mut Vec<(String, Dim)>,
    what: String,
    p: &Poly,
    want: Dim,
) -> Result<(), DeriveError> {
    let sy = &eq.symbols;
    let err = |what, detail| DeriveError::Dimension {
        file: eq.model.path.clone(),
        at: eq.model.spans.name,
        what,
        detail,
    };
    match p.dim(|v| sy.dim(v)) {
        Err(m) => Err(err(
            what,
            format!(
                "the term {} is in {} but {} is in {}",
                Poly::from_terms(vec![(m.a, Rational::ONE)]).text(sy),
                m.a_dim,
                Poly::from_terms(vec![(m.b, Rational::ONE)]).text(sy),
                m.b_dim
            ),
        )),
        Ok(Some(got)) if got != want => Err(err(what, format!("expected {want}, found {got}"))),
        _ => {
            checks.push((what, want));
            Ok(())
        }
    }
}

/// Checks every expression of `eq`: the checks that passed, (what,
/// dimension), for [`Equations::dimension_checks`], or the first mismatch,
/// at the spec's model name (or at the unknown whose solution is wrong).
pub(super) fn check_dimensions(eq: &Equations) -> Result<Vec<(String, Dim)>, DeriveError> {
    let sy = &eq.symbols;
    let file = eq.model.path.clone();
    let mut checks = Vec::new();
    let mut check = |what: String, p: &Poly, want: Dim| check_one(eq, &mut checks, what, p, want);
    for p in &sy.params {
        if let Some(def) = &p.definition {
            check(format!("definition of {}", p.name), def, p.dim)?;
        }
    }
    for (i, k) in eq.kinematics.iter().enumerate() {
        let s = &eq.model.segments[i].name;
        check(
            format!("x of the centre of mass of {s}"),
            &k.cm[0],
            Dim::LENGTH,
        )?;
        check(
            format!("y of the centre of mass of {s}"),
            &k.cm[1],
            Dim::LENGTH,
        )?;
        check(
            format!("velocity of the centre of mass of {s}"),
            &k.cm_velocity[0].add(&k.cm_velocity[1]),
            Dim::LENGTH.div(Dim::TIME),
        )?;
    }
    check("kinetic energy T".into(), &eq.kinetic, Dim::ENERGY)?;
    check("potential energy V".into(), &eq.potential, Dim::ENERGY)?;
    for l in &eq.lagrange {
        let q = &sy.coords[l.coord].name;
        let want = sy.force_dim(l.coord);
        check(
            format!("∂L/∂{q}'"),
            &l.momentum,
            Dim::ENERGY.mul(Dim::TIME).div(sy.coords[l.coord].dim),
        )?;
        check(
            format!("Lagrange equation of {q} (left side)"),
            &l.lhs,
            want,
        )?;
        check(format!("generalized force Q of {q}"), &l.force, want)?;
        check(
            format!("generalized force of the loads on {q}"),
            &l.load_force,
            want,
        )?;
    }
    for s in &eq.solution {
        let row_dim = sy.force_dim(s.weights[0].0);
        let u = &sy.unknowns[s.unknown];
        if row_dim != u.dim {
            return Err(DeriveError::Dimension {
                file,
                at: u.span,
                what: format!("the solution for {}", u.name),
                detail: format!(
                    "the {} is in {row_dim} but {} is in {}",
                    s.label, u.name, u.dim
                ),
            });
        }
        for (v, c) in &s.others {
            let want = row_dim.div(sy.unknowns[*v].dim);
            check(
                format!(
                    "coefficient of {} in the solution for {}",
                    sy.unknowns[*v].name, u.name
                ),
                c,
                want,
            )?;
        }
    }
    for m in &eq.mass {
        let s = &eq.model.segments[m.segment].name;
        check(
            format!("mass coefficient M of {s}"),
            &m.vertical,
            Dim::MASS_LENGTH,
        )?;
        check(
            format!("horizontal mass coefficient of {s}"),
            &m.horizontal,
            Dim::MASS_LENGTH,
        )?;
    }
    Ok(checks)
}
