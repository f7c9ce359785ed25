//! The predictive landing over drop heights and surfaces
//! (`touchdown predict --sweep`): for every surface, the optimal landing
//! ([`crate::predict`]) at each height, searched from the nominal start at
//! the lowest height and warm-started from the previous feasible height's
//! optimum above it (and afresh from the nominal start when that finds
//! nothing feasible), then down again from the landing above wherever a
//! height came out infeasible or harder than a higher one; the highest
//! height each surface allows within strength; the values measured in
//! gymnasts' landings beside them; and the plots.

use crate::models::Model;
use crate::predict::{
    beyond_heel_tolerance, beyond_measured, feet, Inputs, LandingError, LandingOut, Prediction,
    Problem,
};
use crate::simulate::Simulation;
use crate::svg::{line_plot, stick_figures, Frame, GroundForce, Plot, Reference, Series, Stroke};
use std::collections::BTreeMap;
use std::fmt::Write;

/// The drop heights of the sweep (m): the 0.32–1.28 m of McNitt-Gray's
/// (1993) drop landings, and on to the paper's 5 m.
pub const HEIGHTS: [f64; 7] = [0.32, 0.72, 1.28, 2.0, 3.0, 4.0, 5.0];
/// The surfaces of the sweep, as `surface-spec/surfaces.toml` names them.
pub const SURFACES: [&str; 5] = ["rigid", "paper-a", "paper-b", "paper-c", "competition"];

/// One optimal landing of the sweep. The numbers of a landing are given
/// only when it is feasible (`null` otherwise: no number beyond strength
/// or range is reported as a landing).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    pub surface: String,
    pub height_m: f64,
    pub feasible: bool,
    pub peak_vertical_grf_n: Option<f64>,
    pub peak_vertical_grf_bw: Option<f64>,
    pub time_to_peak_s: Option<f64>,
    pub peak_joint_moments_nm_per_kg: Option<BTreeMap<String, f64>>,
    pub strength_utilization_max: Option<f64>,
    pub max_mat_compression_m: Option<f64>,
    /// When infeasible: the smallest strength scale tried that made it feasible.
    pub strength_needed_factor: Option<f64>,
    /// Feasible, but more on each foot than a heel bears before it breaks
    /// ([`crate::predict::HEEL_FRACTURE_N`]).
    pub beyond_heel_tolerance: bool,
    pub evaluations: usize,
    pub solve_time_s: f64,
}

/// A value measured in human landings, to set beside the predictions.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Measured {
    pub what: &'static str,
    pub value: &'static str,
    pub source: &'static str,
}

/// The measured landings the sweep is compared with.
pub const MEASURED: [Measured; 4] = [
    Measured {
        what: "peak vertical ground reaction, gymnasts' drop landings from 0.32, 0.72 and 1.28 m",
        value: "3.9–11 BW",
        source: "McNitt-Gray 1993, J Biomech 26:1037–1046",
    },
    Measured {
        what: "peak knee moment, drop landings from 0.44 m",
        value: "1.9–2.2 N·m/kg",
        source: "as collected in issue 7 (drop-landing studies)",
    },
    Measured {
        what: "simulated peak force of a gymnast landing on a competition mat",
        value: "8.6 kN",
        source: "Mills, Yeadon & Pain 2010",
    },
    Measured {
        what: "force at which a heel (calcaneus) broke under a high-rate axial load, 50th-percentile male cadaver legs, per foot",
        value: "5.4 ± 0.8 kN",
        source: "Virginia Tech, Sex-based differences in calcaneal injury tolerances under high-rate loading (https://vtechworks.lib.vt.edu/items/11b03a52-314b-43b0-ab50-98920a631b2b)",
    },
];

