//! Planar rigid-body mechanics of a [`Model`]: positions, kinetic and
//! potential energy, the Lagrange equations (2) of every coordinate, the
//! generalized forces of the unknown joint moments and contact reactions by
//! virtual work, their closed-form solution, and the mass coefficients M_i
//! of R_y = M(g + Ÿ) + Σ M_i d²(cos φ_i)/dt² (the paper's eq. 14).
//!
//! Every derived expression is checked for dimensional consistency here.

use crate::algebra::{Kind, Names, Poly, Var};
use crate::rational::Rational;
use crate::spec::{Direction, Model, Span};
use crate::units::Dim;
#[allow(unused_imports)]
use core::ops::{Div, Mul};
use std::collections::BTreeMap;
use std::fmt;

/// A named model parameter with its exact value.
#[derive(Clone, Debug)]
pub struct Param {
    pub name: String,
    pub dim: Dim,
    pub value: Rational,
    pub meaning: String,
    /// For a subtree parameter of the [`Form::Aggregated`] derivation, its
    /// definition in the spec's parameters and other subtree parameters;
    /// `None` for the spec's own parameters.
    pub definition: Option<Poly>,
    /// For a subtree parameter whose exact value does not fit 128-bit
    /// rationals (a spec with very long decimals), its `f64` value; `value`
    /// is then not meaningful and [`Symbols::param_value`] gives `None`, so
    /// that the code generator folds it like any other inexact coefficient.
    pub inexact: Option<f64>,
    /// Where the spec gives the value.
    pub span: Span,
}

/// The largest model derived in the spec's own parameters; larger models
/// are derived in [`Form::Aggregated`].
pub const EXPANDED_MAX_SEGMENTS: usize = 20;

/// The parameters T, V and the Lagrange equations are written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// Fully expanded in the spec's parameters m, L, c, I, a, d. T has
    /// O(N³) terms for a chain of N segments.
    Expanded,
    /// In three subtree parameters per segment k, each defined exactly from
    /// the spec's parameters: μ_k the mass of the subtree of k, B_k its first
    /// mass moment along k about the proximal joint, J_k its moment of inertia
    /// about that joint (with I_k). With them
    ///
    /// ```text
    /// T = ½ μ_root |Ṗ|² + Σ_k B_k φ̇_k Ṗ·u_k' + ½ Σ_k J_k φ̇_k²
    ///     + Σ_{i ancestor of k} ℓ_{i→k} B_k (u_i'·u_k') φ̇_i φ̇_k,
    /// ```
    ///
    /// where ℓ_{i→k} is the attachment along i of the branch holding k:
    /// O(N²) terms. Substituting the definitions gives the expanded form
    /// exactly (a test checks it).
    Aggregated,
}

/// A generalized coordinate.
#[derive(Clone, Debug)]
pub struct Coord {
    pub name: String,
    /// `Dim::NONE` for angles, `Dim::LENGTH` for the base position.
    pub dim: Dim,
    pub meaning: String,
    /// Where the spec names it.
    pub span: Span,
}

/// An unknown force or moment.
#[derive(Clone, Debug)]
pub struct Unknown {
    pub name: String,
    pub dim: Dim,
    pub meaning: String,
    /// Where the spec names it.
    pub span: Span,
}

/// The symbol table of a derivation. Coordinate `j < n` is the angle of
/// segment `j`; coordinates `n` and `n + 1` are the base point's x and y.
#[derive(Clone, Debug)]
pub struct Symbols {
    pub params: Vec<Param>,
    pub coords: Vec<Coord>,
    pub unknowns: Vec<Unknown>,
    /// The known loads of the load contacts (inputs of the equations of
    /// motion): three per load contact, force x, force y, moment.
    pub loads: Vec<Unknown>,
}

impl Symbols {
    pub fn dim(&self, v: Var) -> Dim {
        let j = v.index();
        match v.kind() {
            Kind::Param => self.params[j].dim,
            Kind::Unknown => self.unknowns[j].dim,
            Kind::Load => self.loads[j].dim,
            Kind::Coord => self.coords[j].dim,
            Kind::Cos | Kind::Sin => Dim::NONE,
            Kind::Vel => self.coords[j].dim.div(Dim::TIME),
            Kind::Acc => self.coords[j].dim.div(Dim::TIME.pow(2)),
            Kind::Aux => Dim::NONE,
        }
    }
    /// The dimension of the generalized force conjugate to coordinate `j`.
    pub fn force_dim(&self, j: usize) -> Dim {
        Dim::ENERGY.div(self.coords[j].dim)
    }
    /// The exact value of a parameter, if it has one.
    pub fn param_value(&self, v: Var) -> Option<Rational> {
        let p = self
            .params
            .get(v.index())
            .filter(|_| v.kind() == Kind::Param)?;
        p.inexact.is_none().then_some(p.value)
    }
    /// The value of a parameter in `f64` (rounded once when exact).
    pub fn param_f64(&self, v: Var) -> f64 {
        let p = &self.params[v.index()];
        p.inexact.unwrap_or_else(|| p.value.to_f64())
    }
}

