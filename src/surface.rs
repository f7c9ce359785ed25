//! Landing surfaces as force elements under each contact point
//! (`surface-spec/surfaces.toml`).
//!
//! Under every contact point in contact, a column of the surface: an
//! elastic layer (stiffness k, thickness ℓ, Hunt–Crossley damping) on a
//! stiff bottom, optionally on a plastic bed with a permanent set p. With
//! δ the point's depth below the undeformed surface and e = δ − p the
//! compression above the bed, the normal force is
//!
//! F = k·min(e, ℓ)·(1 + c·ė) + K_b·max(e − ℓ, 0)·(1 + c·ė), for e > 0,
//!
//! and the bed flows (ṗ = δ̇, the force held at F_y) while F would exceed
//! its resistance F_y; on unloading the set stays and the layer above
//! recovers elastically. The paper's surfaces are special cases:
//! A (eq. 3) an unlimited elastic layer; B and C the plastic phase of
//! eq. (5), whose resistance follows from the kinetic-energy theorem,
//! F_y = Mg + ½·M·v²/Δ, with v the body's centre-of-mass speed when the bed
//! starts to flow. Friction is Coulomb's, regularised as a viscous law
//! capped at μ·F. Each of the body's N contact points carries 1/N of the
//! footprint's stiffness and resistance.

use serde::Deserialize;

/// The surfaces' data, compiled in.
pub const SURFACES_TOML: &str = include_str!("../surface-spec/surfaces.toml");
/// The data file, for messages.
pub const SURFACES_FILE: &str = "surface-spec/surfaces.toml";

/// The stiffness beneath an exhausted elastic layer, and of a surface with
/// no elastic layer, per footprint (N/m): a stiff floor or bed.
pub const BOTTOM_STIFFNESS: f64 = 2.0e6;
/// Viscous coefficient of the regularised Coulomb friction (N·s/m per
/// footprint): below μF/c the contact sticks like a viscous damper.
pub const FRICTION_VISCOSITY: f64 = 4.0e3;

/// The smoothing width of the collocation's contact ([`Surface::column_smooth`])
/// in depth (m): the column's compression is the softplus
/// w·ln(1 + e^(δ/w)) of the depth δ instead of max(δ, 0). 0.2 mm: on the
/// rigid floor's 200 kN/m per column the force at zero depth is 28 N
/// (5 % of a body weight), on the competition mat 2 N; a point 2 mm above
/// the surface feels under 0.01 N.
pub const SMOOTH_DEPTH: f64 = 2e-4;
/// The smoothing width of the Hunt–Crossley factor (1 + c·δ̇) ≥ 0
/// (dimensionless), a softplus in place of max(·, 0).
pub const SMOOTH_DAMPING: f64 = 0.02;

/// The softplus w·ln(1 + e^(x/w)): a smooth max(x, 0), within w·ln 2 of it.
#[inline]
pub fn softplus(x: f64, w: f64) -> f64 {
    let u = x / w;
    w * (u.max(0.0) + (-u.abs()).exp().ln_1p())
}

/// [`softplus`] and its derivative, the logistic σ(x/w) = 1/(1 + e^(−x/w)).
#[inline]
pub fn softplus_d(x: f64, w: f64) -> (f64, f64) {
    let u = x / w;
    let e = (-u.abs()).exp();
    let sigma = if u >= 0.0 {
        1.0 / (1.0 + e)
    } else {
        e / (1.0 + e)
    };
    (w * (u.max(0.0) + e.ln_1p()), sigma)
}

/// The plastic bed under a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bed {
    /// The paper's idealisation (eq. 5): the bed consumes the impact energy
    /// over its stroke Δ (m); its resistance is set when it starts to flow.
    Stroke(f64),
    /// A material resistance F_y (N, whole footprint).
    Yield(f64),
}

