//! The optimal landing: the activation [`Plan`] that minimises the peak
//! vertical ground reaction of a simulated landing ([`crate::simulate`])
//! on a surface, within human strength.
//!
//! Shooting over a plan of a few dozen numbers ([`Problem::plan`]): the
//! root angle and each joint's flexion and flexion rate at touchdown within
//! the strength file's ranges; per joint the target flexion at the nodes
//! and the stiffness and damping gains; one gain time course; the balance
//! gains at the foot. CMA-ES (the `cmaes` crate) searches it from the
//! nominal landing ([`Problem::start`]) with several seeds, each start
//! followed by a polish from its best. Strength holds by construction: a joint moment is an
//! activation |a| ≤ 1 of its torque generator. The other requirements are
//! penalties, and a plan is *feasible* when all of them vanish:
//! the joints stay within their anatomical ranges; the body ends at rest
//! (kinetic energy below 1 % of the fall's energy, at least 1 J) with its
//! centre of mass over the support; the surface does not bottom out beyond
//! its thickness; the simulation runs to the end (no collapse). The
//! centre of pressure lies between the contact points by construction
//! (compression-only columns).

use crate::models::Model;
use crate::simulate::{Landing, Plan, SimulateError, Simulation};
use crate::strength::{spec::Joint, JointStrength};
use crate::surface::Surface;
use cmaes::{CMAESOptions, DVector};
use std::sync::atomic::{AtomicU64, Ordering};

/// The strength scales tried when no landing is feasible at the spec's
/// strength.
pub const STRENGTH_SCALES: [f64; 5] = [1.25, 1.5, 2.0, 3.0, 4.0];
/// The starts [`Problem::solve_from`] adds, one after another, while
/// none has found a feasible plan.
pub const RESCUE_STARTS: usize = 2;
/// The ranges of a joint's gains: k_p (1/rad) and k_d (s/rad). The damping
/// gain stays below what the muscles' force–velocity relation already
/// gives (a = 0.3 at 1 rad/s): more makes the body numerically stiff
/// without changing what it can do.
pub const GAIN_RANGE: ((f64, f64), (f64, f64)) = ((0.0, 10.0), (0.0, 0.3));
/// The cost added to an infeasible plan (BW): more than any plausible peak.
pub const INFEASIBLE_COST: f64 = 100.0;
/// The search stops simulating a plan once its force passes this factor
/// times the best feasible peak found so far: the rest of its landing
/// cannot make it a candidate.
pub const ABORT_FACTOR: f64 = 1.5;
/// Node times of the activation plans (s after touchdown).
pub const NODES: [f64; 5] = [0.0, 0.05, 0.12, 0.25, 0.5];
/// Simulated time after touchdown (s).
pub const DURATION: f64 = 1.0;

/// How `predict` finds the optimal landing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// CMA-ES shooting over the plan ([`Problem::solve`]).
    Shooting,
    /// Shooting with a third of the budget, then the direct-collocation
    /// refinement of its optimum ([`crate::collocation::refine`]; a plastic
    /// bed as its regularised slider); when that optimum is infeasible,
    /// of the nominal landing first; the shooting result, with a warning,
    /// when no refinement converges.
    Collocation,
}

impl Method {
    /// Its name on the command line and in the JSON.
    pub fn name(self) -> &'static str {
        match self {
            Method::Shooting => "shooting",
            Method::Collocation => "collocation",
        }
    }
}

/// A predictive landing problem.
#[derive(Clone)]
pub struct Problem<'a> {
    pub model: &'static Model,
    pub surface: &'a Surface,
    /// Each joint's generators, in the model's joint order (the `strength`
    /// of `joints`, contiguous as the simulation takes them).
    pub strength: &'a [JointStrength],
    /// Each joint's strength-file entry: its touchdown ranges of angle and
    /// rate and the squat the search starts towards.
    pub joints: &'a [Joint],
    pub height: f64,
    /// The CMA-ES budget per start (function evaluations).
    pub evaluations: usize,
    /// Independent starts (seeds).
    pub starts: usize,
    /// The CMA-ES budget of each of the [`RESCUE_STARTS`] (fresh searches
    /// from the nominal start; the sweep gives its warm-started heights
    /// half its budget, their rescues the whole).
    pub rescue_evaluations: usize,
    /// Whether a search without a feasible plan adds the
    /// [`RESCUE_STARTS`] and then scans the strength it needs
    /// ([`STRENGTH_SCALES`]); the sweep's second search of a height, from
    /// a landing above, does neither (the first did both).
    pub rescue: bool,
}

/// The outcome of one plan.
#[derive(Clone, Debug)]
pub struct Scored {
    pub plan: Plan,
    pub simulation: Simulation,
    /// Peak vertical force over body weight.
    pub peak_bw: f64,
    /// The sum of the normalised violations (0 when feasible).
    pub violation: f64,
    pub feasible: bool,
}

/// The optimal landing found.
#[derive(Clone, Debug)]
pub struct Prediction {
    pub best: Scored,
    /// The search point of the best plan (a warm start for a neighbour).
    pub x: Vec<f64>,
    /// The best peak (BW) of each start that found a feasible plan.
    pub start_peaks_bw: Vec<f64>,
    /// (max − min)/min of those peaks; `None` with fewer than two.
    pub starts_spread: Option<f64>,
    /// When no feasible plan exists at the spec's strength: the smallest
    /// strength scale tried (1.25, 1.5, 2, 3, 4) at which one was found.
    pub strength_needed: Option<f64>,
    pub evaluations: usize,
}