/// The whole sweep.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SweepOut {
    pub model: String,
    pub heights_m: Vec<f64>,
    pub surfaces: Vec<String>,
    pub rows: Vec<Row>,
    /// Per surface: the highest height of the sweep with a feasible
    /// landing (`None`: none). A body that lands a fall can land a shorter
    /// one, so a lower height the search did not land is its miss, and
    /// the warnings name it.
    pub highest_feasible_height_m: BTreeMap<String, Option<f64>>,
    pub measured: Vec<Measured>,
    /// Why the predictions differ from the measured landings.
    pub differences: Vec<&'static str>,
    pub warnings: Vec<String>,
    pub solve_time_s: f64,
    /// The landings themselves, for the plots (not printed).
    #[serde(skip)]
    pub landings: Vec<(LandingOut, Simulation)>,
}

/// Why the model's optimal landings differ from measured ones.
pub const DIFFERENCES: [&str; 5] = [
    "every row is one CMA-ES search over the plan family (and a second from a gentler landing above), not a proven optimum: its peak is a landing the model can make, an upper bound on the model's optimal peak; direct collocation (predict --method collocation --solver ipopt, its re-integration within 5 %) found peaks 17–66 % lower on six of seven rows, further below the measured landings",
    "the segments are rigid: the soft tissue and wobbling masses of a real body (which lower impact peaks) are lumped into the foot contact's stiffness and damping only",
    "the optimum minimises the peak force; gymnasts land to stick the landing, often stiffer, so measured peaks spread above the optimum",
    "the strength data are one elite gymnast's (RBDL GymnastWholeBody, 69.6 kg) doubled for the lumped sides; the optimum presses against them and against the joint ranges, so it depends on both; its knee moments, up to about 4 N·m/kg per leg, exceed adult men's measured isometric knee extension (2.92–3.45 N·m/kg per leg at mid-range, Šarabon et al. 2021): an elite gymnast's landings, not a general athlete's",
    "the heel pad under the rigid floor (stiffness, damping) and the competition mat's damping (fitted to a 24 kg impactor from an assumed 1.5 m) are assumptions of surface-spec/surfaces.toml, not measurements",
];

