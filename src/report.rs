//! `touchdown paper`: every table of the paper beside our values, the
//! discrepancy table with its evidence, and a report folder (Markdown and
//! SVG plots). The numbers are computed in [`compute`]; rendering is pure.

use crate::landing::{Body, Landing, ROLES};
use crate::mat::{touchdown, Fall, Mat, MatResponse};
use crate::models::{LandingMap, Model};
use crate::optimize::{lower_bound, solve, Formulation, Optimum, Problem};
use crate::out_dir::{self, OutError, Written};
use crate::paper::{
    self, C_BAR, PRINTED_MOMENTS_KNM, PRINTED_MOMENT_ROLES, PRINTED_OPTIMUM, TABLE1,
};
use crate::svg::{
    line_plot, stick_figures, Frame, GroundForce, Markers, Plot, Reference, Series, Stroke,
};
use serde::Serialize;
use std::fmt::Write;
use std::path::Path;

/// The dimensions of the paper's printed formulas, checked by `build.rs`
/// with `touchdown-derive`'s dimension algebra (the runtime does no
/// symbolic work).
mod printed_dims {
    include!(concat!(env!("OUT_DIR"), "/paper_dims.rs"));
}
pub use printed_dims::{EQ20_PRINTED, EQ23_CORRECTED_TERM, EQ23_PRINTED_TERM};

/// Why a model cannot stand beside the paper.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ModelError {
    /// The paper's landing needs the spec's `[landing]` section.
    #[error("model \"{model}\" ({spec}) has no [landing] section: the paper's landing needs the segment of each of its roles {} (see docs/spec-format.md, \"The paper's landing\")", ROLES.join(", "))]
    NoLanding {
        model: &'static str,
        spec: &'static str,
    },
    /// No reaction contact: no closed-form inverse dynamics.
    #[error("the spec has no reaction contact, so its closed-form inverse dynamics is not offered (see the audit); use `touchdown forward`")]
    NoClosedForm,
}

/// Why the reproduction could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error("Table 1, row {row}: {source}")]
    Mat {
        row: &'static str,
        #[source]
        source: crate::mat::MatError,
    },
}

/// The model's `[landing]` map, or the error naming what is missing.
pub fn landing_map(m: &Model) -> Result<LandingMap, ModelError> {
    m.landing.ok_or(ModelError::NoLanding {
        model: m.name,
        spec: m.spec,
    })
}

/// A body for the landing from a generated model with a `[landing]`
/// section. A segment locked to a role has the role's angle, so its
/// d²(cos φ)/dt² is the role's and its mass coefficient adds to the
/// role's M_i in R_y = M(g + Ÿ_H) + Σ M_i d²(cos φ_i)/dt² (eq. 14).
pub fn body_from_model(m: &Model) -> Result<Body, ModelError> {
    let map = landing_map(m)?;
    let idx = map.roles;
    let mut coefficients = idx.map(|i| m.mass_coefficients[i]);
    for (i, &r) in map.role_of.iter().enumerate() {
        if idx[r] != i {
            coefficients[r] += m.mass_coefficients[i];
        }
    }
    Ok(Body {
        mass: m.total_mass,
        gravity: m.gravity,
        coefficients,
        thigh: m.length[idx[2]],
        shank: m.length[idx[3]],
        limits: idx.map(|i| (m.angle_min[i], m.angle_max[i])),
    })
}

/// The model's state vector for a landing state (paper order φ1..φ5, X_H,
/// Y_H): every segment at the angle of its role.
pub fn model_state(
    m: &Model,
    map: &LandingMap,
    s: &crate::landing::State,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = m.segments.len();
    let mut q = vec![0.0; m.n()];
    let mut qd = q.clone();
    let mut qdd = q.clone();
    for (i, &k) in map.role_of.iter().enumerate() {
        q[i] = s.q[k];
        qd[i] = s.qd[k];
        qdd[i] = s.qdd[k];
    }
    for (k, j) in [(5, n), (6, n + 1)] {
        q[j] = s.q[k];
        qd[j] = s.qd[k];
        qdd[j] = s.qdd[k];
    }
    (q, qd, qdd)
}

#[derive(Serialize, Clone)]
pub struct Table1Out {
    pub row: String,
    pub kind: String,
    pub height_m: f64,
    pub weight_kn: f64,
    pub stiffness_kn_per_m: Option<f64>,
    pub elastic_deformation_m: f64,
    pub plastic_deformation_m: f64,
    pub reaction_kn: f64,
    pub elastic_peak_kn: Option<f64>,
    pub plastic_mean_kn: Option<f64>,
    pub duration_s: f64,
    pub printed_elastic_deformation_m: Option<f64>,
    pub printed_reaction_kn: f64,
    pub reaction_difference_percent: f64,
}

#[derive(Serialize, Clone, Copy)]
pub struct SolutionOut {
    pub reaction_kn: f64,
    pub squat_depth_m: f64,
    pub c1: f64,
    pub c2: f64,
    pub peak_time_s: f64,
    pub min_reaction_kn: f64,
    pub cm_velocity_at_contact_m_per_s: f64,
    pub a0_kg_m: f64,
    pub evaluations: usize,
    /// Whether the point satisfies every constraint of its formulation.
    pub feasible: bool,
    pub constraint_violation: f64,
}

impl From<&Optimum> for SolutionOut {
    fn from(o: &Optimum) -> Self {
        SolutionOut {
            reaction_kn: o.peak / 1e3,
            squat_depth_m: o.y2,
            c1: o.c1,
            c2: o.c2,
            peak_time_s: o.t_peak,
            min_reaction_kn: o.min_reaction / 1e3,
            cm_velocity_at_contact_m_per_s: o.cm_velocity,
            a0_kg_m: o.landing.a0(),
            evaluations: o.evaluations,
            feasible: o.violation == 0.0,
            constraint_violation: o.violation,
        }
    }
}

#[derive(Serialize, Clone)]
pub struct ModelHeightOut {
    pub name: String,
    pub paper_stationary_squat_m: f64,
    pub paper_stationary_reaction_kn: f64,
    pub paper_optimum_reaction_kn: f64,
    pub paper_optimum: SolutionOut,
    pub optimum_reaction_kn: f64,
    pub squat_depth_m: f64,
    pub c1: f64,
    pub c2: f64,
    pub optimum: SolutionOut,
    pub lower_bound_kn: f64,
}