impl Problem<'_> {
    /// The plan of a point of the search space (every coordinate mapped
    /// smoothly into its bounds).
    pub fn plan(&self, x: &[f64]) -> Plan {
        let m = self.model;
        let squash = |v: f64, (lo, hi): (f64, f64)| lo + (hi - lo) * 0.5 * (1.0 + v.tanh());
        let ns = m.segments.len();
        let root = (0..ns).find(|&s| m.parent[s].is_none()).unwrap_or(0);
        let bounds = |s: usize| {
            let (lo, hi) = (m.angle_min[s], m.angle_max[s]);
            if lo.is_finite() && hi.is_finite() {
                (lo, hi)
            } else {
                (-core::f64::consts::PI, core::f64::consts::PI)
            }
        };
        let mut posture = vec![0.0; ns];
        let mut rates = vec![0.0; ns];
        posture[root] = squash(x[0], bounds(root));
        let nj = self.strength.len();
        // φ_child = ψ + κ_child κ_parent φ_parent, parents first.
        for (j, &seg) in m.joint_segments.iter().enumerate() {
            let g = &self.strength[j];
            let theta = squash(x[1 + j], self.joints[j].touchdown);
            let (lo, hi) = self.joints[j].touchdown_rate;
            let theta_rate = if hi > lo {
                squash(x[1 + nj + j], (lo, hi))
            } else {
                lo
            };
            let p = m.parent[seg].unwrap_or(root);
            let kk = m.direction[seg] * m.direction[p];
            posture[seg] = (theta - g.offset) / g.sign + kk * posture[p];
            rates[seg] = theta_rate / g.sign + kk * rates[p];
        }
        let mut k = 1 + 2 * nj;
        let mut target = Vec::new();
        let mut gains = Vec::new();
        for g in self.strength {
            target.push(
                (0..NODES.len())
                    .map(|_| {
                        let v = squash(x[k], g.range);
                        k += 1;
                        v
                    })
                    .collect(),
            );
            let kp = squash(x[k], GAIN_RANGE.0);
            let kd = squash(x[k + 1], GAIN_RANGE.1);
            k += 2;
            gains.push([kp, kd]);
        }
        let gain_scale = (0..NODES.len())
            .map(|i| squash(x[k + i], (0.0, 1.0)))
            .collect();
        k += NODES.len();
        let balance = vec![squash(x[k], (0.0, 4.0)), squash(x[k + 1], (0.0, 1.0))];
        Plan {
            posture,
            rates,
            nodes: NODES.to_vec(),
            activation: vec![vec![0.0; NODES.len()]; nj],
            target,
            gains,
            gain_scale,
            balance,
        }
    }

    /// The start of the search, a nominal landing: the joints in the middle
    /// of their touchdown ranges, the targets moving from there to the
    /// strength file's balanced squat by 0.12 s, moderate gains relaxed at
    /// impact, and the root angle that puts the centre of mass above the
    /// surface contacts at touchdown.
    pub fn start(&self) -> Vec<f64> {
        let unsquash = |v: f64, (lo, hi): (f64, f64)| {
            (2.0 * (v - lo) / (hi - lo) - 1.0)
                .clamp(-0.95, 0.95)
                .atanh()
        };
        let mut x = vec![0.0];
        x.extend(std::iter::repeat_n(0.0, 2 * self.strength.len()));
        for (j, g) in self.strength.iter().enumerate() {
            let (lo, hi) = self.joints[j].touchdown;
            let td = 0.5 * (lo + hi);
            for &t in &NODES {
                let w = (t / 0.12).min(1.0);
                x.push(unsquash(td + w * (self.joints[j].squat - td), g.range));
            }
            x.extend([unsquash(4.0, GAIN_RANGE.0), unsquash(0.1, GAIN_RANGE.1)]);
        }
        for s in [0.3, 0.6, 1.0, 1.0, 1.0] {
            x.push(unsquash(s, (0.0, 1.0)));
        }
        x.extend([unsquash(2.0, (0.0, 4.0)), unsquash(0.3, (0.0, 1.0))]);
        let m = self.model;
        let mut best = (f64::INFINITY, 0.0);
        for k in 0..=60 {
            x[0] = -2.5 + 5.0 * f64::from(k) / 60.0;
            let mut q = self.plan(&x).posture;
            q.resize(m.n(), 0.0);
            let (mut c, mut p) = ([0.0; 2], vec![0.0; 2 * m.contacts.len()]);
            if m.centre_of_mass(&q, &mut c).is_err() || m.contact_positions(&q, &mut p).is_err() {
                continue;
            }
            let xs: Vec<f64> = crate::simulate::surface_points(m)
                .map(|c| p[2 * c])
                .collect();
            let mid = xs.iter().sum::<f64>() / xs.len().max(1) as f64;
            if (c[0] - mid).abs() < best.0 {
                best = ((c[0] - mid).abs(), x[0]);
            }
        }
        x[0] = best.1;
        x
    }

    /// The plan the search starts from (see [`Problem::start`]).
    pub fn nominal(&self) -> Plan {
        self.plan(&self.start())
    }

    /// Simulates and scores one plan at a strength scale, keeping every
    /// step's sample when `record` (the search keeps only the summary).
    pub fn score(&self, plan: Plan, scale: f64, record: bool) -> Result<Scored, SimulateError> {
        self.score_below(plan, scale, record, f64::INFINITY)
    }

    /// As [`Problem::score`], the simulation stopped once the vertical
    /// force passes `abort_bw` body weights.
    fn score_below(
        &self,
        plan: Plan,
        scale: f64,
        record: bool,
        abort_bw: f64,
    ) -> Result<Scored, SimulateError> {
        let m = self.model;
        let weight = m.total_mass * m.gravity;
        let sim = Landing {
            model: self.model,
            surface: self.surface,
            strength: self.strength,
            strength_scale: scale,
            plan: &plan,
            height: self.height,
            duration: DURATION,
            record,
            abort_above_n: abort_bw * weight,
        }
        .simulate()?;
        let fall = (weight * self.height).max(1.0);
        let rest = (sim.final_kinetic_j - (0.01 * fall).max(1.0)).max(0.0) / fall;
        let violation = sim.range_violation_rad
            + rest
            + if sim.final_balance_m.is_finite() {
                sim.final_balance_m / 0.1
            } else {
                10.0
            }
            + sim.bottoming_m / 0.01
            + if sim.completed {
                0.0
            } else {
                1.0 + 10.0 * (1.0 - sim.simulated_s / DURATION).max(0.0)
            };
        let feasible = violation <= 1e-9;
        Ok(Scored {
            peak_bw: sim.peak_vertical_grf_n / weight,
            plan,
            simulation: sim,
            violation,
            feasible,
        })
    }

    /// The search's cost: the peak (BW) of a feasible plan; above every
    /// feasible plan of a plausible peak, an infeasible one by its
    /// violation (so that the search never trades feasibility for force).
    /// A plan whose force passes `abort_bw` is stopped there, worse than
    /// the best by [`ABORT_FACTOR`] whether feasible or not: it costs as an
    /// infeasible plan of no violation, with the force it had reached.
    fn cost(&self, x: &[f64], scale: f64, abort_bw: f64) -> f64 {
        match self.score_below(self.plan(x), scale, false, abort_bw) {
            Ok(s) if s.simulation.aborted => INFEASIBLE_COST + s.peak_bw,
            Ok(s) if s.peak_bw.is_finite() => {
                if s.feasible {
                    s.peak_bw
                } else {
                    INFEASIBLE_COST + 100.0 * s.violation + s.peak_bw
                }
            }
            _ => 1e6,
        }
    }

    /// One CMA-ES run from `x0` with step size `sigma` and a seed: the best
    /// point and the evaluations spent.
    fn run(
        &self,
        x0: &[f64],
        sigma: f64,
        seed: u64,
        scale: f64,
        evaluations: usize,
    ) -> (Vec<f64>, usize) {
        // The abort threshold (BW, as f64 bits), set between generations
        // from the best feasible plan so far: every plan of a generation is
        // scored against the same threshold, so the search is repeatable.
        let abort = AtomicU64::new(f64::INFINITY.to_bits());
        crate::progress::run_begins();
        let f = |x: &DVector<f64>| {
            let bw = f64::from_bits(abort.load(Ordering::Relaxed));
            self.cost(x.as_slice(), scale, bw)
        };
        let Ok(mut cma) = CMAESOptions::new(x0.to_vec(), sigma)
            .seed(seed)
            .max_function_evals(evaluations)
            .tol_fun(1e-6)
            .build(f)
        else {
            return (x0.to_vec(), 0);
        };
        let result = loop {
            if let Some(done) = cma.next_parallel() {
                break done;
            }
            let mut best_bw = None;
            if let Some(b) = cma.overall_best_individual() {
                if b.value < INFEASIBLE_COST {
                    abort.store((ABORT_FACTOR * b.value).to_bits(), Ordering::Relaxed);
                    best_bw = Some(b.value);
                }
            }
            crate::progress::search(cma.function_evals(), evaluations, best_bw);
        };
        let evals = cma.function_evals();
        let best = result
            .overall_best
            .map(|b| b.point.as_slice().to_vec())
            .unwrap_or_else(|| x0.to_vec());
        (best, evals)
    }

    /// Finds the optimal landing from the nominal start.
    pub fn solve(&self) -> Result<Prediction, SimulateError> {
        self.solve_from(None)
    }

    /// Finds the optimal landing: [`Problem::starts`] CMA-ES runs from
    /// `warm` (a neighbouring problem's optimum, searched with a smaller
    /// step) or from the nominal start, each with its own seed and then
    /// polished by a short run with a small step from its best; without a
    /// feasible plan, up to [`RESCUE_STARTS`] more from the nominal start
    /// before the landing is called infeasible; the best polished start is
    /// the answer, and the spread of the feasible polished starts' peaks
    /// the evidence.
    pub fn solve_from(&self, warm: Option<&[f64]>) -> Result<Prediction, SimulateError> {
        let nominal = self.start();
        let x0 = warm.map_or_else(|| nominal.clone(), <[f64]>::to_vec);
        let sigma = if warm.is_some() { 0.15 } else { 0.3 };
        let mut evaluations = 0;
        let mut best: Option<(Scored, Vec<f64>)> = None;
        let mut peaks = Vec::new();
        let rank = |s: &Scored| {
            (
                s.feasible,
                -s.peak_bw - if s.feasible { 0.0 } else { 100.0 * s.violation },
            )
        };
        let rescues = if self.rescue { RESCUE_STARTS } else { 0 };
        for seed in 0..(self.starts + rescues) as u64 {
            // Without a feasible plan after the starts, up to RESCUE_STARTS
            // more from the nominal start with their own seeds: one CMA-ES
            // run can miss every feasible plan (paper-c from 0.32 m, one
            // start of two), and "infeasible" must not mean "unlucky".
            let rescue = seed >= self.starts as u64;
            if rescue && best.as_ref().is_some_and(|b| b.0.feasible) {
                break;
            }
            let (from, step, budget) = if rescue {
                (&nominal, 0.3, self.rescue_evaluations)
            } else {
                (&x0, sigma, self.evaluations)
            };
            // A global run, then a local polish from its best with a small
            // step: the starts are compared after their polish.
            crate::progress::search_start(
                seed as usize + 1,
                self.starts + if rescue { rescues } else { 0 },
                budget,
            );
            let (x, e) = self.run(from, step, seed + 1, 1.0, budget);
            let (xp, ep) = self.run(&x, 0.05, 1000 + seed, 1.0, (budget / 3).max(50));
            evaluations += e + ep;
            let (s, sp) = (
                self.score(self.plan(&x), 1.0, false)?,
                self.score(self.plan(&xp), 1.0, false)?,
            );
            let (s, x) = if rank(&sp) > rank(&s) {
                (sp, xp)
            } else {
                (s, x)
            };
            if s.feasible {
                peaks.push(s.peak_bw);
            }
            if best.as_ref().is_none_or(|b| rank(&s) > rank(&b.0)) {
                best = Some((s, x));
            }
        }
        let (top, x) = best.map_or_else(|| (None, x0.clone()), |(s, x)| (Some(s), x));
        let plan = top.map_or_else(|| self.plan(&x), |t| t.plan);
        // The best plan again, with every step's sample for the output.
        let best = self.score(plan, 1.0, true)?;
        let spread = spread(&peaks);
        let mut strength_needed = None;
        if !best.feasible && self.rescue {
            // The scales in turn: the best plan at a scale first, then a
            // short search from it. (A bisection from 4× was tried: a
            // single failed short search there hid every smaller factor a
            // search at that scale would have found.)
            for scale in STRENGTH_SCALES {
                let mut found = self.score(self.plan(&x), scale, false)?.feasible;
                evaluations += 1;
                if !found {
                    let (xs, e) = self.run(&x, 0.15, 101, scale, (self.evaluations / 8).max(50));
                    evaluations += e + 1;
                    found = self.score(self.plan(&xs), scale, false)?.feasible;
                }
                if found {
                    strength_needed = Some(scale);
                    break;
                }
            }
        }
        Ok(Prediction {
            best,
            x,
            start_peaks_bw: peaks,
            starts_spread: spread,
            strength_needed,
            evaluations,
        })
    }
}

