//! The exact symbolic core: polynomials with rational coefficients over
//! named parameters, unknown forces, coordinates, their sines and cosines
//! and their first and second time derivatives.
//!
//! Canonical form (the invariant every [`Poly`] keeps): terms are sorted by
//! [`Mono`], no two terms share a monomial, no coefficient is zero, and no
//! monomial holds `sin(q)^k` with `k ≥ 2` (it is rewritten through
//! `sin² = 1 − cos²`). The ring ℚ[params, cos q, sin q, q̇, q̈]/(sin²+cos²−1)
//! has the monomials `cos^k` and `sin·cos^k` per angle as a basis, so two
//! expressions are equal exactly when their canonical forms are equal, and
//! every operation here is deterministic.
//!
//! Nothing in this module knows about bodies or segments.

use crate::rational::Rational;
use crate::units::Dim;
#[allow(unused_imports)]
use core::ops::{Div, Mul};
use std::collections::BTreeMap;
use std::fmt;

/// The kind of a [`Var`]; the order of the kinds is the order of factors in
/// a printed monomial.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
#[repr(u8)]
pub enum Kind {
    /// A model parameter (mass, length, …) with a known value.
    Param = 0,
    /// An unknown force or moment (R_x, R_y, m_1, …).
    Unknown = 1,
    /// A generalized coordinate q_j.
    Coord = 2,
    /// cos q_j.
    Cos = 3,
    /// sin q_j.
    Sin = 4,
    /// q̇_j.
    Vel = 5,
    /// q̈_j.
    Acc = 6,
    /// A helper introduced by code generation (never in derived equations).
    Aux = 7,
    /// A known load: a force or moment of a load contact (an input of the
    /// equations of motion, never solved for). Encoded with the unknowns'
    /// bits (see [`Var::LOAD_BASE`]); its discriminant only orders kinds.
    Load = 8,
}

/// A variable: a kind and an index (the coordinate index for `Coord`,
/// `Cos`, `Sin`, `Vel`, `Acc`; an index into the symbol table otherwise).
/// The kind takes the top 3 bits, the index the low 13.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Var(u16);

const INDEX_BITS: u32 = 13;

impl Var {
    /// The number of variables of one kind that can be indexed (the last
    /// index of the last kind is the padding of a [`Mono`], so it is never
    /// a variable).
    pub const CAPACITY: usize = (1 << INDEX_BITS) - 1;

    /// Loads share the unknowns' 3 bits of kind, at indices from here on
    /// (the unknowns of a spec within the segment limit stay below).
    pub const LOAD_BASE: usize = 1 << (INDEX_BITS - 1);

    /// Panics when `index ≥ Var::CAPACITY` (for a load, `index ≥
    /// Var::CAPACITY − Var::LOAD_BASE`); the derivation checks its symbol
    /// counts against the capacity first.
    pub fn new(kind: Kind, index: usize) -> Var {
        let (bits, index) = match kind {
            Kind::Load => (Kind::Unknown as u16, index + Var::LOAD_BASE),
            Kind::Unknown => {
                assert!(index < Var::LOAD_BASE, "too many unknowns");
                (Kind::Unknown as u16, index)
            }
            k => (k as u16, index),
        };
        assert!(index < Var::CAPACITY, "too many variables");
        Var((bits << INDEX_BITS) | index as u16)
    }
    pub fn kind(self) -> Kind {
        match self.0 >> INDEX_BITS {
            0 => Kind::Param,
            1 if self.raw_index() >= Var::LOAD_BASE => Kind::Load,
            1 => Kind::Unknown,
            2 => Kind::Coord,
            3 => Kind::Cos,
            4 => Kind::Sin,
            5 => Kind::Vel,
            6 => Kind::Acc,
            _ => Kind::Aux,
        }
    }
    fn raw_index(self) -> usize {
        (self.0 & ((1 << INDEX_BITS) - 1)) as usize
    }
    pub fn index(self) -> usize {
        match self.kind() {
            Kind::Load => self.raw_index() - Var::LOAD_BASE,
            _ => self.raw_index(),
        }
    }
    pub fn param(i: usize) -> Var {
        Var::new(Kind::Param, i)
    }
    pub fn unknown(i: usize) -> Var {
        Var::new(Kind::Unknown, i)
    }
    pub fn coord(j: usize) -> Var {
        Var::new(Kind::Coord, j)
    }
    pub fn cos(j: usize) -> Var {
        Var::new(Kind::Cos, j)
    }
    pub fn sin(j: usize) -> Var {
        Var::new(Kind::Sin, j)
    }
    pub fn vel(j: usize) -> Var {
        Var::new(Kind::Vel, j)
    }
    pub fn acc(j: usize) -> Var {
        Var::new(Kind::Acc, j)
    }
    pub fn aux(i: usize) -> Var {
        Var::new(Kind::Aux, i)
    }
    pub fn load(i: usize) -> Var {
        Var::new(Kind::Load, i)
    }
}