#[derive(Serialize, Clone)]
pub struct HeightOut {
    pub height_m: f64,
    pub touchdown_speed_m_per_s: f64,
    pub paper_printed_reaction_kn: f64,
    pub paper_stationary_squat_m: f64,
    pub paper_stationary_reaction_kn: f64,
    pub paper_printed_formula_value: f64,
    pub paper_stationary_cm_velocity_m_per_s: f64,
    pub paper_optimum_reaction_kn: f64,
    pub paper_optimum: SolutionOut,
    pub optimum_reaction_kn: f64,
    pub squat_depth_m: f64,
    pub c1: f64,
    pub c2: f64,
    pub optimum: SolutionOut,
    pub lower_bound_kn: f64,
    pub model: ModelHeightOut,
}

#[derive(Serialize, Clone)]
pub struct JointMoment {
    pub joint: String,
    pub symbol: String,
    pub total_knm: f64,
    /// Half the total for a joint of the limbs (the spec combines both
    /// sides); `None` for a joint of the torso's role (neck), which is single.
    pub per_side_knm: Option<f64>,
    pub printed_knm: Option<f64>,
}

#[derive(Serialize, Clone)]
pub struct MomentsOut {
    pub model: String,
    pub solution: String,
    pub height_m: f64,
    pub time_s: f64,
    pub squat_depth_m: f64,
    pub c1: f64,
    pub c2: f64,
    pub rx_kn: f64,
    pub ry_kn: f64,
    pub ground_moment_knm: f64,
    /// Centre of pressure ahead of the contact point, M_g / R_y (m); the
    /// foot reaches from 0 to `foot_length_m`.
    pub centre_of_pressure_m: f64,
    pub foot_length_m: f64,
    pub printed_rx_kn: f64,
    pub joints: Vec<JointMoment>,
    pub m1: f64,
    pub m2: f64,
    pub m3: f64,
    pub m4: f64,
}

#[derive(Serialize, Clone)]
pub struct Discrepancy {
    pub id: String,
    pub equation: String,
    pub printed: String,
    pub ours: String,
    pub evidence: String,
}

#[derive(Serialize, Clone)]
pub struct LegFitOut {
    pub leg_length_m: f64,
    pub residuals_percent: [f64; 3],
}

#[derive(Serialize, Clone)]
pub struct MassCoefficientOut {
    pub name: String,
    pub segment: String,
    pub printed_technical: f64,
    pub printed_kg_m: f64,
    pub model_kg_m: f64,
}

/// Everything `touchdown paper` prints and writes.
#[derive(Serialize, Clone)]
pub struct PaperReport {
    pub table1: Vec<Table1Out>,
    pub leg_fit: LegFitOut,
    pub max_squat_m: f64,
    pub mass_coefficients: Vec<MassCoefficientOut>,
    pub optimum: Vec<HeightOut>,
    pub moments_knm: MomentsOut,
    pub moments_physical_knm: MomentsOut,
    pub discrepancies: Vec<Discrepancy>,
    #[serde(skip)]
    plots: Vec<(String, String)>,
    /// The model's name and spec (`model-spec/NAME.toml`), for the text.
    #[serde(skip)]
    model: &'static str,
    #[serde(skip)]
    spec: &'static str,
}

/// Solves a Table 1 row.
pub fn table1_row(r: &paper::Table1Row) -> Result<(MatResponse, Table1Out), crate::mat::MatError> {
    let fall = Fall {
        mass: r.weight_kn * 1e3 / paper::GRAVITY,
        height: r.height_m,
        gravity: paper::GRAVITY,
    };
    let mat = Mat {
        stiffness: r.stiffness_kn_per_m.map(|c| c * 1e3),
        elastic_limit: r.elastic_limit_m,
        plastic: r.plastic_m,
    };
    let res = touchdown(fall, mat)?;
    let reaction = res.reaction() / 1e3;
    Ok((
        res,
        Table1Out {
            row: r.row.into(),
            kind: r.kind.into(),
            height_m: r.height_m,
            weight_kn: r.weight_kn,
            stiffness_kn_per_m: r.stiffness_kn_per_m,
            elastic_deformation_m: res.elastic.map_or(0.0, |e| e.deformation),
            plastic_deformation_m: res.plastic.map_or(0.0, |p| p.deformation),
            reaction_kn: reaction,
            elastic_peak_kn: res.elastic.map(|e| e.peak_reaction / 1e3),
            plastic_mean_kn: res.plastic.map(|p| p.mean_reaction / 1e3),
            duration_s: res.duration(),
            printed_elastic_deformation_m: r.printed_elastic_m,
            printed_reaction_kn: r.printed_reaction_kn,
            reaction_difference_percent: 100.0 * (reaction / r.printed_reaction_kn - 1.0),
        },
    ))
}

/// R_x, R_y, the ground moment and the joint moments of `model` at time `t`
/// of `landing` (whose body must be the model's geometry, see
/// [`body_from_model`]), from the generated closed-form inverse dynamics:
/// first the joints of the paper's printed m1..m4 (hip, shoulder, knee,
/// ankle), then those of the segments locked to a role (neck, elbow, wrist
/// of gymnast-rich.toml), in the model's joint order.
pub fn moments(
    model: &Model,
    landing: &Landing,
    t: f64,
    solution: &str,
    height: f64,
) -> Result<MomentsOut, ModelError> {
    let map = landing_map(model)?;
    let s = landing.state(t);
    let (q, qd, qdd) = model_state(model, &map, &s);
    let mut u = vec![0.0; model.n()];
    model
        .inverse_dynamics(&q, &qd, &qdd, &mut u)
        .map_err(|_| ModelError::NoClosedForm)?;
    let value = |k: Option<usize>| k.map_or(f64::NAN, |i| u[i]);
    let [rx, ry, mg] = model.reaction_unknowns.map(value);
    let joint = |j: usize, printed: Option<f64>| {
        let seg = model.joint_segments[j];
        let raw = value(model.joint_unknowns[j]);
        JointMoment {
            joint: model.joints[seg].into(),
            symbol: model.joint_unknowns[j]
                .map_or("", |i| model.unknowns[i])
                .into(),
            total_knm: raw / 1e3,
            per_side_knm: (map.role_of[seg] != 0).then_some(raw / 2e3),
            printed_knm: printed,
        }
    };
    let joint_of_role = |r: usize| {
        model
            .joint_segments
            .iter()
            .position(|&seg| seg == map.roles[r])
    };
    let mut joints = Vec::new();
    let mut vals = [f64::NAN; 4];
    for (k, &r) in PRINTED_MOMENT_ROLES.iter().enumerate() {
        if let Some(j) = joint_of_role(r) {
            let jm = joint(j, Some(PRINTED_MOMENTS_KNM[k].2));
            vals[k] = jm.total_knm;
            joints.push(jm);
        }
    }
    for (j, &seg) in model.joint_segments.iter().enumerate() {
        if !map.roles.contains(&seg) {
            joints.push(joint(j, None));
        }
    }
    Ok(MomentsOut {
        model: model.name.into(),
        solution: solution.into(),
        height_m: height,
        time_s: t,
        squat_depth_m: landing.harmonic.y2,
        c1: landing.c[0],
        c2: landing.c[1],
        rx_kn: rx / 1e3,
        ry_kn: ry / 1e3,
        ground_moment_knm: mg / 1e3,
        centre_of_pressure_m: mg / ry,
        foot_length_m: model.length[map.roles[4]],
        printed_rx_kn: paper::PRINTED_RX_KN,
        joints,
        m1: vals[0],
        m2: vals[1],
        m3: vals[2],
        m4: vals[3],
    })
}