/// The largest plan file `simulate --plan` reads (bytes).
pub const PLAN_CAP: u64 = 1 << 20;

/// The drop heights the predictive landing admits (m): the simulation
/// starts at touchdown and neglects air resistance (eq. 1), as the paper.
pub const HEIGHT_RANGE: (f64, f64) = (0.05, 10.0);

/// Why a landing cannot be simulated or predicted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LandingError {
    #[error(transparent)]
    Surface(#[from] crate::surface::SurfaceError),
    #[error(transparent)]
    Strength(#[from] crate::strength::spec::StrengthError),
    #[error("{0}")]
    Simulate(#[from] SimulateError),
    #[error("--plan {file}: {message}")]
    Plan { file: String, message: String },
    #[error("model {0} has no joints, so there is no landing motion to optimise; `touchdown simulate --model {0}` drops it as it is")]
    NoJoints(&'static str),
}

/// Values by name, in the names' order (the history's maps).
fn named<S: AsRef<str>>(
    names: &[S],
    values: impl IntoIterator<Item = f64>,
) -> std::collections::BTreeMap<String, f64> {
    names
        .iter()
        .zip(values)
        .map(|(n, v)| (n.as_ref().to_string(), v))
        .collect()
}

/// One sample of the history, as `--json` prints it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct HistoryOut {
    pub t_s: f64,
    pub grf_y_n: f64,
    pub grf_x_n: f64,
    pub cop_m: Option<f64>,
    pub compression_m: f64,
    pub moments_nm: std::collections::BTreeMap<String, f64>,
    pub utilization: std::collections::BTreeMap<String, f64>,
    pub contacts_grf_y_n: std::collections::BTreeMap<String, f64>,
}

/// A simulated or predicted landing, as `--json` prints it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LandingOut {
    pub model: String,
    pub height_m: f64,
    pub surface: String,
    pub surface_source: String,
    pub strength_source: String,
    pub feasible: bool,
    /// The sum of the normalised violations (0 when feasible).
    pub violation: f64,
    pub peak_vertical_grf_n: f64,
    pub peak_vertical_grf_bw: f64,
    pub time_to_peak_s: f64,
    pub peak_joint_moments_nm_per_kg: std::collections::BTreeMap<String, f64>,
    pub strength_utilization_max: f64,
    pub cop_within_foot: bool,
    pub max_mat_compression_m: f64,
    pub range_violation_rad: f64,
    pub final_kinetic_j: f64,
    pub completed: bool,
    /// `predict`: the best peaks (BW) of the starts that found a feasible
    /// plan, and their spread (max − min)/min.
    pub start_peaks_bw: Vec<f64>,
    pub starts_agreeing: Option<f64>,
    /// `predict`, when infeasible: the smallest strength scale tried at
    /// which a feasible landing was found.
    pub strength_needed_factor: Option<f64>,
    pub evaluations: usize,
    pub solve_time_s: f64,
    /// How the optimum was found: `shooting`, or `collocation` when the
    /// refinement converged.
    pub method: Method,
    /// With `collocation`: the largest of the solver's final primal
    /// infeasibility, dual infeasibility and complementarity; null with
    /// shooting.
    pub kkt_residual: Option<f64>,
    /// With `collocation`: the refinement's solve (status, iterations, KKT
    /// measures, defects, the re-integration's mismatch, …).
    pub collocation: Option<crate::collocation::Collocation>,
    /// With `collocation`: the shooting plan that warm-started it (the
    /// collocated landing is its history, not a plan).
    pub plan: Plan,
    /// What a reader must know before believing the numbers: results
    /// outside measured human landings are flagged here, never silently.
    pub warnings: Vec<String>,
    pub history: Vec<HistoryOut>,
}

impl LandingOut {
    /// The output of a scored plan.
    pub fn new(
        model: &'static Model,
        surface: &Surface,
        height: f64,
        s: &Scored,
        joints: &[&str],
        feet: f64,
        searched: bool,
    ) -> LandingOut {
        let sim = &s.simulation;
        let mut peak = std::collections::BTreeMap::new();
        let mut util: f64 = 0.0;
        for (j, name) in joints.iter().enumerate() {
            let m = sim
                .samples
                .iter()
                .map(|x| x.moments_nm[j].abs())
                .fold(0.0, f64::max);
            peak.insert((*name).to_string(), m / model.total_mass);
            util = sim
                .samples
                .iter()
                .map(|x| x.utilization[j])
                .fold(util, f64::max);
        }
        LandingOut {
            model: model.name.into(),
            height_m: height,
            surface: surface.name.clone(),
            surface_source: surface.source.clone(),
            strength_source: format!("strength-spec/{}.toml", model.name),
            feasible: s.feasible,
            violation: s.violation,
            peak_vertical_grf_n: sim.peak_vertical_grf_n,
            peak_vertical_grf_bw: s.peak_bw,
            time_to_peak_s: sim.time_to_peak_s,
            peak_joint_moments_nm_per_kg: peak,
            strength_utilization_max: util,
            // Compression-only columns under the contact points: the centre of
            // pressure lies between them whenever the surface pushes.
            cop_within_foot: sim
                .samples
                .iter()
                .all(|x| x.grf_y_n.iter().all(|&f| f >= 0.0)),
            max_mat_compression_m: sim.max_compression_m,
            range_violation_rad: sim.range_violation_rad,
            final_kinetic_j: sim.final_kinetic_j,
            completed: sim.completed,
            start_peaks_bw: Vec::new(),
            starts_agreeing: None,
            strength_needed_factor: None,
            evaluations: 1,
            solve_time_s: 0.0,
            method: Method::Shooting,
            kkt_residual: None,
            collocation: None,
            plan: s.plan.clone(),
            warnings: plausibility(s, surface, feet, height, searched),
            history: history(sim, joints, 1e-3),
        }
    }
}

/// The warning for a feasible landing that compresses the mat to within
/// 1 % of its thickness ([`Surface::thickness`]), if it is one: the
/// model's mat is linear to its bottom, a real foam stiffens steeply as it
/// densifies before it, so the landing leans on the one part of the
/// model that is least like a mat.
pub fn at_full_thickness(compression_m: f64, surface: &Surface, feasible: bool) -> Option<String> {
    let t = surface.thickness()?;
    (feasible && compression_m >= 0.99 * t).then(|| {
        format!(
            "the mat is compressed to its full thickness ({:.0} of {:.0} mm): the landing uses all the mat the model has, elastic to its bottom; a real foam mat stiffens steeply as it densifies before that, so a real landing of this kind would peak higher",
            1e3 * compression_m,
            1e3 * t
        )
    })
}

/// The history of a landing: every sample in the first 20 ms and at the
/// peak, then one per `every` seconds (0: every sample).
fn history(sim: &Simulation, joints: &[&str], every: f64) -> Vec<HistoryOut> {
    let mut history = Vec::new();
    let mut next = 0.0;
    for x in &sim.samples {
        let at_peak = x.t_s == sim.time_to_peak_s;
        if x.t_s + 1e-12 < next && x.t_s > 0.02 && !at_peak {
            continue;
        }
        next = x.t_s + every;
        history.push(HistoryOut {
            t_s: x.t_s,
            grf_y_n: x.grf_y_n.iter().sum(),
            grf_x_n: x.grf_x_n.iter().sum(),
            cop_m: x.cop_m,
            compression_m: x.compression_m,
            moments_nm: named(joints, x.moments_nm.iter().copied()),
            utilization: named(joints, x.utilization.iter().copied()),
            contacts_grf_y_n: named(&sim.contacts, x.grf_y_n.iter().copied()),
        });
    }
    history
}

/// What `simulate`, `predict` and the sweep load: the surface and the
/// strength file's entry of every joint.
pub struct Inputs {
    pub surface: Surface,
    pub joints: Vec<Joint>,
    /// Where the strength came from, and its note (passive, scaled).
    pub strength_source: String,
    pub strength_note: Option<String>,
    /// The joints' generators, contiguous.
    pub strength: Vec<JointStrength>,
}

impl Inputs {
    /// The surface named `surface` and the strength of every joint of `m`.
    pub fn load(m: &'static Model, surface: &str) -> Result<Inputs, LandingError> {
        let surface = crate::surface::find(surface)?;
        let chosen = crate::strength::spec::choose(m)?;
        let joints = chosen.joints;
        Ok(Inputs {
            surface,
            strength: joints.iter().map(|j| j.strength).collect(),
            joints,
            strength_source: chosen.source,
            strength_note: chosen.note,
        })
    }
    /// The predictive landing from `height` with a search budget.
    pub fn problem(
        &self,
        m: &'static Model,
        height: f64,
        evaluations: usize,
        starts: usize,
    ) -> Problem<'_> {
        Problem {
            model: m,
            surface: &self.surface,
            strength: &self.strength,
            joints: &self.joints,
            height,
            evaluations,
            starts,
            rescue_evaluations: evaluations,
            rescue: true,
        }
    }
    /// The output of `s`; `searched`: it is the search's (its caveat and
    /// its reading of infeasibility among the warnings).
    pub(crate) fn out(
        &self,
        m: &'static Model,
        height: f64,
        s: &Scored,
        searched: bool,
    ) -> LandingOut {
        let names: Vec<&str> = self.joints.iter().map(|j| j.name.as_str()).collect();
        let feet = feet(m, &self.joints);
        let mut out = LandingOut::new(m, &self.surface, height, s, &names, feet, searched);
        out.strength_source = self.strength_source.clone();
        if let Some(note) = &self.strength_note {
            out.warnings.push(note.clone());
        }
        out.warnings.extend(beyond_general_strength(
            &out.peak_joint_moments_nm_per_kg,
            &self.joints,
            out.feasible,
        ));
        out
    }
}