const MAX_FACTORS: usize = 12;
const PAD: (Var, u8) = (Var(u16::MAX), 0);

/// A monomial: a product of distinct variables with positive exponents.
///
/// Invariant: the first `len` factors are sorted by variable, distinct,
/// with exponents ≥ 1; the rest are padding, so derived equality and order
/// are canonical.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Mono {
    len: u8,
    f: [(Var, u8); MAX_FACTORS],
}

impl Mono {
    pub const ONE: Mono = Mono {
        len: 0,
        f: [PAD; MAX_FACTORS],
    };

    pub fn var(v: Var) -> Mono {
        Mono::ONE.with(v, 1)
    }

    /// The factors `(variable, exponent)` in canonical order.
    pub fn factors(&self) -> &[(Var, u8)] {
        &self.f[..self.len as usize]
    }

    pub fn degree_of(&self, v: Var) -> u8 {
        self.factors()
            .iter()
            .find(|(w, _)| *w == v)
            .map_or(0, |f| f.1)
    }

    /// `self · v^e` (no trigonometric reduction).
    fn with(mut self, v: Var, e: u8) -> Mono {
        if e == 0 {
            return self;
        }
        let n = self.len as usize;
        match self.f[..n].binary_search_by(|(w, _)| w.cmp(&v)) {
            Ok(i) => self.f[i].1 += e,
            Err(i) => {
                assert!(n < MAX_FACTORS, "monomial has too many factors");
                self.f.copy_within(i..n, i + 1);
                self.f[i] = (v, e);
                self.len += 1;
            }
        }
        self
    }

    /// `self / v^e`, assuming `v^e` divides `self`.
    fn without(mut self, v: Var, e: u8) -> Mono {
        let n = self.len as usize;
        let i = self.f[..n]
            .iter()
            .position(|(w, _)| *w == v)
            .expect("divisor not in monomial");
        assert!(self.f[i].1 >= e);
        self.f[i].1 -= e;
        if self.f[i].1 == 0 {
            self.f.copy_within(i + 1..n, i);
            self.f[n - 1] = PAD;
            self.len -= 1;
        }
        self
    }

    fn mul_raw(self, o: &Mono) -> Mono {
        let mut m = self;
        for &(v, e) in o.factors() {
            m = m.with(v, e);
        }
        m
    }

    /// Splits into the part whose variables satisfy `keep` and the rest.
    pub fn split(&self, keep: impl Fn(Var) -> bool) -> (Mono, Mono) {
        let (mut a, mut b) = (Mono::ONE, Mono::ONE);
        for &(v, e) in self.factors() {
            if keep(v) {
                a = a.with(v, e);
            } else {
                b = b.with(v, e);
            }
        }
        (a, b)
    }
}