/// Computes the whole reproduction. `model` must have the paper's five segments.
pub fn compute(model: &Model) -> Result<PaperReport, ReportError> {
    let map = landing_map(model)?;
    let mb = body_from_model(model)?;
    let (pb, fit) = paper::fitted_body(mb.limits);
    let pmax = pb.max_squat();

    let mut table1 = Vec::new();
    let mut mats = Vec::new();
    for r in &TABLE1 {
        let (res, out) = table1_row(r).map_err(|source| ReportError::Mat { row: r.row, source })?;
        mats.push((r.row, res));
        table1.push(out);
    }

    let mut optimum = Vec::new();
    let mut model_physical: Vec<(f64, Optimum)> = Vec::new();
    let mut landings = Vec::new();
    for &(h, printed) in &PRINTED_OPTIMUM {
        let ys = paper::stationary_y2(&pb, h);
        let stat = Landing::new(pb, h, ys, -C_BAR[0], -C_BAR[1]);
        let oi = solve(&Problem::new(pb, h, Formulation::Paper));
        let oii = solve(&Problem::new(pb, h, Formulation::Physical));
        let mys = paper::stationary_y2(&mb, h);
        let mi = solve(&Problem::new(mb, h, Formulation::Paper));
        let mii = solve(&Problem::new(mb, h, Formulation::Physical));
        model_physical.push((h, mii));
        let mland = Landing::new(mb, h, mys, -C_BAR[0], -C_BAR[1]);
        let mstat =
            crate::landing::extremum(|t| mland.reaction_y(t), 0.0, mland.harmonic.t2, 1.0).1;
        landings.push((h, stat, oii));
        optimum.push(HeightOut {
            height_m: h,
            touchdown_speed_m_per_s: stat.harmonic.v1,
            paper_printed_reaction_kn: printed,
            paper_stationary_squat_m: ys,
            paper_stationary_reaction_kn: paper::corrected_23(&pb, h) / 1e3,
            paper_printed_formula_value: paper::printed_23(&pb, h) / 1e3,
            paper_stationary_cm_velocity_m_per_s: stat.cm_velocity_at_contact(),
            paper_optimum_reaction_kn: oi.peak / 1e3,
            paper_optimum: (&oi).into(),
            optimum_reaction_kn: oii.peak / 1e3,
            squat_depth_m: oii.y2,
            c1: oii.c1,
            c2: oii.c2,
            optimum: (&oii).into(),
            lower_bound_kn: lower_bound(&pb, h, oii.y2) / 1e3,
            model: ModelHeightOut {
                name: model.name.into(),
                paper_stationary_squat_m: mys,
                paper_stationary_reaction_kn: mstat / 1e3,
                paper_optimum_reaction_kn: mi.peak / 1e3,
                paper_optimum: (&mi).into(),
                optimum_reaction_kn: mii.peak / 1e3,
                squat_depth_m: mii.y2,
                c1: mii.c1,
                c2: mii.c2,
                optimum: (&mii).into(),
                lower_bound_kn: lower_bound(&mb, h, mii.y2) / 1e3,
            },
        });
    }

    // Moments at the paper's optimum (h = 5 m: Y2*, C = −C̄) with the model's
    // geometry, and at the physical optimum of the model.
    let h5 = PRINTED_OPTIMUM[0].0;
    let ys5 = paper::stationary_y2(&pb, h5);
    let lp = Landing::new(mb, h5, ys5, -C_BAR[0], -C_BAR[1]);
    let moments_knm = moments(
        model,
        &lp,
        lp.harmonic.t2,
        "paper's optimum (Y2*, C = −C̄), h = 5 m",
        h5,
    )?;
    let mii5 = model_physical
        .iter()
        .find(|o| o.0 == h5)
        .expect("h = 5 m is a printed height")
        .1;
    let moments_physical_knm = moments(
        model,
        &mii5.landing,
        mii5.t_peak,
        "physical optimum (formulation ii) of the model, h = 5 m",
        h5,
    )?;

    let mass_coefficients = (0..4)
        .map(|i| MassCoefficientOut {
            name: format!("M{}", i + 1),
            segment: ROLES[i].into(),
            printed_technical: paper::PRINTED_M[i],
            printed_kg_m: paper::PRINTED_M[i] * paper::GRAVITY,
            model_kg_m: mb.coefficients[i].abs(),
        })
        .collect();

    let discrepancies = discrepancies(&pb, &mb, &fit, &table1, &optimum, &moments_knm, model.spec);
    let mut rep = PaperReport {
        table1,
        leg_fit: LegFitOut {
            leg_length_m: fit.leg,
            residuals_percent: fit.residuals.map(|r| 100.0 * r),
        },
        max_squat_m: pmax,
        mass_coefficients,
        optimum,
        moments_knm,
        moments_physical_knm,
        discrepancies,
        plots: Vec::new(),
        model: model.name,
        spec: model.spec,
    };
    rep.plots = plots(model, &map, &pb, &mb, pmax, &mats, &landings, &mii5);
    Ok(rep)
}