/// `touchdown predict`: the optimal landing, saying to `progress` a line
/// per collocation solve and mesh refinement
/// ([`crate::collocation::refine_reporting`]).
#[allow(clippy::too_many_arguments)]
pub fn predict_command(
    m: &'static Model,
    height: f64,
    surface: &str,
    starts: usize,
    evaluations: usize,
    method: Method,
    solver: crate::collocation::Solver,
    progress: &dyn Fn(&str),
) -> Result<LandingOut, LandingError> {
    if m.joint_segments.is_empty() {
        return Err(LandingError::NoJoints(m.name));
    }
    let inputs = Inputs::load(m, surface)?;
    let t0 = std::time::Instant::now();
    let budget = match method {
        Method::Shooting => evaluations,
        Method::Collocation => (evaluations / 3).max(50),
    };
    let problem = inputs.problem(m, height, budget, starts);
    let r = problem.solve()?;
    let mut out = inputs.out(m, height, &r.best, true);
    out.strength_needed_factor = r.strength_needed;
    out.evaluations = r.evaluations;
    out.start_peaks_bw = r.start_peaks_bw;
    out.starts_agreeing = r.starts_spread;
    // A converged collocation's KKT residual is the evidence; else the
    // shooting result's starts are.
    let certified = method == Method::Collocation && {
        let settings = crate::collocation::Settings::for_solver(solver);
        match collocate(&problem, &r.best, None, &settings, true, progress) {
            Ok(done) => {
                out = collocated(&out, &inputs, m, height, done).0;
                out.warnings
                    .extend(continuation_hint(m.name, height, surface));
                true
            }
            Err(failed) => {
                out.warnings.push(failed);
                false
            }
        }
    };
    if !certified && out.feasible {
        out.warnings
            .extend(unconfirmed(starts, &out.start_peaks_bw));
    }
    out.solve_time_s = t0.elapsed().as_secs_f64();
    Ok(out)
}