/// Pushes `c · m` in canonical trigonometric form: `sin^k` with `k ≥ 2` is
/// expanded through `sin² = 1 − cos²`.
fn push_reduced(out: &mut Vec<(Mono, Rational)>, m: Mono, c: Rational) {
    let Some(&(s, k)) = m
        .factors()
        .iter()
        .find(|(v, e)| v.kind() == Kind::Sin && *e >= 2)
    else {
        out.push((m, c));
        return;
    };
    let cos = Var::cos(s.index());
    let base = m.without(s, k - k % 2);
    let half = (k / 2) as i64;
    // (1 − cos²)^half = Σ_i binom(half, i) (−1)^i cos^{2i}
    let mut binom: i64 = 1;
    for i in 0..=half {
        let coef = if i % 2 == 0 { binom } else { -binom };
        push_reduced(out, base.with(cos, (2 * i) as u8), c * Rational::int(coef));
        binom = binom * (half - i) / (i + 1);
    }
}

/// A polynomial in canonical form (see the module documentation).
#[derive(Clone, PartialEq, Eq, Hash, Default)]
pub struct Poly {
    terms: Vec<(Mono, Rational)>,
}

impl Poly {
    pub fn zero() -> Poly {
        Poly { terms: Vec::new() }
    }
    pub fn constant(c: Rational) -> Poly {
        Poly::from_terms(vec![(Mono::ONE, c)])
    }
    pub fn int(n: i64) -> Poly {
        Poly::constant(Rational::int(n))
    }
    pub fn var(v: Var) -> Poly {
        Poly::from_terms(vec![(Mono::var(v), Rational::ONE)])
    }

    /// Builds the canonical form of a sum of terms in any order.
    pub fn from_terms(raw: Vec<(Mono, Rational)>) -> Poly {
        let mut terms = Vec::with_capacity(raw.len());
        for (m, c) in raw {
            if !c.is_zero() {
                push_reduced(&mut terms, m, c);
            }
        }
        terms.sort_unstable_by_key(|a| a.0);
        let mut out: Vec<(Mono, Rational)> = Vec::with_capacity(terms.len());
        for (m, c) in terms {
            match out.last_mut() {
                Some(last) if last.0 == m => last.1 = last.1 + c,
                _ => out.push((m, c)),
            }
        }
        out.retain(|t| !t.1.is_zero());
        Poly { terms: out }
    }