impl Names for Symbols {
    fn name(&self, v: Var) -> String {
        let j = v.index();
        match v.kind() {
            Kind::Param => self.params[j].name.clone(),
            Kind::Unknown => self.unknowns[j].name.clone(),
            Kind::Load => self.loads[j].name.clone(),
            Kind::Coord => self.coords[j].name.clone(),
            _ => format!("aux{j}"),
        }
    }
    fn lookup(&self, name: &str) -> Option<Var> {
        self.params
            .iter()
            .position(|p| p.name == name)
            .map(Var::param)
            .or_else(|| {
                self.unknowns
                    .iter()
                    .position(|u| u.name == name)
                    .map(Var::unknown)
            })
            .or_else(|| {
                self.coords
                    .iter()
                    .position(|c| c.name == name)
                    .map(Var::coord)
            })
            .or_else(|| {
                self.loads
                    .iter()
                    .position(|u| u.name == name)
                    .map(Var::load)
            })
    }
}

/// Positions of one segment's points and its centre-of-mass velocity.
#[derive(Clone, Debug)]
pub struct SegmentKinematics {
    /// Proximal joint (x, y) (m).
    pub proximal: [Poly; 2],
    /// Centre of mass (x, y) (m).
    pub cm: [Poly; 2],
    /// Centre-of-mass velocity (ẋ, ẏ) [m/s].
    pub cm_velocity: [Poly; 2],
}

/// The Lagrange equation of one coordinate q:
/// d/dt(∂T/∂q̇) − ∂T/∂q + ∂V/∂q = Q (generalized force of the unknowns).
#[derive(Clone, Debug)]
pub struct LagrangeEquation {
    pub coord: usize,
    /// ∂L/∂q̇ = ∂T/∂q̇.
    pub momentum: Poly,
    /// d/dt(∂T/∂q̇).
    pub momentum_rate: Poly,
    /// ∂L/∂q = ∂T/∂q − ∂V/∂q.
    pub dl_dq: Poly,
    /// The left side E_q = d/dt(∂L/∂q̇) − ∂L/∂q.
    pub lhs: Poly,
    /// The right side Q_q, linear in the unknowns.
    pub force: Poly,
    /// The generalized force of the known loads (load contacts), linear in
    /// the loads; zero when the spec has no load contact. The full equation
    /// of motion is E_q = Q_q + Q^load_q.
    pub load_force: Poly,
}

/// One step of the closed-form solution:
/// `unknown = (Σ_q weight_q·E_q − Σ_u coef_u·u) / pivot`, where the `u` are
/// unknowns solved in earlier steps.
#[derive(Clone, Debug)]
pub struct SolutionStep {
    pub unknown: usize,
    /// What the row expresses, e.g. "moment balance of the subtree of shank".
    pub label: String,
    pub weights: Vec<(usize, i64)>,
    pub pivot: Rational,
    pub others: Vec<(usize, Poly)>,
}

/// The mass coefficients of one segment angle: Σ_k m_k y_k = M·Y + Σ_i M_i cos φ_i
/// and Σ_k m_k x_k = M·X + Σ_i Mx_i sin φ_i.
#[derive(Clone, Debug)]
pub struct MassCoefficient {
    pub segment: usize,
    pub vertical: Poly,
    pub horizontal: Poly,
}

/// Everything derived from one model.
#[derive(Clone, Debug)]
pub struct Equations {
    pub model: Model,
    pub symbols: Symbols,
    pub kinematics: Vec<SegmentKinematics>,
    pub contact_points: Vec<[Poly; 2]>,
    pub kinetic: Poly,
    pub potential: Poly,
    pub lagrange: Vec<LagrangeEquation>,
    /// The closed-form solution for the unknowns, row by row; empty when it
    /// is not offered (see [`Equations::closed_form_note`]).
    pub solution: Vec<SolutionStep>,
    /// Why the closed form is not offered (a spec with load contacts only),
    /// or `None` when [`Equations::solution`] solves every unknown.
    pub closed_form_note: Option<String>,
    pub mass: Vec<MassCoefficient>,
    /// The dimension checks that passed: (what, dimension).
    pub dimension_checks: Vec<(String, Dim)>,
    /// The equations of motion M(q)·q̈ + h(q, q̇) = B(q)·u and the
    /// kinematics of points and momenta.
    pub dynamics: crate::eom::Dynamics,
    /// The parameters the expressions are written in.
    pub form: Form,
}