/// What a single collocated landing of `model` from `height` (m) on `surface` should
/// say of its basin, above the sweep's lowest height: the collocation
/// stays in its start's basin, and the sweep's continuation up the
/// heights found gentler landings than a single `predict`'s own starts
/// (competition mat, 1.28 m: 2.76 against 5.80 BW); the command that runs
/// it up to this height.
pub fn continuation_hint(model: &str, height: f64, surface: &str) -> Option<String> {
    let lowest = crate::sweep::HEIGHTS[0];
    (height > lowest).then(|| {
        let below: Vec<String> = crate::sweep::HEIGHTS
            .iter()
            .filter(|&&h| h < height)
            .map(|h| h.to_string())
            .collect();
        format!(
            "a local optimum from this height's own starts: the collocated sweep, continued up the heights from {lowest} m, found gentler landings than a single predict on some rows (competition mat, 1.28 m: 2.76 against 5.80 BW); for that answer run `touchdown predict --model {model} --sweep --method collocation --surfaces {surface} --heights {},{height}`",
            below.join(",")
        )
    })
}

/// Starts whose polished peaks differ by more than this (relative) do
/// not agree: the evidence of optimality is agreement within 1 %.
pub const AGREEMENT: f64 = 0.01;

/// The spread (max − min)/min of the feasible starts' peaks; `None` with
/// fewer than two.
pub fn spread(peaks: &[f64]) -> Option<f64> {
    (peaks.len() >= 2).then(|| {
        let lo = peaks.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = peaks.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (hi - lo) / lo
    })
}

/// What a feasible shooting result lacks as evidence of its optimum, when
/// it lacks it: fewer than two of the `starts` found a feasible landing,
/// or their peaks `peaks` (BW) spread by more than [`AGREEMENT`].
pub fn unconfirmed(starts: usize, peaks: &[f64]) -> Option<String> {
    const REMEDY: &str = "`--method collocation` reports a KKT residual instead (minutes with ripopt, 16–60 s for the five-rod gymnast with `--solver ipopt` in a build with `--features ipopt`, its mesh refined until its re-integration holds), and it found peaks 17–66 % below the shooting's on six of seven rows (docs/landing.md, \"Single collocations beside the search\")";
    let list = peaks
        .iter()
        .map(|p| format!("{p:.2}"))
        .collect::<Vec<_>>()
        .join(", ");
    match spread(peaks) {
        Some(s) if s > AGREEMENT => Some(format!(
            "no evidence of the optimum: the feasible starts' peaks ({list} BW) differ by {:.1} %, more than the {:.0} % within which they would agree; more starts or evaluations (--starts, --evaluations) may find a lower peak, and {REMEDY}",
            100.0 * s,
            100.0 * AGREEMENT
        )),
        Some(_) => None,
        None => Some(format!(
            "no evidence of the optimum: a single start found a feasible landing ({list} BW; {starts} from --starts, and the rescue starts where none had), so no second start confirms its peak; {REMEDY}"
        )),
    }
}