/// A landing surface. Invariants (checked by [`surfaces`]): every number is
/// finite; stiffness > 0, elastic_limit > 0, damping ≥ 0, friction ≥ 0,
/// the bed's stroke or resistance > 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    pub name: String,
    pub title: String,
    pub source: String,
    /// Elastic layer stiffness k (N/m, whole footprint); `None`: no elastic
    /// layer (the contact is on the stiff bottom or the bed).
    pub stiffness: Option<f64>,
    /// Thickness of the elastic layer ℓ (m); `None`: unlimited.
    pub elastic_limit: Option<f64>,
    /// Hunt–Crossley damping c (s/m).
    pub damping: f64,
    pub bed: Option<Bed>,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
}

/// A surface file or name that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SurfaceError {
    #[error("{file}:{line}:{col}: {message}")]
    Spec {
        file: &'static str,
        line: usize,
        col: usize,
        message: String,
    },
    #[error("--surface {name}: unknown surface; known: {known}")]
    Unknown { name: String, known: String },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    surface: Vec<toml::Spanned<RawSurface>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSurface {
    name: String,
    title: String,
    source: String,
    #[serde(default)]
    stiffness: Option<toml::Spanned<String>>,
    #[serde(default)]
    elastic_limit: Option<toml::Spanned<String>>,
    #[serde(default)]
    damping: Option<toml::Spanned<String>>,
    #[serde(default)]
    plastic_stroke: Option<toml::Spanned<String>>,
    #[serde(default)]
    yield_force: Option<toml::Spanned<String>>,
    friction: toml::Spanned<String>,
}

fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let before = &src[..offset.min(src.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Parses a surfaces file (the compiled-in one unless testing).
pub fn parse(file: &'static str, src: &str) -> Result<Vec<Surface>, SurfaceError> {
    let err = |span: std::ops::Range<usize>, message: String| {
        let (line, col) = line_col(src, span.start);
        SurfaceError::Spec {
            file,
            line,
            col,
            message,
        }
    };
    let raw: RawFile = toml::from_str(src).map_err(|e| {
        err(
            e.span().unwrap_or(0..0),
            e.message().trim_end_matches('.').to_string(),
        )
    })?;
    let mut out: Vec<Surface> = Vec::new();
    for s in raw.surface {
        let span = s.span();
        let r = s.into_inner();
        if out.iter().any(|o| o.name == r.name) {
            return Err(err(span, format!("surface \"{}\": duplicate name", r.name)));
        }
        // "number unit" with the unit it must have; positive (or ≥ 0).
        let value = |v: &Option<toml::Spanned<String>>,
                     what: &str,
                     unit: &str,
                     zero_ok: bool|
         -> Result<Option<f64>, SurfaceError> {
            let Some(v) = v else { return Ok(None) };
            let text = v.get_ref().trim();
            let (num, u) = text.split_once(' ').unwrap_or((text, ""));
            let x: f64 = num.parse().map_err(|_| {
                err(
                    v.span(),
                    format!(
                        "surface \"{}\": {what} \"{text}\" is not a number with its unit ({unit})",
                        r.name
                    ),
                )
            })?;
            if u.trim() != unit {
                return Err(err(
                    v.span(),
                    format!(
                        "surface \"{}\": {what} must be given in {unit}, not \"{}\"",
                        r.name,
                        u.trim()
                    ),
                ));
            }
            if !x.is_finite() || x < 0.0 || (!zero_ok && x == 0.0) {
                return Err(err(
                    v.span(),
                    format!(
                        "surface \"{}\": {what} = {x} {unit} must be {} and finite",
                        r.name,
                        if zero_ok { "≥ 0" } else { "> 0" }
                    ),
                ));
            }
            Ok(Some(x))
        };
        let stiffness = value(&r.stiffness, "stiffness", "N/m", false)?;
        let elastic_limit = value(&r.elastic_limit, "elastic_limit", "m", false)?;
        if elastic_limit.is_some() && stiffness.is_none() {
            return Err(err(
                span,
                format!("surface \"{}\": an elastic_limit needs a stiffness", r.name),
            ));
        }
        let damping = value(&r.damping, "damping", "s/m", true)?.unwrap_or(0.0);
        let stroke = value(&r.plastic_stroke, "plastic_stroke", "m", false)?;
        let yield_force = value(&r.yield_force, "yield_force", "N", false)?;
        let bed = match (stroke, yield_force) {
            (Some(_), Some(_)) => {
                return Err(err(
                    span,
                    format!(
                        "surface \"{}\": give plastic_stroke or yield_force, not both",
                        r.name
                    ),
                ))
            }
            (Some(d), None) => Some(Bed::Stroke(d)),
            (None, Some(f)) => Some(Bed::Yield(f)),
            (None, None) => None,
        };
        let friction = value(&Some(r.friction.clone()), "friction", "", true)?.unwrap_or(0.0);
        out.push(Surface {
            name: r.name,
            title: r.title,
            source: r.source,
            stiffness,
            elastic_limit,
            damping,
            bed,
            friction,
        });
    }
    Ok(out)
}

/// The compiled-in surfaces (an error in the file is reported, not
/// hidden behind an empty list).
pub fn surfaces() -> Result<Vec<Surface>, SurfaceError> {
    parse(SURFACES_FILE, SURFACES_TOML)
}

/// The surface of this name.
pub fn find(name: &str) -> Result<Surface, SurfaceError> {
    let mut all = surfaces()?;
    match all.iter().position(|s| s.name == name) {
        Some(i) => Ok(all.swap_remove(i)),
        None => Err(SurfaceError::Unknown {
            name: name.into(),
            known: all
                .iter()
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}

/// The state of one contact column that the force needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Column {
    /// Depth δ of the contact point below the undeformed surface (m).
    pub depth: f64,
    /// dδ/dt (m/s).
    pub depth_rate: f64,
    /// Permanent set p of the bed (m).
    pub set: f64,
    /// The bed's resistance for this column (N), `f64::INFINITY` until a
    /// stroke bed has started to flow.
    pub resistance: f64,
}

/// What a column gives back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColumnForce {
    /// Normal force on the body, upwards (N), ≥ 0.
    pub normal: f64,
    /// dp/dt (m/s), ≥ 0.
    pub set_rate: f64,
    /// Whether the elastic layer is exhausted (bottomed out).
    pub bottomed: bool,
}

impl Surface {
    /// The normal force of one column carrying `share` of the footprint.
    #[inline]
    pub fn column(&self, share: f64, c: Column) -> ColumnForce {
        let e = c.depth - c.set;
        let none = ColumnForce {
            normal: 0.0,
            set_rate: 0.0,
            bottomed: false,
        };
        if e <= 0.0 {
            return none;
        }
        let rate = c.depth_rate;
        let kb = BOTTOM_STIFFNESS * share;
        let (elastic, bottomed) = match (self.stiffness, self.elastic_limit) {
            (None, _) => (kb * e, true),
            (Some(k), None) => (k * share * e, false),
            (Some(k), Some(l)) if e <= l => (k * share * e, false),
            (Some(k), Some(l)) => (k * share * l + kb * (e - l), true),
        };
        let pushed = (elastic * (1.0 + self.damping * rate)).max(0.0);
        // The bed flows while the column would push harder than it resists:
        // the force stays at the resistance, the set follows the point.
        let (normal, set_rate) = match self.bed {
            Some(_) if pushed >= c.resistance => (c.resistance, rate.max(0.0)),
            _ => (pushed, 0.0),
        };
        ColumnForce {
            normal,
            set_rate,
            bottomed,
        }
    }

    /// [`Surface::column`]'s normal force (N) made twice differentiable for
    /// direct collocation, for a surface without a plastic bed (the bed's
    /// flow is a switch with memory, outside a smooth model): the
    /// compression max(δ, 0) and the damping factor max(1 + c·δ̇, 0) become
    /// softplus functions of widths [`SMOOTH_DEPTH`] and
    /// [`SMOOTH_DAMPING`], and the kink where the elastic layer bottoms out
    /// the softplus of δ − ℓ. The collocated landing's contact is this
    /// model, not [`Surface::column`].
    #[inline]
    pub fn column_smooth(&self, share: f64, depth: f64, depth_rate: f64) -> f64 {
        let kb = BOTTOM_STIFFNESS * share;
        let e = softplus(depth, SMOOTH_DEPTH);
        let elastic = match (self.stiffness, self.elastic_limit) {
            (None, _) => kb * e,
            (Some(k), None) => k * share * e,
            // k·min(e, ℓ) + K_b·max(e − ℓ, 0) = k·e + (K_b − k)·max(e − ℓ, 0).
            (Some(k), Some(l)) => {
                k * share * e + (kb - k * share) * softplus(depth - l, SMOOTH_DEPTH)
            }
        };
        elastic * softplus(1.0 + self.damping * depth_rate, SMOOTH_DAMPING)
    }

    /// [`Surface::column_smooth`] and its partial derivatives with respect
    /// to the depth (N/m) and the depth rate (N·s/m), in closed form (the
    /// collocation's exact Jacobian).
    #[inline]
    pub fn column_smooth_d(&self, share: f64, depth: f64, depth_rate: f64) -> (f64, f64, f64) {
        let kb = BOTTOM_STIFFNESS * share;
        let (e, de) = softplus_d(depth, SMOOTH_DEPTH);
        let (elastic, d_elastic) = match (self.stiffness, self.elastic_limit) {
            (None, _) => (kb * e, kb * de),
            (Some(k), None) => (k * share * e, k * share * de),
            (Some(k), Some(l)) => {
                let (b, db) = softplus_d(depth - l, SMOOTH_DEPTH);
                (
                    k * share * e + (kb - k * share) * b,
                    k * share * de + (kb - k * share) * db,
                )
            }
        };
        let (damp, d_damp) = softplus_d(1.0 + self.damping * depth_rate, SMOOTH_DAMPING);
        (
            elastic * damp,
            d_elastic * damp,
            elastic * d_damp * self.damping,
        )
    }

    /// [`Surface::friction_smooth`] and its partial derivatives with
    /// respect to the normal force and the sliding speed (N·s/m), in closed
    /// form: with u = c·vx/(μF), ∂/∂vx = −c·sech²u and
    /// ∂/∂F = μ·(u·sech²u − tanh u).
    #[inline]
    pub fn friction_smooth_d(&self, share: f64, normal: f64, vx: f64) -> (f64, f64, f64) {
        let cap = self.friction * normal;
        if cap <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let c = FRICTION_VISCOSITY * share;
        let u = c * vx / cap;
        let t = u.tanh();
        let sech2 = 1.0 - t * t;
        // u·sech²u → 0 for large |u| (a tiny cap), where 1 − t² is 0 and
        // u may be infinite.
        let u_sech2 = if u.abs() < 40.0 { u * sech2 } else { 0.0 };
        (-cap * t, self.friction * (u_sech2 - t), -c * sech2)
    }

    /// [`Surface::friction`] made smooth for direct collocation: the
    /// viscous law capped at μ·F becomes −μF·tanh(c·vx/(μF)), the same
    /// slope at sticking and the same cap.
    #[inline]
    pub fn friction_smooth(&self, share: f64, normal: f64, vx: f64) -> f64 {
        let cap = self.friction * normal;
        if cap <= 0.0 {
            return 0.0;
        }
        -cap * (FRICTION_VISCOSITY * share * vx / cap).tanh()
    }

    /// The friction force (N) along x for a sliding speed `vx` (m/s) under
    /// a normal force `normal`, for one column carrying `share`.
    #[inline]
    pub fn friction(&self, share: f64, normal: f64, vx: f64) -> f64 {
        let cap = self.friction * normal;
        (-FRICTION_VISCOSITY * share * vx).clamp(-cap, cap)
    }

    /// The whole footprint's bed resistance once the bed starts to flow:
    /// the paper's eq. (5) for a stroke bed (`mass` (kg), centre-of-mass
    /// speed `speed` (m/s)), the material value otherwise.
    pub fn resistance(&self, mass: f64, gravity: f64, speed: f64) -> f64 {
        match self.bed {
            Some(Bed::Stroke(d)) => mass * gravity + 0.5 * mass * speed * speed / d,
            Some(Bed::Yield(f)) => f,
            None => f64::INFINITY,
        }
    }

    /// The depth at which the surface bottoms out on the floor (m), if it
    /// has a finite elastic layer and no bed.
    pub fn thickness(&self) -> Option<f64> {
        match (self.elastic_limit, self.bed) {
            (Some(l), None) => Some(l),
            _ => None,
        }
    }
}