/// A model whose equations cannot be derived, solved or emitted. Every
/// variant names the file and the line and column of the part of the spec
/// it concerns (`at`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DeriveError {
    /// Two terms of one expression have different dimensions (an internal
    /// check: the spec's values have their fields' dimensions).
    Dimension {
        file: String,
        at: Span,
        what: String,
        detail: String,
    },
    /// A derived parameter name collides with a spec symbol (at the symbol).
    NameClash {
        file: String,
        at: Span,
        name: String,
    },
    /// More unknowns than equations, or unknowns the equations cannot fix
    /// (at a surplus or unsolvable unknown).
    Underdetermined {
        file: String,
        at: Span,
        detail: String,
    },
    /// Fewer unknowns than equations: the motion would be constrained (at
    /// the first contact, where reactions are added).
    Overdetermined {
        file: String,
        at: Span,
        detail: String,
    },
    /// More parameters than the symbolic core can index (at the first
    /// value that does not fit).
    TooLarge {
        file: String,
        at: Span,
        detail: String,
    },
    /// A constant of the generated code outside the finite normal range of
    /// `f32` (or `f64`) (at a parameter it is made of).
    ConstantRange {
        file: String,
        at: Span,
        detail: String,
    },
}

impl fmt::Display for DeriveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DeriveError::Dimension {
                file,
                at,
                what,
                detail,
            } => {
                write!(f, "{file}:{at}: dimension error in {what}: {detail}")
            }
            DeriveError::NameClash { file, at, name } => write!(
                f,
                "{file}:{at}: the derived parameter name \"{name}\" is also a symbol of the spec; rename the symbol"
            ),
            DeriveError::Underdetermined { file, at, detail } => {
                write!(f, "{file}:{at}: the unknowns are under-determined: {detail}")
            }
            DeriveError::Overdetermined { file, at, detail } => {
                write!(f, "{file}:{at}: the unknowns are over-determined: {detail}")
            }
            DeriveError::ConstantRange { file, at, detail }
            | DeriveError::TooLarge { file, at, detail } => write!(f, "{file}:{at}: {detail}"),
        }
    }
}

impl std::error::Error for DeriveError {}

/// The physical (counter-clockwise) rotation sense of φ: θ = κ φ + const.
pub fn kappa(d: Direction) -> i64 {
    match d {
        Direction::Up => -1,
        Direction::Down => 1,
    }
}