    pub fn terms(&self) -> &[(Mono, Rational)] {
        &self.terms
    }
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }
    /// The value if the polynomial is a constant.
    pub fn as_constant(&self) -> Option<Rational> {
        match self.terms.as_slice() {
            [] => Some(Rational::ZERO),
            [(m, c)] if m.len == 0 => Some(*c),
            _ => None,
        }
    }

    pub fn add(&self, o: &Poly) -> Poly {
        // Merge of two sorted lists.
        let (a, b) = (&self.terms, &o.terms);
        let mut out = Vec::with_capacity(a.len() + b.len());
        let (mut i, mut j) = (0, 0);
        while i < a.len() && j < b.len() {
            match a[i].0.cmp(&b[j].0) {
                std::cmp::Ordering::Less => {
                    out.push(a[i]);
                    i += 1;
                }
                std::cmp::Ordering::Greater => {
                    out.push(b[j]);
                    j += 1;
                }
                std::cmp::Ordering::Equal => {
                    let c = a[i].1 + b[j].1;
                    if !c.is_zero() {
                        out.push((a[i].0, c));
                    }
                    i += 1;
                    j += 1;
                }
            }
        }
        out.extend_from_slice(&a[i..]);
        out.extend_from_slice(&b[j..]);
        Poly { terms: out }
    }
    pub fn sub(&self, o: &Poly) -> Poly {
        self.add(&o.scale(-Rational::ONE))
    }
    pub fn scale(&self, c: Rational) -> Poly {
        if c.is_zero() {
            return Poly::zero();
        }
        Poly {
            terms: self.terms.iter().map(|&(m, d)| (m, d * c)).collect(),
        }
    }
    pub fn mul(&self, o: &Poly) -> Poly {
        let mut raw = Vec::with_capacity(self.terms.len() * o.terms.len());
        for (m1, c1) in &self.terms {
            for (m2, c2) in &o.terms {
                raw.push((m1.mul_raw(m2), *c1 * *c2));
            }
        }
        Poly::from_terms(raw)
    }
    pub fn mul_var(&self, v: Var) -> Poly {
        Poly::from_terms(self.terms.iter().map(|&(m, c)| (m.with(v, 1), c)).collect())
    }
    pub fn pow(&self, e: u32) -> Poly {
        let mut r = Poly::int(1);
        for _ in 0..e {
            r = r.mul(self);
        }
        r
    }
    /// Σ of many polynomials.
    pub fn sum<'a>(items: impl IntoIterator<Item = &'a Poly>) -> Poly {
        let mut raw = Vec::new();
        for p in items {
            raw.extend_from_slice(&p.terms);
        }
        Poly::from_terms(raw)
    }

    /// ∂/∂v, treating every other variable as independent of `v`.
    pub fn diff(&self, v: Var) -> Poly {
        let mut raw = Vec::new();
        for (m, c) in &self.terms {
            let e = m.degree_of(v);
            if e > 0 {
                raw.push((m.without(v, 1), *c * Rational::int(e as i64)));
            }
        }
        Poly::from_terms(raw)
    }

    /// ∂/∂q_j for coordinate `j`, through `q_j`, `cos q_j` and `sin q_j`.
    pub fn diff_coord(&self, j: usize) -> Poly {
        let d = self.diff(Var::coord(j));
        let dc = self
            .diff(Var::cos(j))
            .mul_var(Var::sin(j))
            .scale(-Rational::ONE);
        let ds = self.diff(Var::sin(j)).mul_var(Var::cos(j));
        Poly::sum([&d, &dc, &ds])
    }

    /// d/dt along a motion: q → q̇ → q̈, cos q → −sin q·q̇, sin q → cos q·q̇;
    /// parameters and unknowns are constant. Panics on q̈ (no third
    /// derivatives in second-order mechanics) and on helpers.
    pub fn dt(&self) -> Poly {
        let mut raw = Vec::new();
        for (m, c) in &self.terms {
            for &(v, e) in m.factors() {
                let rest = m.without(v, 1);
                let c = *c * Rational::int(e as i64);
                let j = v.index();
                match v.kind() {
                    Kind::Param | Kind::Unknown | Kind::Load => {}
                    Kind::Coord => raw.push((rest.with(Var::vel(j), 1), c)),
                    Kind::Vel => raw.push((rest.with(Var::acc(j), 1), c)),
                    Kind::Cos => raw.push((rest.with(Var::sin(j), 1).with(Var::vel(j), 1), -c)),
                    Kind::Sin => raw.push((rest.with(Var::cos(j), 1).with(Var::vel(j), 1), c)),
                    Kind::Acc | Kind::Aux => panic!("time derivative of {v:?}"),
                }
            }
        }
        Poly::from_terms(raw)
    }

    /// Replaces `v` by `p` everywhere.
    pub fn subs(&self, v: Var, p: &Poly) -> Poly {
        let mut out = Vec::new();
        for (m, c) in &self.terms {
            let e = m.degree_of(v);
            if e == 0 {
                out.push(Poly::from_terms(vec![(*m, *c)]));
            } else {
                let rest = Poly::from_terms(vec![(m.without(v, e), *c)]);
                out.push(rest.mul(&p.pow(e as u32)));
            }
        }
        Poly::sum(out.iter())
    }

    /// Groups terms by the part of their monomial whose variables satisfy
    /// `keep`; each group's cofactor holds the other variables.
    pub fn collect(&self, keep: impl Fn(Var) -> bool) -> BTreeMap<Mono, Poly> {
        let mut groups: BTreeMap<Mono, Vec<(Mono, Rational)>> = BTreeMap::new();
        for (m, c) in &self.terms {
            let (k, rest) = m.split(&keep);
            groups.entry(k).or_default().push((rest, *c));
        }
        groups
            .into_iter()
            .map(|(k, v)| (k, Poly::from_terms(v)))
            .collect()
    }

    /// The coefficient of `v` (to the first power) in a polynomial linear
    /// in `v`, e.g. of an unknown force in a generalized force.
    pub fn coefficient(&self, v: Var) -> Poly {
        let raw = self
            .terms
            .iter()
            .filter(|(m, _)| m.degree_of(v) == 1)
            .map(|(m, c)| (m.without(v, 1), *c))
            .collect();
        Poly::from_terms(raw)
    }

    /// The terms whose monomials satisfy `keep` (a sub-sum, still canonical).
    pub fn filter_terms(&self, keep: impl Fn(&Mono) -> bool) -> Poly {
        Poly {
            terms: self.terms.iter().filter(|t| keep(&t.0)).copied().collect(),
        }
    }

    /// For each variable, the positions of the terms it occurs in
    /// (ascending), so that [`Poly::select`] can cut out the only terms an
    /// operation on that variable reads.
    pub fn occurrences(&self) -> BTreeMap<Var, Vec<usize>> {
        let mut at: BTreeMap<Var, Vec<usize>> = BTreeMap::new();
        for (i, (m, _)) in self.terms.iter().enumerate() {
            for &(v, _) in m.factors() {
                at.entry(v).or_default().push(i);
            }
        }
        at
    }

    /// The sub-polynomial of the terms at the given positions (ascending,
    /// no repeats): a subsequence of a canonical form is canonical.
    pub fn select(&self, positions: &[usize]) -> Poly {
        debug_assert!(positions.windows(2).all(|w| w[0] < w[1]));
        Poly {
            terms: positions.iter().map(|&i| self.terms[i]).collect(),
        }
    }

    /// The variables that occur, sorted.
    pub fn vars(&self) -> Vec<Var> {
        let mut v: Vec<Var> = self
            .terms
            .iter()
            .flat_map(|(m, _)| m.factors().iter().map(|f| f.0))
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Numeric value with `value(v)` for each variable.
    pub fn eval(&self, value: impl Fn(Var) -> f64) -> f64 {
        let mut sum = 0.0;
        for (m, c) in &self.terms {
            let mut t = c.to_f64();
            for &(v, e) in m.factors() {
                t *= value(v).powi(e as i32);
            }
            sum += t;
        }
        sum
    }

    /// Exact value of a polynomial in variables with exact values.
    pub fn eval_exact(&self, value: impl Fn(Var) -> Option<Rational>) -> Option<Rational> {
        let mut sum = Rational::ZERO;
        for (m, c) in &self.terms {
            let mut t = *c;
            for &(v, e) in m.factors() {
                t = t.checked_mul(value(v)?.checked_pow(e as u32)?)?;
            }
            sum = sum.checked_add(t)?;
        }
        Some(sum)
    }

    /// The common dimension of all terms, or the first pair of terms whose
    /// dimensions differ. `None` for the zero polynomial.
    pub fn dim(&self, dim_of: impl Fn(Var) -> Dim) -> Result<Option<Dim>, DimMismatch> {
        let mut first: Option<(Mono, Dim)> = None;
        for (m, _) in &self.terms {
            let d = m
                .factors()
                .iter()
                .fold(Dim::NONE, |d, &(v, e)| d.mul(dim_of(v).pow(e as i8)));
            match first {
                None => first = Some((*m, d)),
                Some((m0, d0)) if d0 != d => {
                    return Err(DimMismatch {
                        a: m0,
                        a_dim: d0,
                        b: *m,
                        b_dim: d,
                    })
                }
                _ => {}
            }
        }
        Ok(first.map(|f| f.1))
    }

    /// Text form, e.g. `1/2*m_torso*phi1'^2 - g*m_torso*c_torso*cos(phi1)`.
    pub fn text<'a>(&'a self, names: &'a dyn Names) -> impl fmt::Display + 'a {
        PolyText { p: self, names }
    }

    /// Parses the text form back; the inverse of [`Poly::text`].
    pub fn parse(text: &str, names: &dyn Names) -> Result<Poly, String> {
        parse::parse(text, names)
    }
}