fn discrepancies(
    pb: &Body,
    mb: &Body,
    fit: &paper::LegFit,
    t1: &[Table1Out],
    opt: &[HeightOut],
    mo: &MomentsOut,
    spec: &str,
) -> Vec<Discrepancy> {
    let h = 5.0;
    let ys = paper::stationary_y2(pb, h);
    let mut d = Vec::new();
    let mut add = |id: &str, eq: &str, printed: String, ours: String, evidence: String| {
        d.push(Discrepancy {
            id: id.into(),
            equation: eq.into(),
            printed,
            ours,
            evidence,
        })
    };
    // (10)/(14): the leg coefficient.
    let l = Landing::new(*pb, h, ys, -C_BAR[0], -C_BAR[1]);
    let t = 0.5 * l.harmonic.t2;
    let dt = 1e-5;
    let c3 = |t: f64| l.cosines(t).0[2][0];
    let fd = (c3(t + dt) - 2.0 * c3(t) + c3(t - dt)) / (dt * dt);
    let ydd = l.harmonic.drop(t)[2];
    add(
        "leg-coefficient",
        "(10), (14)",
        "cos φ3 = −cos φ4 = −(A1/L_S)(sin α − sin(ωt+α)); leg term −(M3 + M4)A1/L_S".into(),
        "cos θ = 1 − Y/(2L_S); leg term −(M3 + M4)A1/(2L_S), as (19) uses".into(),
        format!(
            "h = 5 m, t = t2/2: d²(cos φ3)/dt² of the exact hip–knee–ankle triangle by finite differences = {fd:.4} 1/s²; −Ÿ/(2L_S) = {:.4}; the printed −Ÿ/L_S = {:.4}",
            -ydd / (2.0 * pb.thigh),
            -ydd / pb.thigh
        ),
    );
    let (d20, d23, d23o) = (EQ20_PRINTED, EQ23_PRINTED_TERM, EQ23_CORRECTED_TERM);
    let dr = |y: f64| paper::reaction_19(pb, h, y);
    let e = 1e-6 * ys;
    let slope = (dr(ys + e) - dr(ys - e)) / (2.0 * e);
    let p20 = paper::printed_20(pb, h);
    add(
        "eq-20",
        "(20)",
        format!("Y2 = h S / (g[hK − S]) = {p20:.5} (unit {d20}, not m)"),
        format!("Y2* = 2Sh/(hK − S) = {ys:.4} m"),
        format!(
            "dimension of the printed right side: {d20}; ∂R/∂Y2 of (19) at Y2* = {slope:.3e} N/m (zero), at the printed value {:.1} N/m",
            if p20 > 0.01 { (dr(p20 * 1.000001) - dr(p20 * 0.999999)) / (2e-6 * p20) } else { f64::NAN }
        ),
    );
    let e2 = 1e-3 * ys;
    let curv = (dr(ys + e2) - 2.0 * dr(ys) + dr(ys - e2)) / (e2 * e2);
    add(
        "eq-22",
        "(22)",
        format!("∂²R/∂Y2² = −4gh S/v⁴ = {:.1} N/m² < 0 \"specifies the minimum\"", paper::printed_22(pb, h)),
        "a negative second derivative is a maximum: Y2* maximises max_t R_Y over Y2".into(),
        format!(
            "finite differences of (19) at Y2* = {ys:.4} m: ∂²R/∂Y2² = {curv:.1} N/m²; R(Y2*) = {:.1} N > R(Y2* ± 0.05 m) = {:.1}, {:.1} N",
            dr(ys),
            dr(ys - 0.05),
            dr(ys + 0.05)
        ),
    );
    add(
        "eq-23",
        "(23)",
        format!("R = Mg + hg[M − (M3+M4)/2L_S]/(2S) + gS/(2h): second term in {d23}, not N; evaluates to {:.4} (meaningless)", paper::printed_23(pb, h) / 1e3),
        format!("R = Mg + g·h·K²/(2S) + g·S/(2h) (second term in {d23o}) = {:.3} kN", paper::corrected_23(pb, h) / 1e3),
        format!("(19) evaluated at Y2* = {:.3} kN, equal to the corrected (23) = {:.3} kN", dr(ys) / 1e3, paper::corrected_23(pb, h) / 1e3),
    );
    // (19) valid only for A0 > 0.
    let a0 = |y: f64| Landing::new(*pb, h, y, -C_BAR[0], -C_BAR[1]).a0();
    let (mut lo, mut hi) = (1e-4, ys);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if a0(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let y0 = hi;
    let yb = 0.5 * y0;
    let lb = Landing::new(*pb, h, yb, -C_BAR[0], -C_BAR[1]);
    let true_max = crate::landing::extremum(|t| lb.reaction_y(t), 0.0, lb.harmonic.t2, 1.0).1;
    add(
        "eq-19",
        "(17)–(19)",
        "the maximum over t is at t2 (from (17)–(18)), so (19) is max_t R_Y".into(),
        format!("only while A0 > 0, i.e. Y2 > {y0:.4} m (h = 5 m, C = −C̄); below, the maximum is at t = 0"),
        format!("at Y2 = {yb:.4} m: (19) gives {:.1} N, the true max over t ∈ [0, t2] is {true_max:.1} N", dr(yb)),
    );
    add(
        "units",
        "M1..M4, (23) values",
        format!("M1 = {}, M2 = {}, M3 = {}, M4 = {} \"kg·m\"; 9.48, 4.28, 1.77 kN at h = 5, 2, 0.5 m; L_S not stated", paper::PRINTED_M[0], paper::PRINTED_M[1], paper::PRINTED_M[2], paper::PRINTED_M[3]),
        format!("read as kgf·s² (×g → {:.3}, {:.3}, {:.3}, {:.3} kg·m), the corrected (23) reproduces the three values with L_S = {:.4} m", pb.coefficients[0], pb.coefficients[1], -pb.coefficients[2], -pb.coefficients[3], fit.leg),
        format!("relative residuals at h = 5, 2, 0.5 m: {:+.3} %, {:+.3} %, {:+.3} %", 100.0 * fit.residuals[0], 100.0 * fit.residuals[1], 100.0 * fit.residuals[2]),
    );
    let mom: Vec<String> = mo
        .joints
        .iter()
        .filter(|j| j.printed_knm.is_some())
        .map(|j| {
            format!(
                "{} {:.3} kN·m (printed {:.3})",
                j.joint,
                j.total_knm,
                j.printed_knm.unwrap_or(f64::NAN)
            )
        })
        .collect();
    add(
        "moments",
        "m1..m4, R_x",
        "R_x = 0.86 kN, m1 = −11.77, m2 = −1.195, m3 = 11.56, m4 = −14.09 kN·m".into(),
        format!("R_x = {:.3} kN; {}", mo.rx_kn, mom.join(", ")),
        format!("the printed moments are 10–50 times the few hundred N·m that human hips, knees and ankles can produce; ours come from the generated inverse dynamics at t2 with the geometry of {spec}"),
    );
    let o5 = &opt[0];
    add(
        "momentum",
        "(8)–(13)",
        "the motion starts from the fall: Ẏ(0) = V1".into(),
        format!("the hip starts at V1, but the centre of mass at {:.3} m/s (the fall gives −{:.3} m/s)", o5.paper_stationary_cm_velocity_m_per_s, o5.touchdown_speed_m_per_s),
        format!("vertical CM velocity at t = 0 of the paper's solution (h = 5 m, Y2*, C = −C̄) = Ẏ_H + Σ M_i d(cos φ_i)/dt / M; the numeric optimum of the paper's formulation has R_Y = {:.4} kN = Mg with A0 = {:.2e} kg·m and CM velocity {:.3} m/s: it stops nothing", o5.paper_optimum_reaction_kn, o5.paper_optimum.a0_kg_m, o5.paper_optimum.cm_velocity_at_contact_m_per_s),
    );
    let sweep = C_BAR[0] * (1.0 - l.harmonic.sin_alpha);
    add(
        "c-bounds",
        "(12)–(13), C̄",
        "C̄1 = 0.5, C̄2 = 1.5 from φ1: 0 → π/3, φ2: 0 → 4π/3".into(),
        "cos φ sweeps |C|(1 − sin α) over [0, t2], so |C_i| ≤ Δcos/(1 − sin α); and φ2: 0 → 4π/3 is not monotone in cos".into(),
        format!("h = 5 m, Y2*: sin α = {:.4}, so C1 = 0.5 sweeps cos φ1 by {sweep:.4} > 0.5: φ1 leaves [0, π/3]", l.harmonic.sin_alpha),
    );
    let a = &t1[0];
    add(
        "table1-A",
        "Table 1, row A",
        format!("l = {} m, R_Y = {} kN", a.printed_elastic_deformation_m.unwrap_or(f64::NAN), a.printed_reaction_kn),
        format!("l = {:.4} m, R_Y = {:.3} kN", a.elastic_deformation_m, a.reaction_kn),
        format!("closed form of (3)–(4): Y_max = Mg/C + √((Mg/C)² + MV1²/C); the printed row is {:.2} % low", -a.reaction_difference_percent),
    );
    let ls = Landing::new(*mb, h, paper::stationary_y2(mb, h), 0.0, 0.0);
    let knee = ls.state(1e-6);
    add(
        "straight-legs",
        "(9)–(10)",
        "Y(0) = 0 with straight legs and Ẏ(0) = V1".into(),
        "the hip of a straight leg cannot move vertically at a finite knee speed: the prescribed motion needs an infinite knee angular velocity at t = 0".into(),
        format!("model geometry, h = 5 m: φ̇3 at t = 1 µs = {:.0} rad/s; the moments are evaluated at t2, where the state is regular", knee.qd[2]),
    );
    d
}

#[allow(clippy::too_many_arguments)]
fn plots(
    model: &Model,
    map: &LandingMap,
    pb: &Body,
    mb: &Body,
    pmax: f64,
    mats: &[(&str, MatResponse)],
    landings: &[(f64, Landing, Optimum)],
    mii5: &Optimum,
) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let sample = |n: usize, t1: f64, f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        (0..=n)
            .map(|i| t1 * i as f64 / n as f64)
            .map(|t| (t, f(t)))
            .collect()
    };
    // The time in the middle of the stretch where a curve is at its
    // largest (its peak, or the middle of a plateau such as a plastic phase).
    let at_peak = |pts: &[(f64, f64)]| {
        let top = pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let on_top = || pts.iter().filter(|p| p.1 >= top - 1e-9 * top.abs());
        let first = on_top().next().map_or(f64::NAN, |p| p.0);
        let last = on_top().next_back().map_or(f64::NAN, |p| p.0);
        0.5 * (first + last)
    };
    let weight_line = |mass: f64, gravity: f64| Reference {
        name: format!("body weight Mg = {:.3} kN", mass * gravity / 1e3),
        y: mass * gravity / 1e3,
    };

    // Table 1: reaction and compression of the three mats.
    let react: Vec<Series> = mats
        .iter()
        .enumerate()
        .map(|(i, (r, m))| Series {
            name: format!("row {r}"),
            points: sample(200, m.duration(), &|t| m.at(t).reaction / 1e3),
            color: i,
            dash: Stroke::ALL[i % Stroke::ALL.len()],
        })
        .collect();
    let printed_reactions = Markers {
        name: "printed in Table 1 (at our peak or mid-plateau)".into(),
        points: TABLE1
            .iter()
            .zip(&react)
            .map(|(row, s)| (at_peak(&s.points), row.printed_reaction_kn))
            .collect(),
    };
    let fall = mats.first().map(|m| m.1.fall);
    let refs: Vec<Reference> = fall
        .map(|f| weight_line(f.mass, f.gravity))
        .into_iter()
        .collect();
    out.push((
        "mats_reaction.svg".into(),
        line_plot(&Plot {
            title: "Table 1: ground reaction on the mats, h = 5 m",
            xlabel: "t [s]",
            ylabel: "R_Y [kN]",
            series: &react,
            markers: &[printed_reactions],
            references: &refs,
        }),
    ));
    let comp: Vec<Series> = mats
        .iter()
        .enumerate()
        .map(|(i, (r, m))| Series {
            name: format!("row {r}"),
            points: sample(200, m.duration(), &|t| m.at(t).y),
            color: i,
            dash: Stroke::ALL[i % Stroke::ALL.len()],
        })
        .collect();
    // The printed elastic deformation l, at the end of the elastic phase.
    let printed_l = Markers {
        name: "printed elastic deformation l (Table 1)".into(),
        points: TABLE1
            .iter()
            .zip(mats)
            .filter_map(|(row, (_, m))| Some((m.elastic?.duration, row.printed_elastic_m?)))
            .collect(),
    };
    out.push((
        "mats_compression.svg".into(),
        line_plot(&Plot {
            title: "Table 1: mat compression, h = 5 m",
            xlabel: "t [s]",
            ylabel: "Y [m]",
            series: &comp,
            markers: &[printed_l],
            references: &[],
        }),
    ));

    // R_Y(t) of the paper's stationary point and of the physical optimum:
    // colour = height, dash = solution.
    let mut ls = Vec::new();
    let mut printed_peaks = Vec::new();
    for (i, (h, stat, oii)) in landings.iter().enumerate() {
        ls.push(Series {
            name: format!("paper Y2*, C = −C̄, h = {h} m"),
            points: sample(200, stat.harmonic.t2, &|t| stat.reaction_y(t) / 1e3),
            color: i,
            dash: Stroke::Dashed,
        });
        let l = oii.landing;
        ls.push(Series {
            name: format!("physical optimum, h = {h} m"),
            points: sample(200, l.harmonic.t2, &|t| l.reaction_y(t) / 1e3),
            color: i,
            dash: Stroke::Solid,
        });
        if let Some(&(_, printed)) = PRINTED_OPTIMUM.iter().find(|p| p.0 == *h) {
            printed_peaks.push((stat.harmonic.t2, printed));
        }
    }
    out.push((
        "landing_reaction.svg".into(),
        line_plot(&Plot {
            title: "R_Y(t) on a rigid floor (paper's parameters)",
            xlabel: "t [s]",
            ylabel: "R_Y [kN]",
            series: &ls,
            markers: &[Markers {
                name: "paper's printed R_Y⁰ (at t2 of Y2*)".into(),
                points: printed_peaks,
            }],
            references: &[weight_line(pb.mass, pb.gravity)],
        }),
    ));

    // Peak against height.
    let hs: Vec<f64> = (1..=12).map(|i| 0.5 * i as f64).collect();
    let curve = |f: &dyn Fn(f64) -> f64| hs.iter().map(|&h| (h, f(h) / 1e3)).collect::<Vec<_>>();
    let series = vec![
        Series {
            name: "paper's stationary point, corrected (23)".into(),
            points: curve(&|h| paper::corrected_23(pb, h)),
            color: 0,
            dash: Stroke::Dashed,
        },
        Series {
            name: "formulation (i), numeric (paper's M_i)".into(),
            points: curve(&|h| solve(&Problem::new(*pb, h, Formulation::Paper)).peak),
            color: 1,
            dash: Stroke::Dotted,
        },
        Series {
            name: "formulation (ii), paper's M_i".into(),
            points: curve(&|h| solve(&Problem::new(*pb, h, Formulation::Physical)).peak),
            color: 2,
            dash: Stroke::Solid,
        },
        Series {
            name: format!("formulation (ii), {}", model.name),
            points: curve(&|h| solve(&Problem::new(*mb, h, Formulation::Physical)).peak),
            color: 3,
            dash: Stroke::DashDot,
        },
        Series {
            name: format!("bound Mg(1 + h/d), d = Ȳ2 = {pmax:.3} m"),
            points: curve(&|h| lower_bound(pb, h, pmax)),
            color: 4,
            dash: Stroke::LongDash,
        },
    ];
    out.push((
        "peak_vs_height.svg".into(),
        line_plot(&Plot {
            title: "Peak ground reaction against falling height",
            xlabel: "h [m]",
            ylabel: "max R_Y [kN]",
            series: &series,
            markers: &[Markers {
                name: "paper's printed R_Y⁰ at h = 5, 2, 0.5 m".into(),
                points: PRINTED_OPTIMUM.to_vec(),
            }],
            references: &[weight_line(pb.mass, pb.gravity)],
        }),
    ));

    // Stick figure of the model's physical optimum at h = 5 m, with the
    // ground force from the generated inverse dynamics.
    let l = mii5.landing;
    let frames: Vec<Frame> = (0..5)
        .map(|k| {
            let t = l.harmonic.t2 * k as f64 / 4.0;
            let s = l.state(t.max(1e-9));
            let (q, qd, qdd) = model_state(model, map, &s);
            let lines = segment_lines(model, &q);
            Frame {
                caption: format!("t = {:.3} s", t),
                force: ground_force(model, &lines, &q, &qd, &qdd),
                lines,
            }
        })
        .collect();
    out.push((
        "landing_stick.svg".into(),
        stick_figures(
            &format!(
                "{}: physical optimum, h = 5 m (Y2 = {:.3} m)",
                model.name, l.harmonic.y2
            ),
            model.segments,
            &frames,
        ),
    ));
    out
}