/// A converged collocation of a searched landing ([`collocate`]).
pub struct Collocated {
    pub collocation: crate::collocation::Collocation,
    /// The plan of its warm start.
    pub plan: Plan,
    /// The warm starts tried before it, each with why it failed.
    pub failures: Vec<String>,
}

impl Collocated {
    /// What its reader must know beyond its peak: the warm starts that
    /// failed before it, and its mesh's warnings ([`mesh_warnings`]).
    pub fn notes(&self) -> Vec<String> {
        let before = (!self.failures.is_empty())
            .then(|| format!("earlier warm starts failed: {}", self.failures.join("; ")));
        before
            .into_iter()
            .chain(mesh_warnings(&self.collocation))
            .collect()
    }
}

/// The direct collocation of a searched landing whose optimum is `best`
/// ([`crate::collocation::refine_reporting`]), from its warm starts in
/// turn until one converges: `below` first where given (the sweep's
/// collocated landing of the height below on the same surface), then a
/// feasible optimum, then the search's
/// nominal landing (on the rigid floor from 0.72 m the sweep's optimum,
/// 7.2 BW, did not converge in 1500 iterations); for an infeasible
/// optimum the nominal landing first after `below` (from the competition mat's
/// infeasible 1.28 m attempt neither solver converged, from its nominal
/// landing Ipopt did) and, if `infeasible_too`, then the optimum. The
/// first that converges, and, where the search landed, below the search's
/// peak, its warm start named; else a warning saying why none did.
pub fn collocate(
    problem: &Problem,
    best: &Scored,
    below: Option<&Simulation>,
    settings: &crate::collocation::Settings,
    infeasible_too: bool,
    progress: &dyn Fn(&str),
) -> Result<Collocated, String> {
    use crate::collocation::WarmStart;
    // Each start: its kind, its trajectory, the plan that names it (the
    // row below's collocated landing has none of this height's: the
    // search's plan stands for it).
    let mut starts: Vec<(WarmStart, &Simulation, &Plan)> = Vec::new();
    starts.extend(below.map(|b| (WarmStart::Below, b, &best.plan)));
    if best.feasible {
        starts.push((WarmStart::Shooting, &best.simulation, &best.plan));
    }
    let nominal = problem.score(problem.nominal(), 1.0, true).ok();
    starts.extend(
        nominal
            .as_ref()
            .map(|s| (WarmStart::Nominal, &s.simulation, &s.plan)),
    );
    if !best.feasible && (infeasible_too || nominal.is_none()) {
        starts.push((WarmStart::Shooting, &best.simulation, &best.plan));
    }
    let mut failures = Vec::new();
    for (kind, simulation, plan) in starts {
        match start(problem, best, kind, simulation, settings, progress) {
            Ok(collocation) => {
                return Ok(Collocated {
                    collocation,
                    plan: plan.clone(),
                    failures,
                })
            }
            Err(why) => failures.push(why),
        }
    }
    Err(format!(
        "the collocation refinement failed ({}): the shooting result stands",
        failures.join("; ")
    ))
}

/// The direct collocation of a searched landing whose optimum is `best`
/// from `above` alone, the landing of a higher fall on the same surface
/// (the sweep's way down: a body that lands a fall can land a shorter
/// one), the touchdown this height's; what [`collocate`] makes of each of
/// its starts, the plan the search's.
pub fn collocate_from_above(
    problem: &Problem,
    best: &Scored,
    above: &Simulation,
    settings: &crate::collocation::Settings,
    progress: &dyn Fn(&str),
) -> Result<Collocated, String> {
    use crate::collocation::WarmStart;
    let collocation = start(problem, best, WarmStart::Above, above, settings, progress)?;
    Ok(Collocated {
        collocation,
        plan: best.plan.clone(),
        failures: Vec::new(),
    })
}

/// One warm start's collocation: the converged landing, its start named,
/// unless, where the search landed, it is above the search's peak (a
/// worse local optimum: on paper-c from 1.28 m the nominal landing
/// converged at 7.17 BW, the search had landed 5.89 BW); else why not.
fn start(
    problem: &Problem,
    best: &Scored,
    kind: crate::collocation::WarmStart,
    simulation: &Simulation,
    settings: &crate::collocation::Settings,
    progress: &dyn Fn(&str),
) -> Result<crate::collocation::Collocation, String> {
    use crate::collocation::{refine_reporting, WarmStart};
    let from = match kind {
        WarmStart::Shooting => "from the shooting optimum",
        WarmStart::Nominal => "from the nominal landing",
        WarmStart::Below => "from the collocated landing of the height below",
        WarmStart::Above => "from the landing of the height above",
    };
    match refine_reporting(problem, simulation, settings, progress) {
        Ok(c) if c.converged && best.feasible && c.max_vertical_grf_bw > best.peak_bw => {
            Err(format!(
                "{from} it converged ({}: {}, {} iterations) at {:.2} BW, above the search's {:.2} BW: a worse local optimum",
                c.solver.name(),
                c.status,
                c.iterations,
                c.max_vertical_grf_bw,
                best.peak_bw
            ))
        }
        Ok(mut c) if c.converged => {
            c.warm_start = kind;
            Ok(c)
        }
        Ok(c) => Err(format!(
            "{from} it did not converge ({}: {}, {} iterations, KKT residual {:.1e})",
            c.solver.name(),
            c.status,
            c.iterations,
            c.kkt_residual
        )),
        Err(e) => Err(format!("{from} it was not run ({e})")),
    }
}