impl fmt::Debug for Mono {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.factors()).finish()
    }
}

impl fmt::Debug for Poly {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list()
            .entries(self.terms.iter().map(|(m, c)| (m, c.to_string())))
            .finish()
    }
}

/// Two terms of one expression with different dimensions.
#[derive(Debug, Clone)]
pub struct DimMismatch {
    pub a: Mono,
    pub a_dim: Dim,
    pub b: Mono,
    pub b_dim: Dim,
}

/// Names of variables for printing and parsing.
pub trait Names {
    /// Plain name of a non-derivative variable (`Param`, `Unknown`, `Coord`,
    /// `Aux`); derivatives and trigonometric functions are spelled from the
    /// coordinate name.
    fn name(&self, v: Var) -> String;
    /// The variable with a plain name, if any.
    fn lookup(&self, name: &str) -> Option<Var>;
}

struct PolyText<'a> {
    p: &'a Poly,
    names: &'a dyn Names,
}

/// Plain text of one variable: `cos(phi1)`, `phi1'`, `phi1''`, `m_torso`.
pub fn var_text(v: Var, names: &dyn Names) -> String {
    let j = v.index();
    match v.kind() {
        Kind::Cos => format!("cos({})", names.name(Var::coord(j))),
        Kind::Sin => format!("sin({})", names.name(Var::coord(j))),
        Kind::Vel => format!("{}'", names.name(Var::coord(j))),
        Kind::Acc => format!("{}''", names.name(Var::coord(j))),
        _ => names.name(v),
    }
}