fn symbols(model: &Model, form: Form) -> Result<Symbols, DeriveError> {
    let mut params = Vec::new();
    let mut add = |name: String, dim, value, meaning: String, span| {
        params.push(Param {
            name,
            dim,
            value,
            meaning,
            definition: None,
            inexact: None,
            span,
        });
        params.len() - 1
    };
    add(
        "g".into(),
        Dim::ACCEL,
        model.gravity,
        "gravitational acceleration".into(),
        model.spans.gravity,
    );
    for s in &model.segments {
        let n = &s.name;
        let sp = &s.spans;
        add(
            format!("m_{n}"),
            Dim::MASS,
            s.mass,
            format!("mass of {n}"),
            sp.mass,
        );
        add(
            format!("L_{n}"),
            Dim::LENGTH,
            s.length,
            format!("length of {n}"),
            sp.length,
        );
        add(
            format!("c_{n}"),
            Dim::LENGTH,
            s.com,
            format!("centre of mass of {n} from its proximal joint"),
            sp.com,
        );
        add(
            format!("I_{n}"),
            Dim::INERTIA,
            s.inertia,
            format!("moment of inertia of {n} about its centre of mass"),
            sp.inertia,
        );
        if let (Some(a), Some(p)) = (s.attach, s.parent) {
            if !a.is_zero() && a != model.segments[p].length {
                add(
                    format!("a_{n}"),
                    Dim::LENGTH,
                    a,
                    format!("attachment of {n} along {}", model.segments[p].name),
                    sp.attach,
                );
            }
        }
    }
    let mut contact_params = std::collections::BTreeSet::new();
    for c in &model.contacts {
        let s = &model.segments[c.segment];
        let name = format!("d_{}", s.name);
        // The spec allows one inner contact point per segment (and repeats
        // of the same point), so one d_SEG per segment.
        if !c.at.is_zero() && c.at != s.length && contact_params.insert(name.clone()) {
            add(
                contact_param(model, c),
                Dim::LENGTH,
                c.at,
                format!(
                    "{} along {}",
                    c.name
                        .as_ref()
                        .map_or("contact point".to_string(), |n| format!(
                            "contact point {n}"
                        )),
                    s.name
                ),
                c.spans.at,
            );
        }
    }
    if form == Form::Aggregated {
        // Values and definitions are filled in by `aggregate`.
        for s in &model.segments {
            let n = &s.name;
            add(
                format!("mu_{n}"),
                Dim::MASS,
                Rational::ZERO,
                format!("mass of the subtree of {n}"),
                s.spans.name,
            );
            add(
                format!("B_{n}"),
                Dim::MASS_LENGTH,
                Rational::ZERO,
                format!(
                    "first mass moment of the subtree of {n} along {n} about its proximal joint"
                ),
                s.spans.name,
            );
            add(
                format!("J_{n}"),
                Dim::INERTIA,
                Rational::ZERO,
                format!("moment of inertia of the subtree of {n} about the proximal joint of {n}, the subtree moving with {n}"),
                s.spans.name,
            );
        }
    }
    if params.len() > Var::CAPACITY {
        return Err(DeriveError::TooLarge {
            file: model.path.clone(),
            at: model.spans.name,
            detail: format!(
                "{} parameters; the algebra indexes at most {}",
                params.len(),
                Var::CAPACITY
            ),
        });
    }
    let mut coords: Vec<Coord> = model
        .segments
        .iter()
        .map(|s| Coord {
            name: s.angle.clone(),
            span: s.spans.angle,
            dim: Dim::NONE,
            meaning: format!(
                "angle of {} from the {} vertical",
                s.name,
                if s.direction == Direction::Up {
                    "upward"
                } else {
                    "downward"
                }
            ),
        })
        .collect();
    coords.push(Coord {
        name: model.base_x.clone(),
        span: model.spans.base_x,
        dim: Dim::LENGTH,
        meaning: format!("x of the base point {}", model.base_name),
    });
    coords.push(Coord {
        name: model.base_y.clone(),
        span: model.spans.base_y,
        dim: Dim::LENGTH,
        meaning: format!("y of the base point {}", model.base_name),
    });
    let mut unknowns = Vec::new();
    let mut loads = Vec::new();
    for c in &model.contacts {
        let s = &model.segments[c.segment].name;
        if c.load {
            let n = c.name.as_deref().unwrap_or(s);
            for (sym, dim, what, span) in [
                (&c.force_x, Dim::FORCE, "horizontal force", c.spans.force_x),
                (&c.force_y, Dim::FORCE, "vertical force", c.spans.force_y),
                (&c.moment, Dim::ENERGY, "moment", c.spans.moment),
            ] {
                if let Some(name) = sym {
                    loads.push(Unknown {
                        name: name.clone(),
                        dim,
                        meaning: format!("{what} of the load at {n} on {s}"),
                        span,
                    });
                }
            }
            continue;
        }
        for (sym, dim, what, span) in [
            (
                &c.force_x,
                Dim::FORCE,
                "horizontal ground reaction on",
                c.spans.force_x,
            ),
            (
                &c.force_y,
                Dim::FORCE,
                "vertical ground reaction on",
                c.spans.force_y,
            ),
            (&c.moment, Dim::ENERGY, "ground moment on", c.spans.moment),
        ] {
            if let Some(name) = sym {
                unknowns.push(Unknown {
                    name: name.clone(),
                    dim,
                    meaning: format!("{what} {s}"),
                    span,
                });
            }
        }
    }
    for s in &model.segments {
        if let Some(j) = &s.joint {
            unknowns.push(Unknown {
                name: j.moment.clone(),
                span: j.span,
                dim: Dim::ENERGY,
                meaning: format!(
                    "moment at the {} joint, on {} from {}",
                    j.name,
                    s.name,
                    model.segments[s.parent.unwrap()].name
                ),
            });
        }
    }
    // Var holds 12-bit indices.
    const MAX_VARS: usize = 1 << 12;
    if let Some(p) = params.get(MAX_VARS) {
        return Err(DeriveError::TooLarge {
            file: model.path.clone(),
            at: p.span,
            detail: format!(
                "the model has {} parameters (masses, lengths, centres of mass, inertias, attachments, contact points); at most {MAX_VARS} are supported",
                params.len()
            ),
        });
    }
    for p in &params {
        let clash = coords
            .iter()
            .map(|c| (&c.name, c.span))
            .chain(unknowns.iter().chain(&loads).map(|u| (&u.name, u.span)))
            .find(|(n, _)| **n == p.name);
        if let Some((_, at)) = clash {
            return Err(DeriveError::NameClash {
                file: model.path.clone(),
                at,
                name: p.name.clone(),
            });
        }
    }
    Ok(Symbols {
        params,
        coords,
        unknowns,
        loads,
    })
}