/// The output of a converged collocation in place of the searched
/// landing `searched`: the collocated landing's peak, history, moments
/// and KKT measures ([`LandingOut::new`] of its nodes), the search's
/// starts and evaluations, the warm start's plan, and its warnings; with
/// the landing as a simulation (its nodes as samples).
pub fn collocated(
    searched: &LandingOut,
    inputs: &Inputs,
    m: &'static Model,
    height: f64,
    done: Collocated,
) -> (LandingOut, Simulation) {
    let notes = done.notes();
    let Collocated {
        collocation: c,
        plan,
        ..
    } = done;
    let landing = Scored {
        plan,
        simulation: c.simulation(m, &inputs.strength),
        peak_bw: c.max_vertical_grf_bw,
        violation: 0.0,
        feasible: true,
    };
    let mut out = inputs.out(m, height, &landing, true);
    let simulation = landing.simulation;
    // Every node: the collocated landing is its nodes.
    let names: Vec<&str> = inputs.joints.iter().map(|j| j.name.as_str()).collect();
    out.history = history(&simulation, &names, 0.0);
    out.start_peaks_bw = searched.start_peaks_bw.clone();
    out.starts_agreeing = searched.starts_agreeing;
    out.evaluations = searched.evaluations;
    out.method = Method::Collocation;
    out.kkt_residual = Some(c.kkt_residual);
    use crate::collocation::WarmStart;
    let peak = c.shooting_peak_bw;
    let (warm, plan_is) = match c.warm_start {
        WarmStart::Shooting => (
            format!("the shooting optimum ({peak:.2} BW)"),
            "plan is that warm start",
        ),
        WarmStart::Nominal if searched.feasible => (
            format!("the search's nominal landing ({peak:.2} BW; from the shooting optimum it did not converge)"),
            "plan is that warm start",
        ),
        WarmStart::Nominal => (
            format!("the search's nominal landing ({peak:.2} BW; the shooting optimum was infeasible)"),
            "plan is that warm start",
        ),
        WarmStart::Below => (
            format!("the collocated landing of the height below (a continuation in the drop height; its own peak there {peak:.2} BW)"),
            "plan is this height's search (the warm start has none of this height)",
        ),
        WarmStart::Above => (
            format!("the landing of the height above (a continuation down in the drop height; its own peak there {peak:.2} BW)"),
            "plan is this height's search (the warm start has none of this height)",
        ),
    };
    let mesh = if c.mesh_refinements > 0 {
        format!(
            ", its mesh refined {} times where the re-integration found force between the nodes ({} → {} intervals)",
            c.mesh_refinements, c.graded_intervals, c.intervals
        )
    } else {
        String::new()
    };
    // The plausibility checks of the collocated landing, not the search's
    // caveat.
    let plausible: Vec<String> = out
        .warnings
        .drain(..)
        .filter(|w| w != SEARCH_CAVEAT)
        .collect();
    out.warnings = vec![format!(
        "the optimum is a local optimum of the direct collocation ({} {}, KKT residual {:.1e}{mesh}) on the smoothed contact (surface::column_smooth{}), started from {warm}; re-integrated interval by interval from the nodes its peak differs by {:+.1} %, open loop from touchdown by {:+.1} %; {plan_is}",
        c.solver.name(),
        c.status,
        c.kkt_residual,
        if c.bed_resistance_n.is_some() {
            "; the plastic bed as the regularised slider of surface::column_bed_smooth"
        } else {
            ""
        },
        100.0 * c.interval_mismatch,
        100.0 * c.reintegration_mismatch
    )];
    out.warnings.extend(notes);
    out.warnings.extend(plausible);
    out.collocation = Some(c);
    (out, simulation)
}

/// What a converged collocation's reader must know about its mesh: a
/// refinement that failed, a re-integration beyond
/// [`crate::collocation::REINTEGRATION_TOLERANCE`].
pub fn mesh_warnings(c: &crate::collocation::Collocation) -> Vec<String> {
    use crate::collocation::REINTEGRATION_TOLERANCE;
    let mut out = Vec::new();
    if let Some(why) = &c.refinement_failed {
        out.push(format!(
            "a refinement of the mesh failed ({why}): the landing is the one on the last mesh that converged ({} intervals)",
            c.intervals
        ));
    }
    if c.interval_mismatch.abs() > REINTEGRATION_TOLERANCE {
        out.push(format!(
            "the collocated landing, re-integrated from every node over its interval under its own activations, peaks {:+.1} % off the collocated peak (more than {:.0} %), in the interval {:.4}–{:.4} s: the mesh does not resolve the force there; do not read the collocated peak to better than that{}",
            100.0 * c.interval_mismatch,
            100.0 * REINTEGRATION_TOLERANCE,
            c.restarted_peak_interval_s[0],
            c.restarted_peak_interval_s[1],
            if c.solver == crate::collocation::Solver::Ripopt {
                " (`--solver ipopt` refines the mesh there)"
            } else {
                ""
            }
        ));
    } else if c.reintegration_mismatch.abs() > REINTEGRATION_TOLERANCE {
        out.push(format!(
            "the collocated landing replayed open loop from touchdown peaks {:+.1} % off the collocated peak (more than {:.0} %), interval by interval {:+.1} %: the mesh resolves the dynamics, the open-loop replay drifts (a balancing body is unstable without feedback)",
            100.0 * c.reintegration_mismatch,
            100.0 * REINTEGRATION_TOLERANCE,
            100.0 * c.interval_mismatch
        ));
    }
    out
}

/// The note of a `simulate` without `--plan`.
pub const NOMINAL_NOTE: &str = "no --plan: simulated the nominal plan (upright touchdown, the joints yielding under moderate stiffness), one evaluation and no search; `touchdown predict` finds the optimal landing and prints its plan under \"plan\"";

/// The note of a `simulate` of a model without joints.
const RIGID_NOTE: &str = "the model has no joints: it falls as one rigid body, as the paper's rod of Table 1, so its peak is the surface's reaction to a rigid impact, not a landing a body with joints would make";

/// The note of a `simulate --plan FILE`.
const GIVEN_PLAN_NOTE: &str = "simulated the plan given (one evaluation, no search)";

/// `touchdown simulate`: one landing with a given plan, or the nominal
/// plan ([`Problem::nominal`]) without one; no search runs, so the search's
/// caveat gives way to a note of which plan was simulated.
pub fn simulate_command(
    m: &'static Model,
    height: f64,
    surface: &str,
    plan: Option<&std::path::Path>,
) -> Result<LandingOut, LandingError> {
    let inputs = Inputs::load(m, surface)?;
    let simulated = |plan: Plan, note: &str| -> Result<LandingOut, LandingError> {
        let t0 = std::time::Instant::now();
        let s = inputs.problem(m, height, 1, 1).score(plan, 1.0, true)?;
        let mut out = inputs.out(m, height, &s, false);
        out.solve_time_s = t0.elapsed().as_secs_f64();
        out.warnings.insert(0, note.to_string());
        Ok(out)
    };
    let Some(path) = plan else {
        let nominal = inputs.problem(m, height, 1, 1).nominal();
        let note = if m.joint_segments.is_empty() {
            RIGID_NOTE
        } else {
            NOMINAL_NOTE
        };
        return simulated(nominal, note);
    };
    let file = path.display().to_string();
    let plan_err = |message: String| LandingError::Plan {
        file: file.clone(),
        message,
    };
    let text = crate::input::read_capped(path, PLAN_CAP)
        .map_err(|e| plan_err(e.describe("a plan file", PLAN_CAP)))?;
    let plan: Plan = serde_json::from_str(&text).map_err(|e| plan_err(e.to_string()))?;
    simulated(plan, GIVEN_PLAN_NOTE).map_err(|e| match e {
        // The plan's own faults are the plan file's.
        LandingError::Simulate(
            e @ (SimulateError::PlanShape { .. }
            | SimulateError::PlanNodes { .. }
            | SimulateError::PlanValue { .. }),
        ) => plan_err(e.to_string()),
        e => e,
    })
}