impl fmt::Display for PolyText<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.p.is_zero() {
            return f.write_str("0");
        }
        for (i, (m, c)) in self.p.terms.iter().enumerate() {
            let neg = c.is_negative();
            match (i, neg) {
                (0, true) => f.write_str("-")?,
                (0, false) => {}
                (_, true) => f.write_str(" - ")?,
                (_, false) => f.write_str(" + ")?,
            }
            let a = c.abs();
            let mut parts = Vec::new();
            if !a.is_one() || m.factors().is_empty() {
                parts.push(a.to_string());
            }
            for &(v, e) in m.factors() {
                let t = var_text(v, self.names);
                parts.push(if e == 1 { t } else { format!("{t}^{e}") });
            }
            f.write_str(&parts.join("*"))?;
        }
        Ok(())
    }
}

mod parse {
    use super::*;

    pub(super) fn parse(text: &str, names: &dyn Names) -> Result<Poly, String> {
        let mut terms = Vec::new();
        let s = text.trim();
        if s == "0" {
            return Ok(Poly::zero());
        }
        // Split on top-level + and - (none occur inside a factor).
        let mut sign = Rational::ONE;
        let mut start = 0;
        let bytes = s.as_bytes();
        let mut depth = 0;
        let mut pieces = Vec::new();
        for (i, &b) in bytes.iter().enumerate() {
            match b {
                b'(' => depth += 1,
                b')' => depth -= 1,
                b'+' | b'-' if depth == 0 => {
                    let prev = s[..i].trim_end();
                    // An exponent or e-notation sign is not a separator.
                    if !(prev.ends_with('^')
                        || prev.ends_with('e')
                            && prev.len() > 1
                            && prev[..prev.len() - 1].ends_with(|c: char| c.is_ascii_digit()))
                    {
                        pieces.push((sign, &s[start..i]));
                        sign = if b == b'-' {
                            -Rational::ONE
                        } else {
                            Rational::ONE
                        };
                        start = i + 1;
                    }
                }
                _ => {}
            }
        }
        pieces.push((sign, &s[start..]));
        for (sign, piece) in pieces {
            let piece = piece.trim();
            if piece.is_empty() {
                continue;
            }
            let mut coef = sign;
            let mut mono = Mono::ONE;
            for factor in piece.split('*') {
                let factor = factor.trim();
                let (base, exp) = match factor.rsplit_once('^') {
                    Some((b, e)) => (
                        b,
                        e.parse::<u8>()
                            .map_err(|_| format!("bad exponent in \"{factor}\""))?,
                    ),
                    None => (factor, 1),
                };
                // Checked: the text may come from anywhere.
                let scaled = |coef: Rational, r: Rational| {
                    r.checked_pow(exp as u32)
                        .and_then(|p| coef.checked_mul(p))
                        .ok_or(format!("\"{factor}\" overflows i128"))
                };
                if let Some((n, d)) = base.split_once('/') {
                    let n = Rational::parse_decimal(n).ok_or(format!("bad number \"{base}\""))?;
                    let d = Rational::parse_decimal(d).ok_or(format!("bad number \"{base}\""))?;
                    let q = n.checked_div(d).ok_or(format!("bad number \"{base}\""))?;
                    coef = scaled(coef, q)?;
                } else if let Some(r) = Rational::parse_decimal(base) {
                    coef = scaled(coef, r)?;
                } else {
                    let v = var_from_text(base, names)?;
                    if mono.degree_of(v).checked_add(exp).is_none() {
                        return Err(format!("the exponent of \"{base}\" exceeds 255"));
                    }
                    if mono.degree_of(v) == 0 && mono.len as usize == MAX_FACTORS {
                        return Err(format!("\"{piece}\" has more than {MAX_FACTORS} factors"));
                    }
                    mono = mono.with(v, exp);
                }
            }
            terms.push((mono, coef));
        }
        Ok(Poly::from_terms(terms))
    }