/// Runs the sweep: `evaluations` per CMA-ES start at the lowest height,
/// half as many for the warm-started heights above; `progress` receives a
/// line per landing solved.
///
/// The surfaces are independent: they run in parallel (each surface's
/// landings in order, warm-started up its heights; every search is seeded,
/// so the result does not depend on the threads).
pub fn sweep(
    m: &'static Model,
    heights: &[f64],
    surfaces: &[&str],
    starts: usize,
    evaluations: usize,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<SweepOut, LandingError> {
    use rayon::prelude::*;
    let t0 = std::time::Instant::now();
    let runs: Vec<Result<SurfaceRun, LandingError>> = surfaces
        .par_iter()
        .map(|&surface| surface_run(m, heights, surface, starts, evaluations, progress))
        .collect();
    let mut rows = Vec::new();
    let mut landings = Vec::new();
    let mut highest = BTreeMap::new();
    let mut warnings = Vec::new();
    for (run, &surface) in runs.into_iter().zip(surfaces) {
        let run = run?;
        rows.extend(run.rows);
        landings.extend(run.landings);
        warnings.extend(run.warnings);
        highest.insert(surface.to_string(), run.top);
    }
    Ok(SweepOut {
        model: m.name.into(),
        heights_m: heights.to_vec(),
        surfaces: surfaces.iter().map(|s| s.to_string()).collect(),
        rows,
        highest_feasible_height_m: highest,
        measured: MEASURED.to_vec(),
        differences: DIFFERENCES.to_vec(),
        warnings,
        solve_time_s: t0.elapsed().as_secs_f64(),
        landings,
    })
}

/// One surface's landings of the sweep, up its heights.
struct SurfaceRun {
    rows: Vec<Row>,
    landings: Vec<(LandingOut, Simulation)>,
    warnings: Vec<String>,
    /// The highest height with a feasible landing.
    top: Option<f64>,
}

fn surface_run(
    m: &'static Model,
    heights: &[f64],
    surface: &str,
    starts: usize,
    evaluations: usize,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<SurfaceRun, LandingError> {
    let mut rows = Vec::new();
    let mut landings = Vec::new();
    let mut warnings = Vec::new();
    let inputs = Inputs::load(m, surface)?;
    let feet = feet(m, &inputs.joints);
    let problem = |h: f64, warm: bool| Problem {
        rescue_evaluations: evaluations,
        ..inputs.problem(
            m,
            h,
            if warm {
                (evaluations / 2).max(50)
            } else {
                evaluations
            },
            starts,
        )
    };
    // Up the heights, each from the optimum of the last feasible one below
    // (without a feasible plan from it, the search adds fresh starts from
    // the nominal one: `predict::RESCUE_STARTS`).
    let say = |h: f64, r: &Prediction, time: f64, how: &str| {
        progress(&if r.best.feasible {
            format!(
                "{surface}, h = {h} m{how}: feasible, {:.2} BW, in {time:.1} s",
                r.best.peak_bw
            )
        } else {
            format!("{surface}, h = {h} m{how}: NOT feasible within strength, in {time:.1} s")
        })
    };
    let mut found: Vec<(Prediction, f64)> = Vec::with_capacity(heights.len());
    let mut warm: Option<Vec<f64>> = None;
    for &h in heights {
        let t = std::time::Instant::now();
        let r = problem(h, warm.is_some()).solve_from(warm.as_deref())?;
        if r.best.feasible {
            warm = Some(r.x.clone());
        }
        let time = t.elapsed().as_secs_f64();
        say(h, &r, time, "");
        found.push((r, time));
    }
    // Down again: a height that came out infeasible, or with a higher peak
    // than the nearest feasible height above it, searched from that
    // optimum. A body that lands a fall can land a shorter one, and should
    // not need more force for it, so either is the search missing a
    // landing; the better of the two searches stands, and a warning names
    // the height when neither is right.
    // Feasible before infeasible; then the lower peak, or the smaller
    // strength a landing needs.
    let better = |a: &Prediction, b: &Prediction| {
        let need = |r: &Prediction| r.strength_needed.unwrap_or(f64::INFINITY);
        match (a.best.feasible, b.best.feasible) {
            (true, true) => a.best.peak_bw < b.best.peak_bw,
            (false, false) => need(a) < need(b),
            (a, _) => a,
        }
    };
    let mut above: Option<usize> = None;
    for i in (0..heights.len()).rev() {
        if let Some(j) = above {
            let top_bw = found[j].0.best.peak_bw;
            let misses = |s: &crate::predict::Scored| !s.feasible || s.peak_bw > top_bw;
            if misses(&found[i].0.best) {
                let t = std::time::Instant::now();
                let x = found[j].0.x.clone();
                let again = Problem {
                    rescue: false,
                    ..problem(heights[i], true)
                }
                .solve_from(Some(&x))?;
                let how = format!(", again from the {} m landing", heights[j]);
                say(heights[i], &again, t.elapsed().as_secs_f64(), &how);
                let (r, time) = &mut found[i];
                let evaluations = r.evaluations + again.evaluations;
                if better(&again, r) {
                    *r = again;
                }
                r.evaluations = evaluations;
                *time += t.elapsed().as_secs_f64();
                if misses(&r.best) {
                    let here = if r.best.feasible {
                        format!("{:.2} BW", r.best.peak_bw)
                    } else {
                        "no landing within strength".into()
                    };
                    warnings.push(format!(
                        "{surface}, {} m: {here}, yet {} m was landed at {top_bw:.2} BW, also searched from that landing: the search misses a better landing here",
                        heights[i], heights[j]
                    ));
                }
            }
        }
        let r = &found[i].0.best;
        if r.feasible && above.is_none_or(|j| r.peak_bw <= found[j].0.best.peak_bw) {
            above = Some(i);
        }
    }
    let mut top = None;
    for (&h, (r, time)) in heights.iter().zip(found) {
        if r.best.feasible {
            top = Some(h);
        }
        let mut out = inputs.out(m, h, &r.best);
        out.evaluations = r.evaluations;
        out.solve_time_s = time;
        out.strength_needed_factor = r.strength_needed;
        if let Some(w) = beyond_measured(out.peak_vertical_grf_bw, h, out.feasible) {
            warnings.push(format!("{surface}, {h} m: {w}"));
        }
        let heel = beyond_heel_tolerance(out.peak_vertical_grf_n, feet, out.feasible);
        if let Some(w) = &heel {
            warnings.push(format!("{surface}, {h} m: {w}"));
        }
        let ok = |v| out.feasible.then_some(v);
        rows.push(Row {
            surface: surface.into(),
            height_m: h,
            feasible: out.feasible,
            peak_vertical_grf_n: ok(out.peak_vertical_grf_n),
            peak_vertical_grf_bw: ok(out.peak_vertical_grf_bw),
            time_to_peak_s: ok(out.time_to_peak_s),
            peak_joint_moments_nm_per_kg: out
                .feasible
                .then(|| out.peak_joint_moments_nm_per_kg.clone()),
            strength_utilization_max: ok(out.strength_utilization_max),
            max_mat_compression_m: ok(out.max_mat_compression_m),
            strength_needed_factor: out.strength_needed_factor,
            beyond_heel_tolerance: heel.is_some(),
            evaluations: out.evaluations,
            solve_time_s: out.solve_time_s,
        });
        landings.push((out, r.best.simulation));
    }
    Ok(SurfaceRun {
        rows,
        landings,
        warnings,
        top,
    })
}

impl SweepOut {
    /// The joints of the table, in the model's order.
    fn joints(&self) -> Vec<String> {
        self.landings
            .first()
            .map(|l| l.0.peak_joint_moments_nm_per_kg.keys().cloned().collect())
            .unwrap_or_default()
    }

    /// The table as plain text (`md`: as a Markdown table).
    pub fn table(&self, md: bool) -> String {
        let joints = self.joints();
        let mut o = String::new();
        let mut head = vec![
            "surface".to_string(),
            "h [m]".into(),
            "feasible".into(),
            "peak [kN]".into(),
            "peak [BW]".into(),
            "t_peak [ms]".into(),
        ];
        head.extend(joints.iter().map(|j| format!("{j} [N·m/kg]")));
        head.push("mat [mm]".into());
        let mut lines = vec![head];
        for r in &self.rows {
            let mut l = vec![
                r.surface.clone(),
                format!("{}", r.height_m),
                if r.feasible {
                    "yes".into()
                } else {
                    match r.strength_needed_factor {
                        Some(f) => format!("no ({f}× strength)"),
                        None => format!(
                            "no (not found up to {}× strength)",
                            crate::predict::STRENGTH_SCALES
                                [crate::predict::STRENGTH_SCALES.len() - 1]
                        ),
                    }
                },
                match r.peak_vertical_grf_n {
                    Some(n) if r.beyond_heel_tolerance => format!("{:.2} (×)", n * 1e-3),
                    n => opt(n, 1e-3, 2),
                },
                match r.peak_vertical_grf_bw {
                    Some(bw) if beyond_measured(bw, r.height_m, r.feasible).is_some() => {
                        format!("{bw:.2} (!)")
                    }
                    bw => opt(bw, 1.0, 2),
                },
                opt(r.time_to_peak_s, 1e3, 1),
            ];
            l.extend(joints.iter().map(|j| {
                opt(
                    r.peak_joint_moments_nm_per_kg
                        .as_ref()
                        .and_then(|m| m.get(j).copied()),
                    1.0,
                    2,
                )
            }));
            l.push(opt(r.max_mat_compression_m, 1e3, 1));
            lines.push(l);
        }
        let widths: Vec<usize> = (0..lines[0].len())
            .map(|c| {
                lines
                    .iter()
                    .map(|l| l[c].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        for (k, l) in lines.iter().enumerate() {
            let cells: Vec<String> = l
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:<w$}"))
                .collect();
            if md {
                writeln!(o, "| {} |", cells.join(" | ")).unwrap();
                if k == 0 {
                    let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
                    writeln!(o, "|-{}-|", rule.join("-|-")).unwrap();
                }
            } else {
                writeln!(o, "{}", cells.join("  ").trim_end()).unwrap();
            }
        }
        o
    }

    /// What `predict --sweep` prints.
    pub fn text(&self, md: bool) -> String {
        let mut o = String::new();
        let h2 = if md { "## " } else { "" };
        writeln!(
            o,
            "{}Optimal landings of model {} (peak vertical ground reaction minimised within strength)\n",
            if md { "# " } else { "" },
            self.model
        )
        .unwrap();
        o.push_str(&self.table(md));
        if self.rows.iter().any(|r| {
            r.peak_vertical_grf_bw
                .is_some_and(|bw| beyond_measured(bw, r.height_m, r.feasible).is_some())
        }) {
            writeln!(
                o,
                "\n(!): a peak above every measured gymnasts' drop landing, a limit of this model (see the warnings below)"
            )
            .unwrap();
        }
        if self.rows.iter().any(|r| r.beyond_heel_tolerance) {
            writeln!(
                o,
                "(×): more on each foot than a heel bears before it breaks (5.4 ± 0.8 kN, cadaver tests): within strength, but a landing that would likely fracture the calcaneus"
            )
            .unwrap();
        }
        writeln!(
            o,
            "\n{h2}Highest height within strength (of the heights swept)"
        )
        .unwrap();
        for (s, h) in &self.highest_feasible_height_m {
            let v = match h {
                Some(h) => format!("{h} m"),
                None => "none of the heights".to_string(),
            };
            writeln!(o, "{}{s}: {v}", if md { "- " } else { "  " }).unwrap();
        }
        writeln!(o, "\n{h2}Measured landings").unwrap();
        for m in &self.measured {
            writeln!(
                o,
                "{}{}: {} ({})",
                if md { "- " } else { "  " },
                m.what,
                m.value,
                m.source
            )
            .unwrap();
        }
        writeln!(o, "\n{h2}Why the model differs").unwrap();
        for d in &self.differences {
            writeln!(o, "{}{d}", if md { "- " } else { "  " }).unwrap();
        }
        for w in &self.warnings {
            writeln!(o, "{}warning: {w}", if md { "- " } else { "" }).unwrap();
        }
        writeln!(o, "\nsolved in {:.1} s", self.solve_time_s).unwrap();
        o
    }

    /// The plots: ground force and compression against time per surface,
    /// the joint moments against their strength envelope and a filmstrip
    /// of one landing per surface (the lowest height).
    pub fn plots(&self, m: &'static Model) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let weight = m.total_mass * m.gravity;
        for surface in &self.surfaces {
            let of: Vec<&(LandingOut, Simulation)> = self
                .landings
                .iter()
                .filter(|l| &l.0.surface == surface)
                .collect();
            let series = |f: &dyn Fn(&crate::simulate::Sample) -> f64| -> Vec<Series> {
                of.iter()
                    .enumerate()
                    .map(|(k, (l, sim))| Series {
                        name: format!(
                            "h = {} m{}",
                            l.height_m,
                            if l.feasible { "" } else { " (infeasible)" }
                        ),
                        points: thin(sim).map(|s| (s.t_s, f(s))).collect(),
                        color: k,
                        dash: Stroke::ALL[k % Stroke::ALL.len()],
                    })
                    .collect()
            };
            let grf = series(&|s| s.grf_y_n.iter().sum::<f64>() / 1e3);
            out.push((
                format!("grf_{surface}.svg"),
                line_plot(&Plot {
                    title: &format!(
                        "{}: optimal landings on {surface}, vertical ground reaction",
                        m.name
                    ),
                    xlabel: "t after touchdown [s]",
                    ylabel: "R_Y [kN]",
                    series: &grf,
                    markers: &[],
                    references: &[Reference {
                        name: "body weight".into(),
                        y: weight / 1e3,
                    }],
                }),
            ));
            let comp = series(&|s| s.compression_m * 1e3);
            out.push((
                format!("compression_{surface}.svg"),
                line_plot(&Plot {
                    title: &format!(
                        "{}: optimal landings on {surface}, compression under the feet",
                        m.name
                    ),
                    xlabel: "t after touchdown [s]",
                    ylabel: "compression [mm]",
                    series: &comp,
                    markers: &[],
                    references: &[],
                }),
            ));
            let Some((l, sim)) = of.first() else { continue };
            let mut env = Vec::new();
            // The model's joint order, which the samples follow.
            for (j, name) in m.joint_segments.iter().map(|&s| m.joints[s]).enumerate() {
                env.push(Series {
                    name: format!("|{name} moment|"),
                    points: thin(sim).map(|s| (s.t_s, s.moments_nm[j].abs())).collect(),
                    color: j,
                    dash: Stroke::Solid,
                });
                env.push(Series {
                    name: format!("{name} strength"),
                    points: thin(sim).map(|s| (s.t_s, s.strength_nm[j])).collect(),
                    color: j,
                    dash: Stroke::Dashed,
                });
            }
            out.push((
                format!("moments_{surface}.svg"),
                line_plot(&Plot {
                    title: &format!(
                        "{}: joint moments and the strength of the acting muscles, {surface}, h = {} m",
                        m.name, l.height_m
                    ),
                    xlabel: "t after touchdown [s]",
                    ylabel: "moment [N·m]",
                    series: &env,
                    markers: &[],
                    references: &[],
                }),
            ));
            out.push((
                format!("filmstrip_{surface}.svg"),
                filmstrip(
                    m,
                    sim,
                    &format!("{}: {surface}, h = {} m", m.name, l.height_m),
                ),
            ));
        }
        out
    }

    /// Every file of the sweep's folder: the Markdown, the JSON, the plots.
    pub fn files(&self, m: &'static Model) -> Vec<(String, String)> {
        let mut files = vec![
            ("sweep.md".to_string(), self.text(true)),
            (
                "sweep.json".to_string(),
                serde_json::to_string_pretty(self).unwrap_or_default(),
            ),
        ];
        files.extend(self.plots(m));
        files
    }
}

/// A number scaled and rounded, or "—" when there is none.
fn opt(v: Option<f64>, scale: f64, digits: usize) -> String {
    v.map_or_else(|| "—".into(), |v| format!("{:.digits$}", v * scale))
}

/// Every sample up to 10 ms, then one per millisecond.
fn thin(sim: &Simulation) -> impl Iterator<Item = &crate::simulate::Sample> {
    let mut next = 0.0;
    sim.samples.iter().filter(move |s| {
        if s.t_s < 0.01 || s.t_s >= next {
            next = s.t_s + 1e-3;
            true
        } else {
            false
        }
    })
}

/// Five stick figures from touchdown to the peak and beyond, with the
/// ground force at the centre of pressure.
fn filmstrip(m: &'static Model, sim: &Simulation, title: &str) -> String {
    let peak = sim.time_to_peak_s;
    let times = [0.0, 0.5 * peak, peak, peak + 0.1, peak + 0.3];
    let frames: Vec<Frame> = times
        .iter()
        .filter_map(|&t| sim.samples.iter().find(|s| s.t_s >= t))
        .map(|s| Frame {
            caption: format!("t = {:.3} s", s.t_s),
            lines: crate::analysis::segment_lines(m, &s.q),
            force: s.cop_m.map(|x| GroundForce {
                at: (x, 0.0),
                fx: s.grf_x_n.iter().sum(),
                fy: s.grf_y_n.iter().sum(),
            }),
        })
        .collect();
    stick_figures(title, m.segments, &frames)
}