/// The ground force at the centre of pressure (contact point + M_g/R_y
/// along the ground), or None while the feet carry less than 1 % of the
/// weight (no centre of pressure).
fn ground_force(
    m: &Model,
    lines: &[[(f64, f64); 2]],
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Option<GroundForce> {
    let mut u = vec![0.0; m.n()];
    m.inverse_dynamics(q, qd, qdd, &mut u).ok()?;
    let [rx, ry, mg] = m.reaction_unknowns.map(|k| k.map(|i| u[i]));
    let (rx, ry, mg) = (rx?, ry?, mg?);
    let seg = lines.get(m.contact_segment)?;
    let len = m.length[m.contact_segment];
    let f = if len > 0.0 { m.contact_at / len } else { 0.0 };
    let contact = (
        seg[0].0 + f * (seg[1].0 - seg[0].0),
        seg[0].1 + f * (seg[1].1 - seg[0].1),
    );
    let cop = mg / ry;
    (ry > 0.01 * m.total_mass * m.gravity && cop.is_finite() && rx.is_finite()).then_some(
        GroundForce {
            at: (contact.0 + cop, contact.1),
            fx: rx,
            fy: ry,
        },
    )
}

/// Segment end points of a model at configuration `q` (m).
pub fn segment_lines(m: &Model, q: &[f64]) -> Vec<[(f64, f64); 2]> {
    let n = m.segments.len();
    let mut prox = vec![(0.0, 0.0); n];
    let mut lines = Vec::with_capacity(n);
    for i in 0..n {
        let u = |k: usize| (libm::sin(q[k]), m.direction[k] * libm::cos(q[k]));
        let p = match m.parent[i] {
            None => (q[n], q[n + 1]),
            Some(par) => {
                let up = u(par);
                (
                    prox[par].0 + m.attach[i] * up.0,
                    prox[par].1 + m.attach[i] * up.1,
                )
            }
        };
        prox[i] = p;
        let ui = u(i);
        lines.push([p, (p.0 + m.length[i] * ui.0, p.1 + m.length[i] * ui.1)]);
    }
    lines
}

/// `text` right-aligned in `width` columns, with at least one space before it.
fn column(text: &str, width: usize) -> String {
    if text.chars().count() < width {
        format!("{text:>width$}")
    } else {
        format!(" {text}")
    }
}

impl MomentsOut {
    /// Widths of the joint and symbol columns of the text: 9 and 4 (the
    /// five-rod model's), or wider for longer names.
    pub fn name_widths(&self) -> (usize, usize) {
        let w = |f: fn(&JointMoment) -> &str, min: usize| {
            self.joints
                .iter()
                .map(|j| f(j).chars().count() + 1)
                .fold(min, usize::max)
        };
        (w(|j| &j.joint, 9), w(|j| &j.symbol, 4))
    }
}

impl PaperReport {
    /// The spec's file name (`gymnast.toml`).
    fn spec_file(&self) -> &'static str {
        self.spec.rsplit('/').next().unwrap_or(self.spec)
    }
    /// The plain-text tables printed by `touchdown paper`.
    pub fn text(&self) -> String {
        let mut o = String::new();
        let w = &mut o;
        writeln!(w, "Table 1: touchdown on mats (h = 5 m, weight 0.78 kN)").unwrap();
        writeln!(
            w,
            "{:<4}{:>14}{:>14}{:>14}{:>14}{:>16}{:>10}",
            "row", "C [kN/m]", "l [m]", "Δ [m]", "R_Y [kN]", "printed [kN]", "diff"
        )
        .unwrap();
        for r in &self.table1 {
            writeln!(
                w,
                "{:<4}{:>14}{:>14.4}{:>14.4}{:>14.3}{:>16.1}{:>9.2}%",
                r.row,
                r.stiffness_kn_per_m.map_or("–".into(), |c| format!("{c}")),
                r.elastic_deformation_m,
                r.plastic_deformation_m,
                r.reaction_kn,
                r.printed_reaction_kn,
                r.reaction_difference_percent
            )
            .unwrap();
        }
        writeln!(w, "\nMass coefficients [kg·m] (printed in kgf·s², ×g)").unwrap();
        writeln!(
            w,
            "{:<4}{:<8}{:>12}{:>14}{}",
            "",
            "segment",
            "printed",
            "printed ×g",
            column(self.spec_file(), 14)
        )
        .unwrap();
        for m in &self.mass_coefficients {
            writeln!(
                w,
                "{:<4}{:<8}{:>12}{:>14.4}{:>14.4}",
                m.name, m.segment, m.printed_technical, m.printed_kg_m, m.model_kg_m
            )
            .unwrap();
        }
        writeln!(w, "\nFitted L_S = {:.4} m (not stated in the paper); Ȳ2 = {:.4} m from the spec's leg limits", self.leg_fit.leg_length_m, self.max_squat_m).unwrap();
        writeln!(w, "\nOptimal touchdown on a rigid floor: peak R_Y [kN]").unwrap();
        writeln!(
            w,
            "{:>6}{:>10}{:>12}{:>12}{:>12}{:>12}{:>10}{:>12}{:>14}{:>14}",
            "h [m]",
            "printed",
            "(23) corr.",
            "Y2* [m]",
            "(i) num.",
            "(ii)",
            "Y2 [m]",
            "bound",
            "model (i)",
            "model (ii)"
        )
        .unwrap();
        for r in &self.optimum {
            writeln!(
                w,
                "{:>6}{:>10.2}{:>12.3}{:>12.4}{:>12.4}{:>12.3}{:>10.4}{:>12.3}{:>14.4}{:>14.3}",
                r.height_m,
                r.paper_printed_reaction_kn,
                r.paper_stationary_reaction_kn,
                r.paper_stationary_squat_m,
                r.paper_optimum_reaction_kn,
                r.optimum_reaction_kn,
                r.squat_depth_m,
                r.lower_bound_kn,
                r.model.paper_optimum_reaction_kn,
                r.model.optimum_reaction_kn
            )
            .unwrap();
        }
        for mo in [&self.moments_knm, &self.moments_physical_knm] {
            writeln!(
                w,
                "\nAt the critical instant, {} ({}, t = {:.4} s):",
                mo.solution, mo.model, mo.time_s
            )
            .unwrap();
            writeln!(
                w,
                "  R_x = {:.3} kN (printed {:.2} kN), R_y = {:.3} kN, ground moment {:.3} kN·m, centre of pressure {:.3} m ahead of the ankle (foot {:.3} m)",
                mo.rx_kn, mo.printed_rx_kn, mo.ry_kn, mo.ground_moment_knm, mo.centre_of_pressure_m, mo.foot_length_m
            )
            .unwrap();
            let (wj, ws) = mo.name_widths();
            for j in &mo.joints {
                let per_side = j
                    .per_side_knm
                    .map_or(format!("{:>9}     ", "(single)"), |v| {
                        format!("{v:>9.4} kN·m")
                    });
                let printed = j
                    .printed_knm
                    .map_or("not printed".into(), |v| format!("printed {v:>8.3} kN·m"));
                writeln!(
                    w,
                    "  {:<wj$}{:<ws$}{:>10.4} kN·m  per side {per_side}  {printed}",
                    j.joint, j.symbol, j.total_knm,
                )
                .unwrap();
            }
        }
        writeln!(w, "\nDiscrepancies with the paper").unwrap();
        for d in &self.discrepancies {
            writeln!(
                w,
                "- {} [{}]\n    printed:  {}\n    ours:     {}\n    evidence: {}",
                d.equation, d.id, d.printed, d.ours, d.evidence
            )
            .unwrap();
        }
        o
    }

    /// The Markdown report.
    pub fn markdown(&self) -> String {
        let mut o = String::new();
        let w = &mut o;
        writeln!(
            w,
            "# Touchdown on elasto-plastic mats: reproduction report\n"
        )
        .unwrap();
        writeln!(w, "Made by `touchdown paper`. All values SI inside; forces in kN, moments in kN·m, as the paper prints them.\n").unwrap();
        writeln!(w, "## Table 1: mats\n").unwrap();
        writeln!(w, "| row | type | C [kN/m] | l [m] (printed) | Δ [m] | R_Y [kN] | printed [kN] | difference |\n|---|---|---|---|---|---|---|---|").unwrap();
        for r in &self.table1 {
            writeln!(
                w,
                "| {} | {} | {} | {:.4} ({}) | {:.3} | {:.3} | {} | {:+.2} % |",
                r.row,
                r.kind,
                r.stiffness_kn_per_m.map_or("–".into(), |c| c.to_string()),
                r.elastic_deformation_m,
                r.printed_elastic_deformation_m
                    .map_or("–".into(), |x| x.to_string()),
                r.plastic_deformation_m,
                r.reaction_kn,
                r.printed_reaction_kn,
                r.reaction_difference_percent
            )
            .unwrap();
        }
        writeln!(
            w,
            "\n![reaction](mats_reaction.svg)\n\n![compression](mats_compression.svg)\n"
        )
        .unwrap();
        writeln!(w, "## Mass coefficients\n\n| | segment | printed | printed ×g [kg·m] | {} [kg·m] |\n|---|---|---|---|---|", self.spec_file()).unwrap();
        for m in &self.mass_coefficients {
            writeln!(
                w,
                "| {} | {} | {} | {:.4} | {:.4} |",
                m.name, m.segment, m.printed_technical, m.printed_kg_m, m.model_kg_m
            )
            .unwrap();
        }
        writeln!(w, "\nThe paper's L_S is not stated; fitted to the three printed optimum reactions through the corrected (23): L_S = {:.4} m, residuals {:+.3} %, {:+.3} %, {:+.3} % at h = 5, 2, 0.5 m. Ȳ2 = {:.4} m from the leg limits of {}.\n", self.leg_fit.leg_length_m, self.leg_fit.residuals_percent[0], self.leg_fit.residuals_percent[1], self.leg_fit.residuals_percent[2], self.max_squat_m, self.spec).unwrap();
        writeln!(w, "## Optimal touchdown on a rigid floor\n").unwrap();
        writeln!(w, "Formulation (i) is the paper's min–max over U0 with the corrected (14). Formulation (ii) adds: the centre of mass arrives at −V1 (non-impulsive contact, the fall's momentum is kept), R_Y ≥ 0 throughout, torso and arm angles within the spec's limits. The bound is Mg(1 + h/d) for the stopping distance d of (ii).\n").unwrap();
        writeln!(w, "| h [m] | printed | corrected (23) | Y2* [m] | (i) numeric | (i) CM speed at contact [m/s] | (ii) | (ii) Y2 [m] | (ii) C1, C2 | bound | {0} (i) | {0} (ii) |\n|---|---|---|---|---|---|---|---|---|---|---|---|", self.model).unwrap();
        for r in &self.optimum {
            writeln!(w, "| {} | {:.2} | {:.3} | {:.4} | {:.4} | {:.3} | {:.3} | {:.4} | {:.4}, {:.4} | {:.3} | {:.4} | {:.3} |", r.height_m, r.paper_printed_reaction_kn, r.paper_stationary_reaction_kn, r.paper_stationary_squat_m, r.paper_optimum_reaction_kn, (r.paper_optimum.cm_velocity_at_contact_m_per_s * 1e3).round() / 1e3 + 0.0, r.optimum_reaction_kn, r.squat_depth_m, r.c1, r.c2, r.lower_bound_kn, r.model.paper_optimum_reaction_kn, r.model.optimum_reaction_kn).unwrap();
        }
        writeln!(w, "\nFormulation (i) is degenerate: its minimum is R_Y ≡ Mg, reached wherever A0 = 0. There the body's centre of mass is at rest at contact: the motion never absorbs the fall. Formulation (ii) makes A0 = M·A1, so R_Y(t) = Mg + M·A1·ω² sin(ωt + α), which no choice of C1, C2 changes; its optimum is the deepest squat the limits allow, and R_Y(0) = 0 exactly (the feet are unloaded at the first instant).\n").unwrap();
        writeln!(w, "![landing](landing_reaction.svg)\n\n![peak](peak_vs_height.svg)\n\n![stick](landing_stick.svg)\n").unwrap();
        for mo in [&self.moments_knm, &self.moments_physical_knm] {
            writeln!(
                w,
                "### Reaction and moments: {} ({})\n",
                mo.solution, mo.model
            )
            .unwrap();
            writeln!(w, "t = {:.4} s, Y2 = {:.4} m, C1 = {:.4}, C2 = {:.4}. R_x = {:.3} kN (printed {} kN), R_y = {:.3} kN, ground moment {:.3} kN·m: the centre of pressure lies {:.3} m ahead of the ankle, the foot is {:.3} m long{}.\n", mo.time_s, mo.squat_depth_m, mo.c1, mo.c2, mo.rx_kn, mo.printed_rx_kn, mo.ry_kn, mo.ground_moment_knm, mo.centre_of_pressure_m, mo.foot_length_m, if mo.centre_of_pressure_m > mo.foot_length_m || mo.centre_of_pressure_m < 0.0 { " (outside the foot: the feet would tip; the kinematics does not constrain the centre of pressure)" } else { "" }).unwrap();
            writeln!(w, "| joint | moment | total [kN·m] | per side [kN·m] | printed [kN·m] |\n|---|---|---|---|---|").unwrap();
            for j in &mo.joints {
                writeln!(
                    w,
                    "| {} | {} | {:.4} | {} | {} |",
                    j.joint,
                    j.symbol,
                    j.total_knm,
                    j.per_side_knm
                        .map_or("– (single)".into(), |v| format!("{v:.4}")),
                    j.printed_knm.map_or("–".into(), |p| p.to_string())
                )
                .unwrap();
            }
            writeln!(w).unwrap();
        }
        writeln!(w, "Moment convention: the moment the parent segment exerts on the child, positive in the sense of increasing φ of the child (see generated/{}.md). At the paper's optimum the torso and arms (C < 0) pass the vertical at t2 with zero angular acceleration, so the hip and shoulder moments vanish there; all the load is in the knee and ankle.\n", self.model).unwrap();
        writeln!(w, "## Discrepancies with the paper\n\n| equation | printed | ours | evidence |\n|---|---|---|---|").unwrap();
        for d in &self.discrepancies {
            writeln!(
                w,
                "| {} | {} | {} | {} |",
                d.equation,
                d.printed.replace('|', "\\|"),
                d.ours.replace('|', "\\|"),
                d.evidence.replace('|', "\\|")
            )
            .unwrap();
        }
        o
    }

    /// The files of the report folder: name and contents.
    pub fn files(&self) -> Result<Vec<(String, Vec<u8>)>, serde_json::Error> {
        let mut files = vec![
            ("report.md".to_string(), self.markdown().into_bytes()),
            ("report.json".to_string(), serde_json::to_vec_pretty(self)?),
        ];
        for (name, svg) in &self.plots {
            files.push((name.clone(), svg.clone().into_bytes()));
        }
        Ok(files)
    }

    /// Writes the report folder by the rules of [`crate::out_dir`]: only a
    /// new directory or a previous report is replaced, atomically.
    pub fn write(&self, dir: &Path) -> Result<Written, OutError> {
        let out = out_dir::check(dir)?;
        let files = self.files().map_err(|e| OutError::Io {
            step: "rendering report.json for",
            path: dir.display().to_string(),
            source: e.into(),
        })?;
        let files: Vec<(&str, &[u8])> = files
            .iter()
            .map(|(n, b)| (n.as_str(), b.as_slice()))
            .collect();
        out.write(&files)
    }
}