/// As many unknowns as equations, checked before anything is derived (a
/// spec may name thousands of reactions).
fn count_unknowns(model: &Model, sy: &Symbols) -> Result<(), DeriveError> {
    let nq = sy.coords.len();
    let nu = sy.unknowns.len();
    let file = model.path.clone();
    let names = |us: &[usize]| {
        let mut s = us
            .iter()
            .take(12)
            .map(|&u| sy.unknowns[u].name.as_str())
            .collect::<Vec<_>>()
            .join(", ");
        if us.len() > 12 {
            s.push_str(", …");
        }
        s
    };
    // The contacts' reactions come first among the unknowns; the last of
    // them is where a surplus is best removed.
    let contact_unknowns: usize = model
        .contacts
        .iter()
        .filter(|c| !c.load)
        .map(|c| c.components())
        .sum();
    if nu > nq {
        return Err(DeriveError::Underdetermined {
            file,
            at: sy.unknowns[contact_unknowns.clamp(1, nu) - 1].span,
            detail: format!(
                "{nu} unknowns ({}) but {nq} equations (one per coordinate); remove {} reaction(s) or moment(s)",
                names(&(0..nu).collect::<Vec<_>>()),
                nu - nq
            ),
        });
    }
    if nu < nq {
        return Err(DeriveError::Overdetermined {
            file,
            at: model
                .contacts
                .iter()
                .find(|c| !c.load)
                .map_or(model.spans.base, |c| c.spans.segment),
            detail: format!(
                "{nu} unknowns ({}) but {nq} equations (one per coordinate): the remaining equations would constrain the motion; add {} reaction(s) or joint moment(s)",
                names(&(0..nu).collect::<Vec<_>>()),
                nq - nu
            ),
        });
    }
    Ok(())
}

/// The parameter name of a contact point's distance along its segment:
/// `d_CONTACT` for a named contact, `d_SEGMENT` for an unnamed one.
fn contact_param(model: &Model, c: &crate::spec::Contact) -> String {
    format!(
        "d_{}",
        c.name.as_deref().unwrap_or(&model.segments[c.segment].name)
    )
}

/// Derives the equations of a checked model: in [`Form::Expanded`] up to
/// [`EXPANDED_MAX_SEGMENTS`] segments, in [`Form::Aggregated`] beyond.
pub fn derive(model: &Model) -> Result<Equations, DeriveError> {
    let form = if model.segments.len() > EXPANDED_MAX_SEGMENTS {
        Form::Aggregated
    } else {
        Form::Expanded
    };
    derive_in(model, form)
}

/// The subtree parameters (μ, B, J) of every segment as variables.
struct Subtree {
    mu: Vec<Var>,
    b: Vec<Var>,
    j: Vec<Var>,
}

/// Fills in the definitions and values of the subtree parameters (children
/// before parents, so that every value is known when used): exact, or in
/// `f64` (`Param::inexact`) when the exact value does not fit `i128`.
fn aggregate(model: &Model, sy: &mut Symbols, lever: &[Poly]) -> Subtree {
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
            unreachable!("subtree parameters are declared by `symbols`");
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
            let exact = def.eval_exact(|w| sy.param_value(w));
            let approx = def.eval(|w| sy.param_f64(w));
            let p = &mut sy.params[v.index()];
            match exact {
                Some(value) => p.value = value,
                None => p.inexact = Some(approx),
            }
            p.definition = Some(def);
        }
    }
    st
}