/// The first warning of a searched landing.
const SEARCH_CAVEAT: &str = "the optimum comes from a stochastic search (CMA-ES) over a plan family: independent starts may disagree (starts_agreeing); the surface's model and its assumptions are in surface_source (docs/landing.md)";

/// A landing's warnings: for a searched one the search's caveat; its
/// infeasibility; and what a reader must know beside its numbers: a peak
/// outside measured landings (gymnasts' drop landings from 0.32–1.28 m
/// peak at 3.9–11 body weights, McNitt-Gray 1993), beyond a heel's
/// tolerance, or the mat at its full thickness.
fn plausibility(
    s: &Scored,
    surface: &Surface,
    feet: f64,
    height: f64,
    searched: bool,
) -> Vec<String> {
    let (sim, feasible) = (&s.simulation, s.feasible);
    let mut w = Vec::new();
    if searched {
        w.push(SEARCH_CAVEAT.to_string());
    }
    if !feasible {
        w.push(if searched {
            "not feasible: the numbers describe the best attempt found, which leaves the joints' range, does not come to rest or falls; they are not a landing within strength (strength_needed_factor says how much more would do)".to_string()
        } else {
            "not feasible: this landing leaves the joints' range, does not come to rest or falls; its numbers are not a landing within strength".to_string()
        });
    }
    w.extend(beyond_measured(s.peak_bw, height, feasible));
    w.extend(beyond_heel_tolerance(
        sim.peak_vertical_grf_n,
        feet,
        feasible,
    ));
    w.extend(at_full_thickness(sim.max_compression_m, surface, feasible));
    w
}

/// Adult males' isometric knee extension strength at mid-range, the 95 %
/// confidence interval (N·m/kg per leg; Šarabon et al. 2021,
/// strength-and-mats.md §1).
pub const KNEE_EXTENSION_ADULTS_NM_PER_KG: (f64, f64) = (2.92, 3.45);

/// A warning when a feasible landing's knee moment, per leg, exceeds
/// [`KNEE_EXTENSION_ADULTS_NM_PER_KG`]: within the strength file's elite
/// gymnast, but beyond what adult men produce, so not a landing a general
/// athlete could copy.
pub fn beyond_general_strength(
    peaks: &std::collections::BTreeMap<String, f64>,
    joints: &[Joint],
    feasible: bool,
) -> Option<String> {
    let knee = joints.iter().find(|j| j.name == "knee")?;
    let per_leg = peaks.get("knee")? / knee.sides;
    let (lo, hi) = KNEE_EXTENSION_ADULTS_NM_PER_KG;
    (feasible && per_leg > hi).then(|| {
        format!(
            "the knee's peak moment, {per_leg:.1} N·m/kg per leg, exceeds adult men's isometric knee extension strength ({lo}–{hi} N·m/kg per leg at mid-range, Šarabon et al. 2021): it is within the strength file's elite gymnast (RBDL GymnastWholeBody, eccentric), whom this landing uses to the limit, not a landing a general athlete could make; measured 0.44 m drop landings show 1.9–2.2 N·m/kg"
        )
    })
}

/// The force (N) at which one heel broke under a high-rate axial load:
/// 5406 ± 780 N, the mean over six 50th-percentile male cadaver legs
/// loaded at 4.7 m/s through the calcaneus with its pad removed (Virginia
/// Tech, "Sex-based differences in calcaneal injury tolerances under
/// high-rate loading", <https://vtechworks.lib.vt.edu/items/11b03a52-314b-43b0-ab50-98920a631b2b>).
pub const HEEL_FRACTURE_N: (f64, f64) = (5406.0, 780.0);

/// How many feet carry the surface contacts: the sides the strength file
/// gives the joint of the segment that carries them (1 without one).
pub fn feet(m: &'static Model, joints: &[Joint]) -> f64 {
    let seg = crate::simulate::surface_points(m)
        .next()
        .map(|c| m.contact_segments[c]);
    m.joint_segments
        .iter()
        .position(|&s| Some(s) == seg)
        .and_then(|j| joints.get(j))
        .map_or(1.0, |j| j.sides)
}

/// The warning for a feasible landing that puts more on each foot than a
/// heel bears before it breaks ([`HEEL_FRACTURE_N`]), if it is one.
pub fn beyond_heel_tolerance(peak_n: f64, feet: f64, feasible: bool) -> Option<String> {
    let (mean, sd) = HEEL_FRACTURE_N;
    let per_foot = peak_n / feet.max(1.0);
    (feasible && per_foot > mean).then(|| {
        format!(
            "the peak puts {:.1} kN on each foot, above the {:.1} ± {:.1} kN at which 50th-percentile male heels broke under a high-rate axial load (Virginia Tech cadaver tests): within strength, but a landing that would likely fracture the calcaneus",
            per_foot / 1e3,
            mean / 1e3,
            sd / 1e3
        )
    })
}

/// The warning for a feasible peak above every measured gymnasts' drop
/// landing (3.9–11 BW from 0.32–1.28 m, McNitt-Gray 1993), if it is one.
pub fn beyond_measured(peak_bw: f64, height: f64, feasible: bool) -> Option<String> {
    if !feasible || peak_bw <= 11.0 {
        return None;
    }
    Some(if height <= 1.5 {
        format!(
            "the peak of {peak_bw:.1} BW lies above the 3.9–11 BW measured in gymnasts' drop landings from 0.32–1.28 m (McNitt-Gray 1993): treat it as a limit of this model, not as a human landing"
        )
    } else {
        format!(
            "the peak of {peak_bw:.1} BW, from {height} m, lies above any drop landing measured in gymnasts (3.9–11 BW from 0.32–1.28 m, McNitt-Gray 1993): at such touchdown speeds the rigid segments and the Hunt–Crossley foot contact overstate the impact; treat it as a limit of this model"
        )
    })
}
