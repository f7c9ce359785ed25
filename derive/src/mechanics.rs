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
use std::fmt;

/// A named model parameter with its exact value.
#[derive(Clone, Debug)]
pub struct Param {
    pub name: String,
    pub dim: Dim,
    pub value: Rational,
    pub meaning: String,
    /// Where the spec gives the value.
    pub span: Span,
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
}

impl Symbols {
    pub fn dim(&self, v: Var) -> Dim {
        let j = v.index();
        match v.kind() {
            Kind::Param => self.params[j].dim,
            Kind::Unknown => self.unknowns[j].dim,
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
    pub fn param_value(&self, v: Var) -> Option<Rational> {
        (v.kind() == Kind::Param).then(|| self.params[v.index()].value)
    }
}

impl Names for Symbols {
    fn name(&self, v: Var) -> String {
        let j = v.index();
        match v.kind() {
            Kind::Param => self.params[j].name.clone(),
            Kind::Unknown => self.unknowns[j].name.clone(),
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
    pub solution: Vec<SolutionStep>,
    pub mass: Vec<MassCoefficient>,
    /// The dimension checks that passed: (what, dimension).
    pub dimension_checks: Vec<(String, Dim)>,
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

fn symbols(model: &Model) -> Result<Symbols, DeriveError> {
    let mut params = Vec::new();
    let mut add = |name: String, dim, value, meaning: String, span| {
        params.push(Param {
            name,
            dim,
            value,
            meaning,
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
                name,
                Dim::LENGTH,
                c.at,
                format!("contact point along {}", s.name),
                c.spans.at,
            );
        }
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
    for c in &model.contacts {
        let s = &model.segments[c.segment].name;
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
            .chain(unknowns.iter().map(|u| (&u.name, u.span)))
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
        .map(|c| {
            [&c.force_x, &c.force_y, &c.moment]
                .iter()
                .filter(|s| s.is_some())
                .count()
        })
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
                .first()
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

/// Derives the equations of a checked model.
pub fn derive(model: &Model) -> Result<Equations, DeriveError> {
    let sy = symbols(model)?;
    count_unknowns(model, &sy)?;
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
    for (i, s) in model.segments.iter().enumerate() {
        let proximal = match s.parent {
            None => [Poly::var(Var::coord(n)), Poly::var(Var::coord(n + 1))],
            Some(par) => {
                let pn = &model.segments[par].name;
                let a = match s.attach {
                    None => p(&format!("L_{pn}")),
                    Some(a) if a.is_zero() => Poly::zero(),
                    Some(a) if a == model.segments[par].length => p(&format!("L_{pn}")),
                    Some(_) => p(&format!("a_{}", s.name)),
                };
                plus(&kin[par].proximal, &along(par, &a))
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
                p(&format!("d_{}", s.name))
            };
            plus(&kin[c.segment].proximal, &along(c.segment, &d))
        })
        .collect();

    // T and V.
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

    // Generalized forces of the unknowns by virtual work.
    let nq = n + 2;
    let mut force = vec![Poly::zero(); nq];
    let mut u = 0;
    for (c, cp) in model.contacts.iter().zip(&contact_points) {
        for (k, sym) in [&c.force_x, &c.force_y].into_iter().enumerate() {
            if sym.is_some() {
                for (q, f) in force.iter_mut().enumerate() {
                    *f = f.add(&cp[k].diff_coord(q).mul_var(Var::unknown(u)));
                }
                u += 1;
            }
        }
        if c.moment.is_some() {
            force[c.segment] = force[c.segment].add(&Poly::var(Var::unknown(u)));
            u += 1;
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

    // Lagrange equations.
    let mut lagrange = Vec::with_capacity(nq);
    for (q, force) in force.into_iter().enumerate() {
        let momentum = kinetic.diff(Var::vel(q));
        let momentum_rate = momentum.dt();
        let dl_dq = kinetic.diff_coord(q).sub(&potential.diff_coord(q));
        let lhs = momentum_rate.sub(&dl_dq);
        lagrange.push(LagrangeEquation {
            coord: q,
            momentum,
            momentum_rate,
            dl_dq,
            lhs,
            force,
        });
    }

    // Mass coefficients.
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

    let mut eq = Equations {
        model: model.clone(),
        symbols: sy,
        kinematics: kin,
        contact_points,
        kinetic,
        potential,
        lagrange,
        solution: Vec::new(),
        mass,
        dimension_checks: Vec::new(),
    };
    eq.solution = solve(&eq)?;
    check_dimensions(&mut eq)?;
    Ok(eq)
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
            None => p.eval(|v| self.symbols.params[v.index()].value.to_f64()),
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

    #[test]
    fn the_solution_rebuilds_the_lagrange_equations() {
        // Substituting the closed-form unknowns back into E_q = Q_q leaves
        // zero for every coordinate (checked exactly, symbolically).
        for src in [ROD, include_str!("../../model-spec/gymnast.toml")] {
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