/// T and V in the subtree parameters (see [`Form::Aggregated`]).
fn aggregated_energy(model: &Model, st: &Subtree, lever: &[Poly], g: &Poly) -> (Poly, Poly) {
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

/// [`derive()`] in a chosen [`Form`].
pub fn derive_in(model: &Model, form: Form) -> Result<Equations, DeriveError> {
    let mut sy = symbols(model, form)?;
    // A closed form is asked for by reaction contacts; it needs exactly as
    // many unknowns as coordinates.
    if model.contacts.iter().any(|c| !c.load) {
        count_unknowns(model, &sy)?;
    }
    let n = model.segments.len();
    let p = |name: &str| Poly::var(sy.lookup(name).expect("derived parameter"));
    let half = Rational::new(1, 2).unwrap();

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

    // T, V and the mass coefficients.
    let g = p("g");
    let (kinetic, potential, mass) = match form {
        Form::Expanded => {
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
            let mass = expanded_mass_coefficients(model, &kin, p);
            (kinetic, potential, mass)
        }
        Form::Aggregated => {
            let st = aggregate(model, &mut sy, &lever);
            let (kinetic, potential) = aggregated_energy(model, &st, &lever, &g);
            // Σ m_k y_k = μ_root Y + Σ_k σ_k B_k cos φ_k, Σ m_k x_k = μ_root X + Σ_k B_k sin φ_k.
            let mass = (0..n)
                .map(|k| MassCoefficient {
                    segment: k,
                    vertical: Poly::var(st.b[k])
                        .scale(Rational::int(model.segments[k].direction.sign())),
                    horizontal: Poly::var(st.b[k]),
                })
                .collect();
            (kinetic, potential, mass)
        }
    };

    // Generalized forces of the unknowns by virtual work.
    let nq = n + 2;
    // A contact's force (F_x, F_y) at point p does the virtual work
    // F·∂p/∂q δq; its moment acts on the contact segment.
    let mut force = vec![Poly::zero(); nq];
    let mut load_force = vec![Poly::zero(); nq];
    let (mut u, mut l) = (0, 0);
    for (c, cp) in model.contacts.iter().zip(&contact_points) {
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

    // Lagrange equations. Each derivative reads only the terms holding its
    // variable (the others differentiate to zero).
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
    let mut lagrange = Vec::with_capacity(nq);
    for (q, (force, load_force)) in force.into_iter().zip(load_force).enumerate() {
        let momentum = part(&kinetic, &at_t, &[Var::vel(q)]).diff(Var::vel(q));
        let momentum_rate = momentum.dt();
        let angle = [Var::coord(q), Var::cos(q), Var::sin(q)];
        let dl_dq = part(&kinetic, &at_t, &angle)
            .diff_coord(q)
            .sub(&part(&potential, &at_v, &angle).diff_coord(q));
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

    let mut eq = Equations {
        model: model.clone(),
        symbols: sy,
        kinematics: kin,
        contact_points,
        kinetic,
        potential,
        lagrange,
        solution: Vec::new(),
        closed_form_note: None,
        mass,
        dimension_checks: Vec::new(),
        form,
        dynamics: Default::default(),
    };
    if model.contacts.iter().any(|c| !c.load) {
        eq.solution = solve(&eq)?;
    } else {
        eq.closed_form_note = Some(format!(
            "the spec has no reaction contact (only load contacts: {}), so there are no unknown reactions to solve for; \
             the closed-form inverse dynamics is not offered. The equations of motion, the inverse dynamics with known \
             loads and forward dynamics are.",
            model
                .contacts
                .iter()
                .filter_map(|c| c.name.as_deref())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    check_dimensions(&mut eq)?;
    eq.dynamics = crate::eom::dynamics(&eq)?;
    Ok(eq)
}

/// The mass coefficients of the expanded form, from Σ m_k y_k and Σ m_k x_k.
fn expanded_mass_coefficients(
    model: &Model,
    kin: &[SegmentKinematics],
    p: impl Fn(&str) -> Poly,
) -> Vec<MassCoefficient> {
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

/// Rows of the linear system in the unknowns: the whole-body force balance
/// in x and y (the base coordinates' equations) and, for each segment k,
/// the moment balance of its subtree, Σ_{i ∈ sub(k)} κ_k κ_i E_i, in which the
/// moments of the joints inside the subtree cancel. The rows are then solved
/// by forward substitution wherever a row holds one unsolved unknown with a
/// constant coefficient.
fn solve(eq: &Equations) -> Result<Vec<SolutionStep>, DeriveError> {
    let model = &eq.model;
    let n = model.segments.len();
    let nu = eq.symbols.unknowns.len();
    let file = model.path.clone();
    let names = |us: &[usize]| {
        us.iter()
            .map(|&u| eq.symbols.unknowns[u].name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut rows: Vec<(String, Vec<(usize, i64)>)> = vec![
        (
            format!(
                "force balance along x (equation of {})",
                eq.symbols.coords[n].name
            ),
            vec![(n, 1)],
        ),
        (
            format!(
                "force balance along y (equation of {})",
                eq.symbols.coords[n + 1].name
            ),
            vec![(n + 1, 1)],
        ),
    ];
    for k in 0..n {
        let kk = kappa(model.segments[k].direction);
        let w = model
            .subtree(k)
            .into_iter()
            .map(|i| (i, kk * kappa(model.segments[i].direction)))
            .collect();
        let label = match &model.segments[k].joint {
            Some(j) => format!(
                "moment balance of the subtree of {} about the {} joint",
                model.segments[k].name, j.name
            ),
            None => format!(
                "moment balance of the whole body (subtree of {})",
                model.segments[k].name
            ),
        };
        rows.push((label, w));
    }
    // Coefficient of each unknown in each row.
    let coef: Vec<Vec<Poly>> = rows
        .iter()
        .map(|(_, w)| {
            let f = Poly::sum(
                w.iter()
                    .map(|&(q, s)| eq.lagrange[q].force.scale(Rational::int(s)))
                    .collect::<Vec<_>>()
                    .iter(),
            );
            (0..nu).map(|u| f.coefficient(Var::unknown(u))).collect()
        })
        .collect();
    let mut solved = vec![false; nu];
    let mut used = vec![false; rows.len()];
    let mut steps = Vec::new();
    loop {
        let mut progress = false;
        for r in 0..rows.len() {
            if used[r] {
                continue;
            }
            let open: Vec<usize> = (0..nu)
                .filter(|&u| !solved[u] && !coef[r][u].is_zero())
                .collect();
            if let [u] = open[..] {
                if let Some(pivot) = coef[r][u].as_constant() {
                    // Keep the pivot positive: flip the row if needed.
                    let sign = if pivot.is_negative() { -1 } else { 1 };
                    let pivot = pivot * Rational::int(sign);
                    used[r] = true;
                    solved[u] = true;
                    progress = true;
                    steps.push(SolutionStep {
                        unknown: u,
                        label: rows[r].0.clone(),
                        weights: rows[r].1.iter().map(|&(q, w)| (q, w * sign)).collect(),
                        pivot,
                        others: (0..nu)
                            .filter(|&v| v != u && !coef[r][v].is_zero())
                            .map(|v| (v, coef[r][v].scale(Rational::int(sign))))
                            .collect(),
                    });
                }
            }
        }
        if !progress {
            break;
        }
    }
    if steps.len() < nu {
        let open: Vec<usize> = (0..nu).filter(|&u| !solved[u]).collect();
        let empty: Vec<&str> = (0..rows.len())
            .filter(|&r| !used[r] && coef[r].iter().all(|c| c.is_zero()))
            .map(|r| rows[r].0.as_str())
            .collect();
        let detail = if empty.is_empty() {
            format!(
                "the unknowns {} cannot be separated by the equations",
                names(&open)
            )
        } else {
            format!(
                "no unknown acts in the {}, so {} cannot be found from it",
                empty.join("; "),
                names(&open)
            )
        };
        return Err(DeriveError::Underdetermined {
            file,
            at: eq.symbols.unknowns[open[0]].span,
            detail,
        });
    }
    Ok(steps)
}

fn check_dimensions(eq: &mut Equations) -> Result<(), DeriveError> {
    let sy = eq.symbols.clone();
    let file = eq.model.path.clone();
    let at = eq.model.spans.name;
    let mut checks = Vec::new();
    let mut check = |what: String, p: &Poly, want: Dim| -> Result<(), DeriveError> {
        match p.dim(|v| sy.dim(v)) {
            Err(m) => Err(DeriveError::Dimension {
                file: file.clone(),
                at,
                what,
                detail: format!(
                    "the term {} is in {} but {} is in {}",
                    Poly::from_terms(vec![(m.a, Rational::ONE)]).text(&sy),
                    m.a_dim,
                    Poly::from_terms(vec![(m.b, Rational::ONE)]).text(&sy),
                    m.b_dim
                ),
            }),
            Ok(Some(d)) if d != want => Err(DeriveError::Dimension {
                file: file.clone(),
                at,
                what,
                detail: format!("expected {want}, found {d}"),
            }),
            _ => {
                checks.push((what, want));
                Ok(())
            }
        }
    };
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
    eq.dimension_checks = checks;
    Ok(())
}

impl Equations {
    /// The value of a parameter polynomial: exact, rounded once, when the
    /// parameters multiply out in `i128`; otherwise evaluated in `f64`.
    pub fn value(&self, p: &Poly) -> f64 {
        match p.eval_exact(|v| self.symbols.param_value(v)) {
            Some(r) => r.to_f64(),
            None => p.eval(|v| self.symbols.param_f64(v)),
        }
    }
    /// Total mass M (kg).
    pub fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROD: &str = include_str!("../../model-spec/single-rod.toml");

    #[test]
    fn a_wrong_dimension_is_caught_and_the_terms_named() {
        let model = crate::spec::parse("single-rod.toml", ROD).unwrap();
        let mut eq = derive(&model).unwrap();
        // Pretend the inertia were a mass: T mixes kg·m²/s² and kg/s².
        let i = eq
            .symbols
            .params
            .iter()
            .position(|p| p.name == "I_body")
            .unwrap();
        eq.symbols.params[i].dim = Dim::MASS;
        let err = check_dimensions(&mut eq).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("dimension error in kinetic energy T"),
            "{text}"
        );
        assert!(
            text.contains("I_body*phi'^2") && text.contains("kg/s^2"),
            "{text}"
        );
    }

    /// Every expression of the aggregated form, with the subtree parameters
    /// replaced by their definitions, equals the expanded form's exactly.
    #[test]
    fn the_aggregated_form_expands_to_the_expanded_form() {
        let chain = crate::chain_spec(5);
        for src in [
            ROD,
            include_str!("../../model-spec/gymnast.toml"),
            include_str!("../../model-spec/gymnast-rich.toml"),
            &chain,
        ] {
            let model = crate::spec::parse("m.toml", src).unwrap();
            let e = derive_in(&model, Form::Expanded).unwrap();
            let a = derive_in(&model, Form::Aggregated).unwrap();
            assert_eq!((e.form, a.form), (Form::Expanded, Form::Aggregated));
            let derived: Vec<(Var, &Poly)> = a
                .symbols
                .params
                .iter()
                .enumerate()
                .filter_map(|(i, p)| p.definition.as_ref().map(|d| (Var::param(i), d)))
                .collect();
            assert_eq!(derived.len(), 3 * model.segments.len());
            // Definitions refer to later subtree parameters only.
            let expand = |p: &Poly| derived.iter().fold(p.clone(), |p, (v, d)| p.subs(*v, d));
            assert!(a.kinetic.terms().len() < e.kinetic.terms().len() || model.segments.len() < 3);
            assert_eq!(expand(&a.kinetic), e.kinetic);
            assert_eq!(expand(&a.potential), e.potential);
            for (x, y) in a.lagrange.iter().zip(&e.lagrange) {
                assert_eq!(expand(&x.momentum), y.momentum);
                assert_eq!(expand(&x.momentum_rate), y.momentum_rate);
                assert_eq!(expand(&x.dl_dq), y.dl_dq);
                assert_eq!(expand(&x.lhs), y.lhs);
                assert_eq!(x.force, y.force);
            }
            for (x, y) in a.mass.iter().zip(&e.mass) {
                assert_eq!(expand(&x.vertical), y.vertical);
                assert_eq!(expand(&x.horizontal), y.horizontal);
                assert_eq!(a.value(&x.vertical), e.value(&y.vertical));
            }
            for (x, y) in a.solution.iter().zip(&e.solution) {
                assert_eq!(
                    (x.unknown, &x.weights, x.pivot),
                    (y.unknown, &y.weights, y.pivot)
                );
                assert_eq!(x.others.len(), y.others.len());
            }
            assert!(a.dimension_checks.len() > e.dimension_checks.len());
        }
    }

    #[test]
    fn the_solution_rebuilds_the_lagrange_equations() {
        // Substituting the closed-form unknowns back into E_q = Q_q leaves
        // zero for every coordinate (checked exactly, symbolically).
        // The chain is beyond EXPANDED_MAX_SEGMENTS: the aggregated form.
        let chain = crate::chain_spec(EXPANDED_MAX_SEGMENTS + 4);
        for src in [ROD, include_str!("../../model-spec/gymnast.toml"), &chain] {
            let model = crate::spec::parse("m.toml", src).unwrap();
            let eq = derive(&model).unwrap();
            let mut value: Vec<Option<Poly>> = vec![None; eq.symbols.unknowns.len()];
            for s in &eq.solution {
                let mut rhs = Poly::sum(
                    eq.lagrange
                        .iter()
                        .filter_map(|l| {
                            s.weights
                                .iter()
                                .find(|w| w.0 == l.coord)
                                .map(|w| l.lhs.scale(Rational::int(w.1)))
                        })
                        .collect::<Vec<_>>()
                        .iter(),
                );
                for (v, c) in &s.others {
                    rhs = rhs.sub(&c.mul(value[*v].as_ref().unwrap()));
                }
                value[s.unknown] = Some(rhs.scale(Rational::ONE / s.pivot));
            }
            for l in &eq.lagrange {
                let mut q = l.force.clone();
                for (u, v) in value.iter().enumerate() {
                    q = q.subs(Var::unknown(u), v.as_ref().unwrap());
                }
                assert!(
                    l.lhs.sub(&q).is_zero(),
                    "equation of {} not satisfied",
                    eq.symbols.coords[l.coord].name
                );
            }
        }
    }
}