    fn var_from_text(t: &str, names: &dyn Names) -> Result<Var, String> {
        let coord = |n: &str| match names.lookup(n) {
            Some(v) if v.kind() == Kind::Coord => Ok(v.index()),
            _ => Err(format!("\"{n}\" is not a coordinate")),
        };
        if let Some(inner) = t.strip_prefix("cos(").and_then(|r| r.strip_suffix(')')) {
            return Ok(Var::cos(coord(inner)?));
        }
        if let Some(inner) = t.strip_prefix("sin(").and_then(|r| r.strip_suffix(')')) {
            return Ok(Var::sin(coord(inner)?));
        }
        if let Some(n) = t.strip_suffix("''") {
            return Ok(Var::acc(coord(n)?));
        }
        if let Some(n) = t.strip_suffix('\'') {
            return Ok(Var::vel(coord(n)?));
        }
        names
            .lookup(t)
            .ok_or_else(|| format!("unknown name \"{t}\""))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct N;
    impl Names for N {
        fn name(&self, v: Var) -> String {
            match v.kind() {
                Kind::Param => format!("p{}", v.index()),
                Kind::Coord => format!("q{}", v.index()),
                Kind::Unknown => format!("u{}", v.index()),
                _ => format!("a{}", v.index()),
            }
        }
        fn lookup(&self, n: &str) -> Option<Var> {
            let (k, i) = n.split_at(1);
            let i = i.parse().ok()?;
            Some(match k {
                "p" => Var::param(i),
                "q" => Var::coord(i),
                "u" => Var::unknown(i),
                _ => return None,
            })
        }
    }

    fn p(s: &str) -> Poly {
        Poly::parse(s, &N).unwrap()
    }

    #[test]
    fn every_index_round_trips_and_no_variable_is_the_padding() {
        for kind in [Kind::Param, Kind::Acc, Kind::Aux] {
            for i in [0, 4095, 4096, Var::CAPACITY - 1] {
                let v = Var::new(kind, i);
                assert_eq!((v.kind(), v.index()), (kind, i));
                assert!(v < PAD.0);
            }
        }
        // Unknowns and loads share a kind's bits, split at LOAD_BASE.
        for (kind, top) in [
            (Kind::Unknown, Var::LOAD_BASE - 1),
            (Kind::Load, Var::CAPACITY - Var::LOAD_BASE - 1),
        ] {
            for i in [0, 1, top] {
                let v = Var::new(kind, i);
                assert_eq!((v.kind(), v.index()), (kind, i));
            }
        }
        assert!(Var::unknown(Var::LOAD_BASE - 1) < Var::load(0));
        assert!(Var::load(0) < Var::coord(0));
        assert!(Var::param(Var::CAPACITY - 1) < Var::unknown(0));
    }

    #[test]
    fn pythagoras_is_one() {
        let c = Poly::var(Var::cos(0));
        let s = Poly::var(Var::sin(0));
        assert_eq!(c.mul(&c).add(&s.mul(&s)), Poly::int(1));
    }

    #[test]
    fn every_trig_monomial_up_to_degree_six_is_canonical() {
        // Full coverage: sin^a cos^b for a + b ≤ 6 equals its value at
        // several angles, and sin^a·cos^b·sin^c·cos^d multiplies exactly.
        for a in 0..=6u32 {
            for b in 0..=(6 - a) {
                let m = Poly::var(Var::sin(0))
                    .pow(a)
                    .mul(&Poly::var(Var::cos(0)).pow(b));
                for t in m.terms() {
                    assert!(t.0.degree_of(Var::sin(0)) <= 1);
                }
                for x in [0.3f64, 1.7, -2.2] {
                    let got = m.eval(|v| {
                        if v.kind() == Kind::Sin {
                            x.sin()
                        } else {
                            x.cos()
                        }
                    });
                    let want = x.sin().powi(a as i32) * x.cos().powi(b as i32);
                    assert!(
                        (got - want).abs() < 1e-12,
                        "sin^{a} cos^{b} at {x}: {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn derivatives() {
        // d/dt (p0 cos q0) = -p0 sin q0 q0'
        let e = p("p0*cos(q0)").dt();
        assert_eq!(e, p("-p0*sin(q0)*q0'"));
        // d/dt (q0'^2 sin q1) = 2 q0' q0'' sin q1 + q0'^2 cos q1 q1'
        assert_eq!(
            p("q0'^2*sin(q1)").dt(),
            p("2*q0'*q0''*sin(q1) + q0'^2*cos(q1)*q1'")
        );
        assert_eq!(p("cos(q0)^2").diff_coord(0), p("-2*cos(q0)*sin(q0)"));
        assert_eq!(p("q1*p0").diff_coord(1), p("p0"));
    }

    #[test]
    fn text_round_trips() {
        for s in [
            "1/2*p0*q0'^2 - p1*cos(q0)*sin(q1)*q1''",
            "-3/4*u0 + p2^2*q1",
            "0",
            "7",
        ] {
            let e = p(s);
            assert_eq!(e.text(&N).to_string(), s);
            assert_eq!(p(&e.text(&N).to_string()), e);
        }
    }

    #[test]
    fn parsing_bad_text_is_an_error_not_a_panic() {
        assert!(Poly::parse("1/0*p0", &N).is_err());
        assert!(Poly::parse("170141183460469231731687303715884105727*2*p0", &N).is_err());
        assert!(Poly::parse("10^200", &N).is_err());
        assert!(Poly::parse("p0^200*p0^200", &N).is_err());
        assert!(Poly::parse("p0*p1*p2*p3*p4*p5*p6*p7*p8*p9*p10*p11*p12", &N).is_err());
    }

    #[test]
    fn dimensions_are_checked() {
        let d = |v: Var| match v.index() {
            0 => Dim::MASS,
            _ => Dim::LENGTH,
        };
        assert_eq!(p("p0*p1 + 2*p0*p2").dim(d).unwrap(), Some(Dim::MASS_LENGTH));
        assert!(p("p0 + p1").dim(d).is_err());
    }

    #[test]
    fn substitution_and_collection() {
        let e = p("p0*q0 + q0^2");
        assert_eq!(
            e.subs(Var::coord(0), &p("p1 + 1")),
            p("p0*p1 + p0 + p1^2 + 2*p1 + 1")
        );
        let g = p("p0*cos(q0) + p1*cos(q0) + p2").collect(|v| v.kind() != Kind::Param);
        assert_eq!(g.len(), 2);
        assert_eq!(g[&Mono::var(Var::cos(0))], p("p0 + p1"));
    }
}
