//! The `touchdown` command line: `paper`, `mat`, `optimize`, `inverse`,
//! `models`; every command takes `--json`. Bad input exits with code 2
//! and a message naming the argument and its admissible range.

use crate::analysis::{self, body_from_model};
use crate::finite::{first_non_finite, NonFinite};
use crate::mat::{touchdown, Fall, Mat};
use crate::models::{self, Model};
use crate::optimize::MIN_SQUAT;
use crate::out_dir::{self, OutError};
use crate::paper;
use crate::report::{self, Render};
use clap::{Parser, Subcommand};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Mechanics of a gymnast's touchdown (Kalachnikov, Nyashin, Saratchev,
/// "Dynamics of a gymnast's touchdown on elasto-plastic mats").
///
/// Exit codes: 0 success, 1 a failure to write, 2 bad input (the message
/// names the argument and its admissible range).
#[derive(Parser, Debug)]
#[command(name = "touchdown", version, about, long_about)]
pub struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Reproduce the paper: every table beside our values, the discrepancy
    /// table, and a report folder (Markdown + SVG plots).
    Paper(PaperArgs),
    /// Touchdown of the straightened gymnast on a mat (eqs 1, 3–5).
    Mat(MatArgs),
    /// The optimal touchdown on a rigid floor in both formulations.
    Optimize(OptimizeArgs),
    /// Ground reaction and joint moments from a state (q, q̇, q̈) in JSON.
    Inverse(InverseArgs),
    /// Forward dynamics: q̈ from a state (q, q̇) and the joint moments and
    /// contact loads, in JSON.
    Forward(ForwardArgs),
    /// Kinetic and potential energy, momenta and the centre of mass of a state (q, q̇) in JSON.
    Energy(EnergyArgs),
    /// The models the build generated from model-spec/.
    Models(ModelsArgs),
    /// Inverse dynamics of a recorded motion (OpenSim's Inverse Dynamics
    /// tool): joint moments and base residuals per frame, in OpenSim's .sto
    /// layout.
    Id(IdArgs),
    /// Write a model as OpenSim .osim, MuJoCo MJCF or URDF.
    Export(ExportArgs),
    /// Read a planar OpenSim model (.osim) into a spec (TOML for model-spec/).
    Import(ImportArgs),
    /// Simulate a landing: the body falls from a height onto a surface, its joint moments from
    /// torque generators within human strength driven by an activation plan.
    Simulate(SimulateArgs),
    /// The optimal landing: the activation plan that minimises the peak vertical ground reaction
    /// on a surface, within human strength (CMA-ES over the touchdown posture and rates, target
    /// angles, gains and their time course); with --sweep, over every height and surface.
    Predict(PredictArgs),
}

/// `touchdown paper`'s report folder when `--out` is not given.
pub const DEFAULT_REPORT: &str = "target/touchdown-report";
/// Its parent, created where it is missing.
const DEFAULT_REPORT_PARENT: &str = "target";

/// The arguments of `touchdown paper`.
#[derive(clap::Args, Debug)]
struct PaperArgs {
    /// Report folder: a new directory (its parent must exist) or a previous report, replaced
    /// atomically (docs/limits.md); default target/touchdown-report, whose parent target/ is
    /// created where it is missing.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Model whose M_i and geometry stand beside the paper's.
    #[arg(long, default_value = "gymnast")]
    model: String,
    /// A spec file (TOML, docs/spec-format.md) derived when the command runs, instead of a
    /// generated --model: the same derivation and equations, no Rust build.
    #[arg(long, conflicts_with = "model", value_name = "FILE")]
    spec: Option<PathBuf>,
    /// Print the whole report as JSON on stdout instead of the tables (the keys of report.json:
    /// table1, leg_fit, max_squat_m, mass_coefficients, optimum, moments_knm,
    /// moments_physical_knm, discrepancies; see docs/commands.md); the report folder is written as well.
    ///
    /// Errors, under --json, go to stderr as {"error": message, "exit_code": N}.
    #[arg(long)]
    json: bool,
}

/// The arguments of `touchdown mat`.
#[derive(clap::Args, Debug)]
struct MatArgs {
    /// Falling height h (m), in (0, 100] (air resistance is neglected, eq. 1).
    #[arg(long, value_parser = height, allow_hyphen_values = true)]
    height: f64,
    /// Weight (kN), in [0.01, 100]; default the paper's gymnast, 0.78 kN (Table 1).
    #[arg(long, value_parser = weight, allow_hyphen_values = true, default_value_t = paper::WEIGHT_KN)]
    weight_kn: f64,
    /// Elastic stiffness C [kN/m], in [0.001, 1e6] (omit for a plastic surface).
    #[arg(long, value_parser = stiffness, allow_hyphen_values = true)]
    stiffness_kn_per_m: Option<f64>,
    /// Elastic limit ℓ (m), in [1e-6, 10] (omit for unlimited pliability).
    #[arg(long, value_parser = length, allow_hyphen_values = true)]
    elastic_limit: Option<f64>,
    /// Plastic deformation Δ (m), in [1e-6, 10].
    #[arg(long, value_parser = length, allow_hyphen_values = true)]
    plastic: Option<f64>,
    /// Gravitational acceleration g [m/s²], in [0.1, 100].
    #[arg(long, value_parser = gravity, allow_hyphen_values = true, default_value_t = paper::GRAVITY)]
    gravity: f64,
    /// Print JSON on stdout: height_m, weight_kn, mass_kg, touchdown_speed_m_per_s, elastic {…},
    /// plastic {…}, reaction_kn, compression_m, duration_s, and history [{t_s, compression_m,
    /// reaction_kn}] at 51 instants.
    ///
    /// Errors, under --json, go to stderr as {"error": message, "exit_code": N}.
    #[arg(long)]
    json: bool,
}

/// The arguments of `touchdown optimize`.
#[derive(clap::Args, Debug)]
struct OptimizeArgs {
    /// A generated model (see `touchdown models`) or `paper` (the printed M_i with the fitted L_S).
    #[arg(long, required_unless_present = "spec")]
    model: Option<String>,
    /// A spec file (TOML, docs/spec-format.md) derived when the command runs, instead of a
    /// generated --model: the same derivation and equations, no Rust build.
    #[arg(long, conflicts_with = "model", value_name = "FILE")]
    spec: Option<PathBuf>,
    /// Falling height h (m), in (0, 100] (air resistance is neglected, eq. 1).
    #[arg(long, value_parser = height, allow_hyphen_values = true)]
    height: f64,
    /// Deepest squat Ȳ2 (m) (default: what the spec's leg limits allow).
    #[arg(long, value_parser = length, allow_hyphen_values = true)]
    max_squat: Option<f64>,
    /// Print JSON on stdout: model, height_m, touchdown_speed_m_per_s, max_squat_m, paper and
    /// physical {reaction_kn, squat_depth_m, c1, c2, peak_time_s, …}, lower_bound_kn, and moments
    /// at the physical optimum (null for --model paper).
    ///
    /// Errors, under --json, go to stderr as {"error": message, "exit_code": N}.
    #[arg(long)]
    json: bool,
}

/// The arguments of `touchdown inverse`.
#[derive(clap::Args, Debug)]
struct InverseArgs {
    /// A generated model with a reaction contact (see `touchdown models`).
    #[arg(long, required_unless_present = "spec")]
    model: Option<String>,
    /// A spec file (TOML, docs/spec-format.md) derived when the command runs, instead of a
    /// generated --model: the same derivation and equations, no Rust build.
    #[arg(long, conflicts_with = "model", value_name = "FILE")]
    spec: Option<PathBuf>,
    /// JSON file {"q": {coordinate: value}, "qd": {…}, "qdd": {…}} in rad, m, s.
    #[arg(long)]
    state: PathBuf,
    /// Print JSON on stdout: {"model", "unknowns": [{"name", "value", "unit"}]} in the order of
    /// `touchdown models` (R_x, R_y, M_g, then the joint moments).
    ///
    /// Errors, under --json, go to stderr as {"error": message, "exit_code": N}.
    #[arg(long)]
    json: bool,
}

/// The arguments of `touchdown forward`.
#[derive(clap::Args, Debug)]
struct ForwardArgs {
    /// A generated model (see `touchdown models`).
    #[arg(long, required_unless_present = "spec")]
    model: Option<String>,
    /// A spec file (TOML, docs/spec-format.md) derived when the command runs, instead of a
    /// generated --model: the same derivation and equations, no Rust build.
    #[arg(long, conflicts_with = "model", value_name = "FILE")]
    spec: Option<PathBuf>,
    /// JSON file {"q": {coordinate: value}, "qd": {…}, "unknowns": {name: value}} in rad, m, s, N, N·m;
    /// "unknowns" names joint moments and contact loads (those `inverse` returns, and the load
    /// contacts' NAME_fx, NAME_fy, NAME_m); a name left out carries no load.
    #[arg(long)]
    state: PathBuf,
    /// Print JSON on stdout: {"model", "qdd": [{"name", "value", "unit"}]} in the coordinate order
    /// of `touchdown models`.
    ///
    /// Errors, under --json, go to stderr as {"error": message, "exit_code": N}.
    #[arg(long)]
    json: bool,
}

/// The arguments of `touchdown energy`.
#[derive(clap::Args, Debug)]
struct EnergyArgs {
    /// A generated model (see `touchdown models`).
    #[arg(long, required_unless_present = "spec")]
    model: Option<String>,
    /// A spec file (TOML, docs/spec-format.md) derived when the command runs, instead of a
    /// generated --model: the same derivation and equations, no Rust build.
    #[arg(long, conflicts_with = "model", value_name = "FILE")]
    spec: Option<PathBuf>,
    /// JSON file {"q": {coordinate: value}, "qd": {…}} in rad, m, s.
    #[arg(long)]
    state: PathBuf,
    /// Print JSON on stdout: model, kinetic_j, potential_j, total_j, centre_of_mass_m [x, y],
    /// linear_momentum_kg_m_per_s [x, y], angular_momentum_origin_kg_m2_per_s,
    /// angular_momentum_com_kg_m2_per_s.
    ///
    /// Errors, under --json, go to stderr as {"error": message, "exit_code": N}.
    #[arg(long)]
    json: bool,
}

/// The arguments of `touchdown models`.
#[derive(clap::Args, Debug)]
struct ModelsArgs {
    /// A spec file (TOML) derived now: list it alone (and let --template name it).
    #[arg(long, value_name = "FILE")]
    spec: Option<PathBuf>,
    /// Print a state file of model NAME that `inverse`, `forward` and `energy` all accept: every
    /// coordinate under q, qd, qdd (rad, m and their rates), every joint moment and load under
    /// unknowns (N, N·m), all zero; each command uses what it needs and notes what it ignores.
    #[arg(long, value_name = "NAME")]
    template: Option<String>,
    /// Print JSON on stdout: [{"name", "spec", "coordinates", "coordinate_units",
    /// "coordinate_meanings", "unknowns", "joint_moments", "loads", "total_mass_kg", "operations"}];
    /// with --template, the state file.
    ///
    /// Errors, under --json, go to stderr as {"error": message, "exit_code": N}.
    #[arg(long)]
    json: bool,
}

/// The arguments of `touchdown export`.
#[derive(clap::Args, Debug)]
struct ExportArgs {
    /// A generated model (see `touchdown models`).
    #[arg(long, required_unless_present = "spec")]
    model: Option<String>,
    /// A spec file (TOML, docs/spec-format.md) derived when the command runs, instead of a
    /// generated --model: the same derivation and equations, no Rust build.
    #[arg(long, conflicts_with = "model", value_name = "FILE")]
    spec: Option<PathBuf>,
    /// The file format: osim (OpenSim 4), mjcf (MuJoCo), urdf.
    #[arg(long, value_enum)]
    format: crate::interchange::Format,
    /// A new file, or one a previous `touchdown export` wrote (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print JSON on stdout: {"model", "format", "out", "text"} (`out`: the file written, or null).
    ///
    /// Errors, under --json, go to stderr as {"error": message, "exit_code": N}.
    #[arg(long)]
    json: bool,
}

/// The arguments of `touchdown import`.
#[derive(clap::Args, Debug)]
struct ImportArgs {
    /// The .osim file.
    file: PathBuf,
    /// A new file, or one a previous `touchdown import` wrote (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print JSON on stdout: {"file", "out", "spec"} (`spec`: the TOML text; `out`: the file written, or null).
    ///
    /// Errors, under --json, go to stderr as {"error": message, "exit_code": N}.
    #[arg(long)]
    json: bool,
}

/// The arguments of `touchdown simulate`.
#[derive(clap::Args, Debug)]
struct SimulateArgs {
    /// A generated model with strength data (strength-spec/MODEL.toml).
    #[arg(long, required_unless_present = "spec")]
    model: Option<String>,
    /// A spec file (TOML, docs/spec-format.md) derived when the command runs, instead of a
    /// generated --model: the same derivation and equations, no Rust build.
    #[arg(long, conflicts_with = "model", value_name = "FILE")]
    spec: Option<PathBuf>,
    /// Drop height h (m), in [0.05, 10] (air resistance neglected, eq. 1).
    #[arg(long, value_parser = drop_height, allow_hyphen_values = true)]
    height: f64,
    /// A surface of surface-spec/surfaces.toml (rigid, paper-a, paper-b, paper-c, competition).
    #[arg(long)]
    surface: String,
    /// A plan (JSON: {"posture", "rates", "nodes", "activation", "target", "gains", "gain_scale",
    /// "balance"}, as `predict --json` prints under "plan"; all but posture, nodes and activation
    /// may be omitted, and an unknown key is an error); default: the nominal plan (upright
    /// touchdown, moderate stiffness), one evaluation and no search.
    #[arg(long)]
    plan: Option<PathBuf>,
    /// The joints' torque generators: a strength file (the form of strength-spec/gymnast.toml),
    /// or `scaled` (the elite gymnast's, every peak moment scaled by body mass); default the
    /// model's strength-spec/MODEL.toml, and without one passive joints (zero moments, a note).
    #[arg(long, value_name = "FILE|scaled")]
    strength: Option<PathBuf>,
    /// Print JSON on stdout: the keys of `predict --json` that apply (see docs/commands.md).
    ///
    /// Errors, under --json, go to stderr as {"error": message, "exit_code": N}.
    #[arg(long)]
    json: bool,
}

/// The arguments of `touchdown predict`.
#[derive(clap::Args, Debug)]
struct PredictArgs {
    /// A generated model with strength data (strength-spec/MODEL.toml).
    #[arg(long, required_unless_present = "spec")]
    model: Option<String>,
    /// A spec file (TOML, docs/spec-format.md) derived when the command runs, instead of a
    /// generated --model: the same derivation and equations, no Rust build.
    #[arg(long, conflicts_with = "model", value_name = "FILE")]
    spec: Option<PathBuf>,
    /// Drop height h (m), in [0.05, 10] (air resistance neglected, eq. 1); not with --sweep.
    #[arg(long, value_parser = drop_height, allow_hyphen_values = true, required_unless_present = "sweep", conflicts_with = "sweep")]
    height: Option<f64>,
    /// A surface of surface-spec/surfaces.toml (rigid, paper-a, paper-b, paper-c, competition);
    /// not with --sweep.
    #[arg(long, required_unless_present = "sweep", conflicts_with = "sweep")]
    surface: Option<String>,
    /// Sweep h = 0.32, 0.72, 1.28, 2, 3, 4, 5 m on every surface (warm-started from the
    /// height below): the table, the highest height within strength per surface, the
    /// measured landings beside them.
    #[arg(long)]
    sweep: bool,
    /// With --sweep: the heights (m), comma-separated, each in [0.05, 10], ascending
    /// (default 0.32,0.72,1.28,2,3,4,5).
    #[arg(long, requires = "sweep", value_delimiter = ',', value_parser = drop_height, allow_hyphen_values = true)]
    heights: Option<Vec<f64>>,
    /// With --sweep: the surfaces, comma-separated (default every surface of
    /// surface-spec/surfaces.toml: rigid,paper-a,paper-b,paper-c,competition).
    #[arg(long, requires = "sweep", value_delimiter = ',')]
    surfaces: Option<Vec<String>>,
    /// With --sweep: a report folder for sweep.md, sweep.json and the plots: a new directory
    /// (its parent must exist) or a previous sweep report, replaced atomically.
    #[arg(long, requires = "sweep")]
    out: Option<PathBuf>,
    /// What to minimise: the peak vertical ground reaction.
    #[arg(long, value_enum, default_value = "peak-grf")]
    objective: Objective,
    /// Independent CMA-ES starts, in [1, 8] (default 2; 1 with --sweep).
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=8))]
    starts: Option<u8>,
    /// Function evaluations per start, in [50, 20000] (with --sweep: at the lowest height;
    /// half as many above it).
    #[arg(long, default_value_t = 3000, value_parser = clap::value_parser!(u32).range(50..=20000))]
    evaluations: u32,
    /// shooting: CMA-ES over the plan; collocation: shooting with a third of the evaluations,
    /// then a direct-collocation refinement (ripopt, or Ipopt with --solver ipopt) that
    /// reports a KKT residual (a plastic bed as a regularised slider; from the nominal landing
    /// first when the shooting found no feasible one), falling back to the shooting result
    /// with a warning when it fails. With --sweep: after the sweep's own searches (their
    /// full budget), every row refined so, one after another, first from the collocated row
    /// below (a continuation in height), then from the row's search and then its nominal
    /// landing (where the search found nothing feasible: from the nominal landing), the
    /// search's row standing where all fail; then down again, a row infeasible or harder
    /// than a feasible row above it collocated from the gentlest such landing, standing
    /// where it converges lower.
    #[arg(long, value_enum, default_value = "shooting")]
    method: crate::predict::Method,
    /// The interior-point solver of --method collocation (default: ipopt in a build with
    /// `--features ipopt`, else ripopt); ipopt also refines the mesh where the
    /// re-integration finds force between its nodes.
    #[arg(long, value_enum)]
    solver: Option<crate::collocation::Solver>,
    /// The joints' torque generators: a strength file (the form of strength-spec/gymnast.toml),
    /// or `scaled` (the elite gymnast's, every peak moment scaled by body mass); default the
    /// model's strength-spec/MODEL.toml, and without one passive joints (zero moments, a note).
    #[arg(long, value_name = "FILE|scaled")]
    strength: Option<PathBuf>,
    /// Report the search's and the interior point's progress on stderr (evaluations, best
    /// peak, time left; iterations with objective, infeasibility and μ), at most a line a
    /// second; on by default when stderr is a terminal, never with --json.
    #[arg(long)]
    progress: bool,
    /// Print JSON on stdout: model, height_m, surface, feasible, peak_vertical_grf_n, peak_vertical_grf_bw,
    /// time_to_peak_s, peak_joint_moments_nm_per_kg, strength_utilization_max, cop_within_foot,
    /// max_mat_compression_m, starts_agreeing, solve_time_s, method, kkt_residual (null with
    /// shooting), collocation {status, iterations, ...} (null with shooting), plan, history [...]
    /// (see docs/commands.md);
    /// with --sweep: model, heights_m, surfaces, rows [...], highest_feasible_height_m,
    /// measured, differences, warnings, solve_time_s.
    ///
    /// Errors, under --json, go to stderr as {"error": message, "exit_code": N}.
    #[arg(long)]
    json: bool,
}

/// What `predict` minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Objective {
    /// The peak vertical ground reaction.
    PeakGrf,
}

fn drop_height(s: &str) -> Result<f64, RangeError> {
    in_range(
        s,
        crate::predict::HEIGHT_RANGE.0,
        crate::predict::HEIGHT_RANGE.1,
        false,
        "m",
    )
}

/// The arguments of `touchdown id`.
#[derive(clap::Args, Debug)]
pub struct IdArgs {
    /// A generated model (see `touchdown models`).
    #[arg(long, required_unless_present = "spec")]
    model: Option<String>,
    /// A spec file (TOML, docs/spec-format.md) derived when the command runs, instead of a
    /// generated --model: the same derivation and equations, no Rust build.
    #[arg(long, conflicts_with = "model", value_name = "FILE")]
    spec: Option<PathBuf>,
    /// The motion: OpenSim .mot/.sto (header with inDegrees, endheader, a time column) or .csv.
    #[arg(long)]
    motion: PathBuf,
    /// Measured loads in OpenSim's external-loads layout (.mot/.sto/.csv, SI: N, m, N·m, ground frame).
    #[arg(long)]
    loads: Option<PathBuf>,
    /// OpenSim's ExternalLoads setup (.xml): its datafile (beside the setup or below it) and its ExternalForces (applied_to_body, identifiers; expressed in the ground), instead of --loads.
    #[arg(long, conflicts_with = "loads")]
    external_loads: Option<PathBuf>,
    /// Let the ExternalLoads setup's `<datafile>` name any file (an absolute path, `..`), not only one beside the setup or below it.
    #[arg(long, requires = "external_loads")]
    datafile_anywhere: bool,
    /// SEG=PREFIX: the load PREFIX_force_v{x,y}, PREFIX_force_p{x,y}, PREFIX_torque_z acts on segment SEG (repeatable).
    #[arg(long, value_parser = apply_arg)]
    apply: Vec<crate::id::Apply>,
    /// Low-pass cut-off (Hz) of the coordinates before differentiation, in (0, 10^6] and below the Nyquist frequency: a fourth-order zero-lag Butterworth; -1: none (OpenSim's default).
    #[arg(long, value_parser = lowpass_arg, allow_hyphen_values = true, default_value = "-1")]
    lowpass: f64,
    /// `gcv`: q̇, q̈ from the quintic smoothing spline with the smoothing chosen by generalized cross-validation per coordinate (GCVSPL's mode), instead of the interpolating spline.
    #[arg(long, value_parser = ["gcv"])]
    smooth: Option<String>,
    /// The joint convention of the output.
    #[arg(long, value_enum, default_value = "opensim")]
    convention: crate::id::Convention,
    /// Divide every moment and force by the total mass (N·m/kg, N/kg).
    #[arg(long)]
    per_kg: bool,
    /// A new .sto file, or one a previous `touchdown id` wrote (default: the table on standard output).
    #[arg(long)]
    out: Option<PathBuf>,
    /// SVG plots of the moments and residuals over time, into a new report directory (or a previous one).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print JSON on stdout: {model, frames, sampling_hz, lowpass_hz, derivatives, convention, per_kg, time_s,
    /// columns [{name, residual, unit, values}]}.
    ///
    /// Errors, under --json, go to stderr as {"error": message, "exit_code": N}.
    #[arg(long)]
    json: bool,
}

/// The upper end of `--lowpass` (Hz).
pub const LOWPASS_MAX_HZ: f64 = 1e6;

/// `--lowpass`: -1 (none, as in OpenSim's setups) or a cut-off in (0, 10^6] Hz.
fn lowpass_arg(s: &str) -> Result<f64, RangeError> {
    if s.trim().parse::<f64>() == Ok(-1.0) {
        return Ok(-1.0);
    }
    in_range(s, 0.0, LOWPASS_MAX_HZ, true, "Hz (or -1: none)")
}

/// The most heights `predict --sweep --heights` takes (a row costs 2–60 s).
pub const MAX_HEIGHTS: usize = 32;

/// The most measured loads of `id` (`--apply` and an ExternalLoads
/// setup's enabled ExternalForces together); a force plate gives one.
pub const MAX_LOADS: usize = 64;

fn apply_arg(s: &str) -> Result<crate::id::Apply, String> {
    match s.split_once('=') {
        Some((seg, prefix)) if !seg.is_empty() && !prefix.is_empty() => {
            Ok(crate::id::Apply::prefix(seg, prefix))
        }
        _ => Err(format!("`{s}`: expected SEG=PREFIX, e.g. foot=ground")),
    }
}

/// A command-line number outside its admissible range (clap shows it with
/// the argument's name).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RangeError {
    #[error("{value} is outside the admissible range {range}")]
    Outside { value: f64, range: String },
    #[error("\"{text}\" is not a number; admissible range {range}")]
    NotANumber { text: String, range: String },
}

/// A finite number in [lo, hi] (or (lo, hi] when `open`), for clap.
fn in_range(s: &str, lo: f64, hi: f64, open: bool, unit: &str) -> Result<f64, RangeError> {
    let range = format!("{}{lo}, {hi}] {unit}", if open { "(" } else { "[" });
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && (x > lo || !open && x == lo) && x <= hi => Ok(x),
        Ok(value) => Err(RangeError::Outside { value, range }),
        Err(_) => Err(RangeError::NotANumber {
            text: s.into(),
            range,
        }),
    }
}
fn height(s: &str) -> Result<f64, RangeError> {
    in_range(s, 0.0, 100.0, true, "m")
}
fn weight(s: &str) -> Result<f64, RangeError> {
    in_range(s, 0.01, 100.0, false, "kN")
}
fn stiffness(s: &str) -> Result<f64, RangeError> {
    in_range(s, 0.001, 1e6, false, "kN/m")
}
fn length(s: &str) -> Result<f64, RangeError> {
    in_range(s, 1e-6, 10.0, false, "m")
}
fn gravity(s: &str) -> Result<f64, RangeError> {
    in_range(s, 0.1, 100.0, false, "m/s^2")
}

/// A command that cannot run, with the reason for the user.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("--model {name}: unknown model; known: {known} (a spec file of your own: --spec FILE.toml, derived when the command runs)")]
    UnknownModel { name: String, known: String },
    #[error("give --model NAME or --spec FILE")]
    NoModel,
    #[error("--strength {file}: {reason}")]
    StrengthFile { file: String, reason: String },
    #[error(transparent)]
    Strength(#[from] crate::strength::spec::StrengthError),
    #[error(transparent)]
    Spec(#[from] crate::spec_model::SpecModelError),
    #[error("--model {name}: {error}")]
    Model {
        name: String,
        #[source]
        error: analysis::ModelError,
    },
    #[error("--model {name}: {error}")]
    Report {
        name: String,
        #[source]
        error: analysis::ReportError,
    },
    #[error("--max-squat {value} m: outside the admissible range [{lo}, {hi:.4}] m (the upper end is the deepest squat the legs allow)")]
    Squat { value: f64, lo: f64, hi: f64 },
    #[error("{0}")]
    Mat(#[from] crate::mat::MatError),
    #[error("--state {file}: {error}")]
    State {
        file: String,
        #[source]
        error: StateError,
    },
    #[error("--out {arg}: {error}")]
    Out {
        arg: String,
        #[source]
        error: OutError,
    },
    #[error("{inputs}: the result {result} is not a finite number; these inputs are outside what the model can compute, nothing was printed or written")]
    NonFinite { inputs: String, result: NonFinite },
    #[error("{0}")]
    Landing(#[from] crate::predict::LandingError),
    #[error("--state {file}: the mass matrix of model {model} is not positive definite in this configuration (a singular configuration), so q̈ is not determined")]
    Singular { file: String, model: &'static str },
    #[error(transparent)]
    Id(#[from] crate::id::IdError),
    #[error("--out {arg}: {error}")]
    OutFile {
        arg: String,
        #[source]
        error: crate::out_file::FileError,
    },
    #[error(transparent)]
    Interchange(#[from] crate::interchange::InterchangeError),
    #[error("predict --sweep --heights: {0:?} m are not ascending (each height is warm-started from the one below)")]
    SweepHeights(Vec<f64>),
    #[error("{arg}: {given} values given; at most {max} are taken")]
    TooMany {
        arg: &'static str,
        given: usize,
        max: usize,
    },
    #[error("--out {out} and --plot {plot} name the same path; give the table and the plots each a place of its own")]
    SamePath { out: String, plot: String },
    #[error("--external-loads {setup}: the data file it names: {reason}")]
    DataFile { setup: String, reason: String },
    #[error("predict --sweep --surfaces: {0} is named twice")]
    SweepSurfaces(String),
    #[error("predict: --height and --surface are required without --sweep")]
    PredictArgs,
    #[error("predict: --solver applies to --method collocation only")]
    SolverArgs,
    #[error("predict --solver ipopt: {0}")]
    NoIpopt(crate::collocation::CollocationError),
}

impl CliError {
    /// 2 for bad input, 1 for a failure to write.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Out { error, .. } => error.exit_code(),
            CliError::OutFile { error, .. } => error.exit_code(),
            _ => 2,
        }
    }
}

/// The largest state file read (`--state`), in bytes.
pub const STATE_CAP: u64 = 1 << 20;

/// The admissible magnitude of a coordinate (rad or m), of its rate (per s)
/// and of its acceleration (per s²) in a state file: beyond them the
/// reaction and moments overflow or keep no significant digit.
pub const STATE_BOUNDS: [(&str, f64, &str, &str); 3] = [
    ("q", 1e3, "", "coordinates"),
    ("qd", 1e3, "/s", "rates"),
    ("qdd", 1e5, "/s²", "accelerations"),
];

/// Why a state file (`--state`) is not a state of the model.
#[derive(Debug, thiserror::Error)]
pub enum StateError {
    #[error("cannot be read: {0}")]
    Read(#[source] std::io::Error),
    #[error("is a directory, not a state file")]
    Directory,
    #[error("is {0}, not a regular file (touchdown reads only regular files, so that it never waits on a pipe or reads an endless device)")]
    Special(&'static str),
    #[error(
        "is larger than {} bytes (1 MiB), the limit of a state file",
        STATE_CAP
    )]
    TooLarge,
    #[error("is not UTF-8 text (invalid byte at offset {0})")]
    NotUtf8(usize),
    #[error("not a state object: {0} (expected {{\"q\": {{…}}, \"qd\": {{…}}, \"qdd\": {{…}}}})")]
    Json(#[source] serde_json::Error),
    #[error("unknown key \"{0}\" (expected {1})")]
    UnknownKey(String, &'static str),
    #[error("unknowns: \"{name}\" is neither a joint moment nor a contact load of model {model}; known: {known}")]
    UnknownInput {
        name: String,
        model: &'static str,
        known: String,
    },
    #[error("missing \"{0}\"")]
    Missing(&'static str),
    #[error("{key}: extra coordinate \"{name}\"; model {model} has {coordinates}")]
    Extra {
        key: &'static str,
        name: String,
        model: &'static str,
        coordinates: String,
    },
    #[error("{key}: missing coordinate \"{name}\" [{unit}]")]
    MissingCoordinate {
        key: &'static str,
        name: &'static str,
        unit: &'static str,
    },
    #[error("{key}.{name}: {value} is not a finite number")]
    NotANumber {
        key: &'static str,
        name: &'static str,
        value: String,
    },
    #[error("{key}.{name} = {value:e} {unit}: outside the admissible range [-{bound:e}, {bound:e}] {unit} ({what} beyond it make the reaction and moments overflow or lose every digit)")]
    OutOfRange {
        key: &'static str,
        name: &'static str,
        value: f64,
        bound: f64,
        unit: String,
        what: &'static str,
    },
}

/// Reads a state file: at most [`STATE_CAP`] bytes of UTF-8 text, from a
/// regular file (a pipe or a device is refused unread).
pub fn read_state(path: &std::path::Path) -> Result<String, StateError> {
    use crate::input::{read_capped, ReadError};
    read_capped(path, STATE_CAP).map_err(|e| match e {
        ReadError::Io(e) => StateError::Read(e),
        ReadError::Directory => StateError::Directory,
        ReadError::Special(what) => StateError::Special(what),
        ReadError::TooLarge => StateError::TooLarge,
        ReadError::NotUtf8 { offset, .. } => StateError::NotUtf8(offset),
    })
}

/// `v` if every number in it is finite; otherwise an error naming the
/// inputs and the first non-finite result.
fn finite<T: Serialize + ?Sized>(v: &T, inputs: impl FnOnce() -> String) -> Result<(), CliError> {
    match first_non_finite(v) {
        None => Ok(()),
        Some(result) => Err(CliError::NonFinite {
            inputs: inputs(),
            result,
        }),
    }
}

/// `--strength FILE|scaled`: registers the strength for the model named
/// `name` (see `strength::spec::give`).
fn give_strength(name: &str, strength: Option<&std::path::Path>) -> Result<(), CliError> {
    use crate::strength::spec::{from_text, give, scaled, Chosen};
    let Some(path) = strength else {
        return Ok(());
    };
    let m = model(name)?;
    let chosen = if path == std::path::Path::new("scaled") {
        scaled(m)?
    } else {
        let file = path.display().to_string();
        let text =
            crate::input::read_capped(path, STATE_CAP).map_err(|e| CliError::StrengthFile {
                file: file.clone(),
                reason: e.describe("a strength file", STATE_CAP),
            })?;
        Chosen {
            joints: from_text(m, &file, &text)?,
            source: file,
            note: None,
        }
    };
    give(m.name, chosen);
    Ok(())
}

/// The model a command names: `--spec FILE` derived now (and found by
/// [`model`] under its name from then on), or `--model NAME`.
fn chosen(name: Option<String>, spec: Option<&std::path::Path>) -> Result<String, CliError> {
    match (spec, name) {
        (Some(path), _) => Ok(crate::spec_model::load(path)?.name.to_string()),
        (None, Some(name)) => Ok(name),
        // clap requires one of them.
        (None, None) => Err(CliError::NoModel),
    }
}

fn model(name: &str) -> Result<&'static Model, CliError> {
    if let Some(m) = crate::spec_model::loaded(name) {
        return Ok(m);
    }
    models::find(name).ok_or_else(|| CliError::UnknownModel {
        name: name.into(),
        known: models::MODELS
            .iter()
            .map(|m| m.name)
            .collect::<Vec<_>>()
            .join(", "),
    })
}

fn push_json<T: Serialize>(out: &mut String, v: &T) {
    out.push_str(&serde_json::to_string_pretty(v).expect("serializable"));
    out.push('\n');
}

/// `writeln!` into the output buffer (writing to a `String` cannot fail).
macro_rules! say {
    ($o:expr) => {{
        $o.push('\n');
    }};
    ($o:expr, $($t:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($o, $($t)*);
    }};
}

impl Cli {
    /// Whether the command asked for JSON (then errors are JSON too).
    pub fn json(&self) -> bool {
        match &self.cmd {
            Cmd::Paper(a) => a.json,
            Cmd::Mat(a) => a.json,
            Cmd::Optimize(a) => a.json,
            Cmd::Inverse(a) => a.json,
            Cmd::Forward(a) => a.json,
            Cmd::Energy(a) => a.json,
            Cmd::Export(a) => a.json,
            Cmd::Import(a) => a.json,
            Cmd::Simulate(a) => a.json,
            Cmd::Predict(a) => a.json,
            Cmd::Models(a) => a.json,
            Cmd::Id(a) => a.json,
        }
    }
}

/// An error as `--json` prints it on stderr: one line
/// `{"error": message, "exit_code": N}`.
pub fn json_error(message: &str, exit_code: u8) -> String {
    serde_json::json!({ "error": message, "exit_code": exit_code }).to_string()
}

/// Runs the command line and returns what it prints; the caller writes
/// it and maps an error to its exit code.
pub fn run(cli: Cli) -> Result<String, CliError> {
    let mut buf = String::new();
    let o = &mut buf;
    let result: Result<(), CliError> = match cli.cmd {
        Cmd::Paper(a) => paper(a, o),
        Cmd::Mat(a) => mat(a, o),
        Cmd::Optimize(a) => optimize(a, o),
        Cmd::Inverse(a) => inverse(a, o),
        Cmd::Forward(a) => forward(a, o),
        Cmd::Energy(a) => energy(a, o),
        Cmd::Models(a) => models(a, o),
        Cmd::Id(a) => id(a, o),
        Cmd::Export(a) => export(a, o),
        Cmd::Import(a) => import(a, o),
        Cmd::Simulate(a) => simulate(a, o),
        Cmd::Predict(a) => predict(a, o),
    };
    result.map(|()| buf)
}

/// Tells on stderr what writing an output cleaned up after a crashed run.
fn notes(list: &[String]) {
    for n in list {
        eprintln!("note: {n}");
    }
}

/// Tells on stderr what a report's writing cleaned up after a crashed
/// run, and an old report it could not remove.
fn tell(written: &out_dir::Written) {
    notes(&written.notes);
    if let Some((p, e)) = &written.leftover {
        eprintln!(
            "warning: the previous report, moved to {}, could not be removed: {e}",
            p.display()
        );
    }
}

/// `touchdown paper`.
fn paper(a: PaperArgs, o: &mut String) -> Result<(), CliError> {
    let PaperArgs {
        out,
        model: name,
        spec,
        json,
    } = a;
    let name = chosen(Some(name), spec.as_deref())?;
    // The default report's parent is made where it is missing (the
    // installed binary, or a checkout built into another CARGO_TARGET_DIR),
    // once the report is computed; a given --out's parent must exist.
    let make_parent = out.is_none() && std::fs::symlink_metadata(DEFAULT_REPORT_PARENT).is_err();
    let out = out.unwrap_or_else(|| PathBuf::from(DEFAULT_REPORT));
    let out_err = |error: OutError| CliError::Out {
        arg: out.display().to_string(),
        error,
    };
    // Refuse a bad --out before the work, and again when writing.
    if !make_parent {
        out_dir::check(&out).map_err(|e| out_err(e.into()))?;
    }
    let m = model(&name)?;
    let rep = analysis::reproduce(m).map_err(|error| CliError::Report {
        name: name.clone(),
        error,
    })?;
    finite(&rep, || format!("touchdown paper --model {name}"))?;
    if make_parent {
        match std::fs::create_dir(DEFAULT_REPORT_PARENT) {
            Err(e) if e.kind() != std::io::ErrorKind::AlreadyExists => {
                return Err(out_err(OutError::Io {
                    step: "creating",
                    path: DEFAULT_REPORT_PARENT.into(),
                    source: e,
                }))
            }
            _ => {}
        }
    }
    let written = rep.write(&out).map_err(out_err)?;
    tell(&written);
    if json {
        push_json(o, &report::json(&rep));
    } else {
        o.push_str(&rep.text());
        say!(o, "\nreport written to {}/report.md", out.display());
    }
    Ok(())
}

/// `touchdown mat`.
fn mat(a: MatArgs, o: &mut String) -> Result<(), CliError> {
    let MatArgs {
        height,
        weight_kn,
        stiffness_kn_per_m,
        elastic_limit,
        plastic,
        gravity,
        json,
    } = a;
    let fall = Fall {
        mass: weight_kn * 1e3 / gravity,
        height,
        gravity,
    };
    let mat = Mat {
        stiffness: stiffness_kn_per_m.map(|c| c * 1e3),
        elastic_limit,
        plastic,
    };
    let r = touchdown(fall, mat).map_err(CliError::Mat)?;
    let out = MatOut::from(&r, weight_kn);
    finite(&out, || {
        let opt = |flag: &str, v: Option<f64>| v.map_or(String::new(), |v| format!(" {flag} {v}"));
        format!(
            "touchdown mat --height {height} --weight-kn {weight_kn}{}{}{} --gravity {gravity}",
            opt("--stiffness-kn-per-m", stiffness_kn_per_m),
            opt("--elastic-limit", elastic_limit),
            opt("--plastic", plastic)
        )
    })?;
    if json {
        push_json(o, &out);
    } else {
        say!(
            o,
            "V1 = {:.4} m/s, mass {:.3} kg",
            out.touchdown_speed_m_per_s,
            out.mass_kg
        );
        if let Some(e) = &out.elastic {
            say!(o, "elastic phase: deformation {:.4} m, peak {:.3} kN, mean {:.3} kN, {:.4} s, exit speed {:.4} m/s", e.deformation_m, e.peak_reaction_kn, e.mean_reaction_kn, e.duration_s, e.exit_speed_m_per_s);
        }
        if let Some(p) = &out.plastic {
            say!(o, "plastic phase: deformation {:.4} m, mean reaction {:.3} kN, {:.4} s, entry speed {:.4} m/s", p.deformation_m, p.mean_reaction_kn, p.duration_s, p.entry_speed_m_per_s);
        }
        say!(
            o,
            "ground reaction {:.3} kN, total compression {:.4} m, contact {:.4} s",
            out.reaction_kn,
            out.compression_m,
            out.duration_s
        );
    }
    Ok(())
}

/// `touchdown optimize`.
fn optimize(a: OptimizeArgs, o: &mut String) -> Result<(), CliError> {
    let OptimizeArgs {
        model: name,
        spec,
        height,
        max_squat,
        json,
    } = a;
    let name = chosen(name, spec.as_deref())?;
    let (body, m) = if name == "paper" {
        let g = model("gymnast")?;
        let lim = body_from_model(g)
            .map_err(|error| CliError::Model {
                name: name.clone(),
                error,
            })?
            .limits;
        (paper::fitted_body(lim).0, None)
    } else {
        let m = model(&name)?;
        (
            body_from_model(m).map_err(|error| CliError::Model {
                name: name.clone(),
                error,
            })?,
            Some(m),
        )
    };
    let hi = body.max_squat();
    let squat = match max_squat {
        Some(v) if !(MIN_SQUAT..=hi).contains(&v) => {
            return Err(CliError::Squat {
                value: v,
                lo: MIN_SQUAT,
                hi,
            })
        }
        Some(v) => v,
        None => hi,
    };
    let out = analysis::optimize(&name, m, body, height, squat);
    finite(&out, || {
        format!("touchdown optimize --model {name} --height {height} --max-squat {squat}")
    })?;
    if json {
        push_json(o, &out);
    } else {
        say!(
            o,
            "model {}, h = {} m, V1 = {:.4} m/s, Ȳ2 = {:.4} m",
            out.model,
            out.height_m,
            out.touchdown_speed_m_per_s,
            out.max_squat_m
        );
        for (label, s) in [
            ("(i) paper's formulation", &out.paper),
            ("(ii) physical formulation", &out.physical),
        ] {
            say!(o, "{label}: peak R_Y = {:.4} kN at t = {:.4} s; Y2 = {:.4} m, C1 = {:.4}, C2 = {:.4}; CM speed at contact {:.4} m/s; min R_Y {:.4} kN", s.reaction_kn, s.peak_time_s, s.squat_depth_m, s.c1, s.c2, s.cm_velocity_at_contact_m_per_s, s.min_reaction_kn);
            if !s.feasible {
                say!(
                    o,
                    "  no feasible landing: the best point violates its constraints by {:.3e}",
                    s.constraint_violation
                );
            }
        }
        say!(
            o,
            "bound Mg(1 + h/d) at d = {:.4} m: {:.4} kN",
            out.physical.squat_depth_m,
            out.lower_bound_kn
        );
        if let Some(mo) = &out.moments {
            say!(
                o,
                "at the physical optimum: R_x = {:.4} kN, R_y = {:.4} kN",
                mo.rx_kn,
                mo.ry_kn
            );
            let (wj, ws) = mo.name_widths();
            for j in &mo.joints {
                let per_side = j
                    .per_side_knm
                    .map_or(String::new(), |v| format!(" (per side {v:.4} kN·m)"));
                say!(
                    o,
                    "  {:<wj$}{:<ws$}{:>10.4} kN·m{per_side}",
                    j.joint,
                    j.symbol,
                    j.total_knm
                );
            }
        }
    }
    Ok(())
}

/// The `--state` file of `inverse`, `forward` and `energy` read and
/// parsed by `parse` for the model `name`: the model, the file's name and
/// the parsed state; an error names the file.
fn state_of<T>(
    name: &str,
    state: &std::path::Path,
    command: &str,
    used: &[&str],
    parse: impl FnOnce(&Model, &str) -> Result<T, StateError>,
) -> Result<(&'static Model, String, T), CliError> {
    let m = model(name)?;
    let file = state.display().to_string();
    let text = read_state(state).map_err(|error| CliError::State {
        file: file.clone(),
        error,
    })?;
    let parsed = parse(m, &text).map_err(|error| CliError::State {
        file: file.clone(),
        error,
    })?;
    let ignored = ignored_state_keys(&text, used);
    if !ignored.is_empty() {
        eprintln!(
            "note: --state {file}: {} not used by {command}",
            ignored
                .iter()
                .map(|k| format!("`{k}`"))
                .collect::<Vec<_>>()
                .join(" and ")
                + if ignored.len() == 1 { " is" } else { " are" }
        );
    }
    Ok((m, file, parsed))
}

/// `touchdown inverse`.
fn inverse(a: InverseArgs, o: &mut String) -> Result<(), CliError> {
    let InverseArgs {
        model: name,
        spec,
        state,
        json,
    } = a;
    let name = chosen(name, spec.as_deref())?;
    let (m, file, (q, qd, qdd)) =
        state_of(&name, &state, "inverse", &["q", "qd", "qdd"], parse_state)?;
    if !m.has_closed_form() {
        return Err(CliError::Model {
            name,
            error: analysis::ModelError::NoClosedForm,
        });
    }
    let mut u = vec![0.0; m.n()];
    m.inverse_dynamics(&q, &qd, &qdd, &mut u)
        .expect("lengths checked");
    let out = InverseOut {
        model: m.name.into(),
        unknowns: m
            .unknowns
            .iter()
            .zip(m.unknown_units)
            .zip(&u)
            .map(|((n, unit), v)| UnknownOut {
                name: (*n).into(),
                value: *v,
                unit: (*unit).into(),
            })
            .collect(),
    };
    finite(&out, || {
        format!("touchdown inverse --model {name} --state {file}")
    })?;
    if json {
        push_json(o, &out);
    } else {
        for x in &out.unknowns {
            say!(o, "{:<12}{:>16.6} {}", x.name, x.value, x.unit);
        }
    }
    Ok(())
}

/// `touchdown forward`.
fn forward(a: ForwardArgs, o: &mut String) -> Result<(), CliError> {
    let ForwardArgs {
        model: name,
        spec,
        state,
        json,
    } = a;
    let name = chosen(name, spec.as_deref())?;
    let (m, file, [q, qd, tau, loads]) = state_of(
        &name,
        &state,
        "forward",
        &["q", "qd", "unknowns"],
        parse_forward_state,
    )?;
    let mut qdd = vec![0.0; m.n()];
    m.forward_dynamics(&q, &qd, &tau, &loads, &mut qdd)
        .map_err(|_| CliError::Singular {
            file: file.clone(),
            model: m.name,
        })?;
    let out = ForwardOut {
        model: m.name.into(),
        qdd: m
            .coordinates
            .iter()
            .zip(m.coordinate_units)
            .zip(&qdd)
            .map(|((n, unit), v)| UnknownOut {
                name: (*n).into(),
                value: *v,
                unit: format!("{unit}/s^2"),
            })
            .collect(),
    };
    finite(&out, || {
        format!("touchdown forward --model {name} --state {file}")
    })?;
    if json {
        push_json(o, &out);
    } else {
        for x in &out.qdd {
            say!(
                o,
                "{:<12}{:>16.6} {}",
                format!("{}''", x.name),
                x.value,
                x.unit
            );
        }
    }
    Ok(())
}

/// `touchdown energy`.
fn energy(a: EnergyArgs, o: &mut String) -> Result<(), CliError> {
    let EnergyArgs {
        model: name,
        spec,
        state,
        json,
    } = a;
    let name = chosen(name, spec.as_deref())?;
    let (m, file, [q, qd]) = state_of(&name, &state, "energy", &["q", "qd"], parse_energy_state)?;
    let (mut e, mut p, mut c) = ([0.0; 2], [0.0; 3], [0.0; 2]);
    let lengths = "lengths checked by parse_energy_state";
    m.energy(&q, &qd, &mut e).expect(lengths);
    m.momentum(&q, &qd, &mut p).expect(lengths);
    m.centre_of_mass(&q, &mut c).expect(lengths);
    let about_com = p[2] - (c[0] * p[1] - c[1] * p[0]);
    let out = EnergyOut {
        model: m.name.into(),
        kinetic_j: e[0],
        potential_j: e[1],
        total_j: e[0] + e[1],
        centre_of_mass_m: [c[0], c[1]],
        linear_momentum_kg_m_per_s: [p[0], p[1]],
        angular_momentum_origin_kg_m2_per_s: p[2],
        angular_momentum_com_kg_m2_per_s: about_com,
    };
    finite(&out, || {
        format!("touchdown energy --model {name} --state {file}")
    })?;
    if json {
        push_json(o, &out);
    } else {
        say!(o, "kinetic energy T          {:>14.6} J", out.kinetic_j);
        say!(o, "potential energy V        {:>14.6} J", out.potential_j);
        say!(o, "T + V                     {:>14.6} J", out.total_j);
        say!(
            o,
            "centre of mass (x, y)     {:>14.6} {:>14.6} m",
            c[0],
            c[1]
        );
        say!(
            o,
            "linear momentum (x, y)    {:>14.6} {:>14.6} kg·m/s",
            p[0],
            p[1]
        );
        say!(
            o,
            "angular momentum, origin  {:>14.6} kg·m²/s (counter-clockwise)",
            p[2]
        );
        say!(
            o,
            "angular momentum, CM      {:>14.6} kg·m²/s (counter-clockwise)",
            about_com
        );
    }
    Ok(())
}

/// `touchdown models`.
fn models(a: ModelsArgs, o: &mut String) -> Result<(), CliError> {
    let ModelsArgs {
        spec,
        template,
        json,
    } = a;
    let only = match &spec {
        Some(path) => Some(crate::spec_model::load(path)?),
        None => None,
    };
    if let Some(name) = template {
        let m = model(&name)?;
        // Written by hand to keep the model's order (a JSON map sorts).
        let zeros = |names: &[&str]| -> String {
            let items: Vec<String> = names.iter().map(|n| format!("    \"{n}\": 0")).collect();
            format!("{{\n{}\n  }}", items.join(",\n"))
        };
        let unknowns: Vec<&str> = m.joint_moments.iter().chain(m.loads).copied().collect();
        say!(
            o,
            "{{\n  \"q\": {},\n  \"qd\": {},\n  \"qdd\": {},\n  \"unknowns\": {}\n}}",
            zeros(m.coordinates),
            zeros(m.coordinates),
            zeros(m.coordinates),
            zeros(&unknowns)
        );
        return Ok(());
    }
    let all: Vec<&Model> = match only {
        Some(m) => vec![m],
        None => models::MODELS.iter().collect(),
    };
    let list: Vec<ModelOut> = all
        .iter()
        .map(|m| ModelOut {
            name: m.name.into(),
            spec: m.spec.into(),
            coordinate_units: m.coordinate_units.iter().map(|s| s.to_string()).collect(),
            coordinate_meanings: (0..m.n()).map(|k| coordinate_meaning(m, k)).collect(),
            coordinates: m.coordinates.iter().map(|s| s.to_string()).collect(),
            unknowns: m.unknowns.iter().map(|s| s.to_string()).collect(),
            joint_moments: m.joint_moments.iter().map(|s| s.to_string()).collect(),
            loads: m.loads.iter().map(|s| s.to_string()).collect(),
            total_mass_kg: m.total_mass,
            operations: m.operations,
        })
        .collect();
    finite(&list, || "touchdown models".into())?;
    if json {
        push_json(o, &list);
    } else {
        for m in &list {
            say!(
                o,
                "{:<14}{:<32} {} coordinates, {:.2} kg, {} ops",
                m.name,
                m.spec,
                m.coordinates.len(),
                m.total_mass_kg,
                m.operations
            );
            let width = m.coordinates.iter().map(|c| c.len()).max().unwrap_or(0);
            for ((c, u), meaning) in m
                .coordinates
                .iter()
                .zip(&m.coordinate_units)
                .zip(&m.coordinate_meanings)
            {
                say!(o, "  {c:<width$} [{u}]  {meaning}");
            }
            say!(o, "  unknowns of inverse: {}", m.unknowns.join(", "));
            if !m.loads.is_empty() {
                say!(o, "  loads (inputs of forward): {}", m.loads.join(", "));
            }
        }
        say!(o, "\n`touchdown models --template NAME` prints a state file for inverse, forward and energy.");
    }
    Ok(())
}

/// What coordinate `k` of `m` means, with its sign (docs/spec-format.md,
/// "Conventions").
fn coordinate_meaning(m: &Model, k: usize) -> String {
    let nseg = m.segments.len();
    if k < nseg {
        let (from, to) = if m.direction[k] > 0.0 {
            ("up", "above")
        } else {
            ("down", "below")
        };
        format!(
            "the {} segment's angle from the vertical ({from}: its distal end {to} its proximal joint at 0), growing as its distal end moves forward (+x)",
            m.segments[k]
        )
    } else if k == nseg {
        "the base point's horizontal position, forward (+x) positive".into()
    } else {
        "the base point's height, up (+y) positive".into()
    }
}

/// `touchdown export`.
fn export(a: ExportArgs, o: &mut String) -> Result<(), CliError> {
    let ExportArgs {
        model: name,
        spec,
        format,
        out,
        json,
    } = a;
    let name = chosen(name, spec.as_deref())?;
    let m = model(&name)?;
    let text = crate::interchange::export(m, format);
    if json {
        let mut sink = String::new();
        if let Some(path) = out.as_deref() {
            write_or_print(
                &mut sink,
                Some(path),
                &text,
                format.marker(),
                "touchdown export",
            )?;
        }
        push_json(
            o,
            &serde_json::json!({
                "model": m.name,
                "format": format!("{format:?}").to_lowercase(),
                "out": out.as_ref().map(|p| p.display().to_string()),
                "text": text,
            }),
        );
        Ok(())
    } else {
        write_or_print(
            o,
            out.as_deref(),
            &text,
            format.marker(),
            "touchdown export",
        )
    }
}

/// `touchdown import`.
fn import(a: ImportArgs, o: &mut String) -> Result<(), CliError> {
    let ImportArgs { file, out, json } = a;
    let text = crate::interchange::import_file(&file)?;
    if json {
        let mut sink = String::new();
        if let Some(path) = out.as_deref() {
            write_or_print(
                &mut sink,
                Some(path),
                &text,
                crate::interchange::TOML_MARKER,
                "touchdown import",
            )?;
        }
        push_json(
            o,
            &serde_json::json!({
                "file": file.display().to_string(),
                "out": out.as_ref().map(|p| p.display().to_string()),
                "spec": text,
            }),
        );
        Ok(())
    } else {
        write_or_print(
            o,
            out.as_deref(),
            &text,
            crate::interchange::TOML_MARKER,
            "touchdown import",
        )
    }
}

/// `touchdown simulate`.
fn simulate(a: SimulateArgs, o: &mut String) -> Result<(), CliError> {
    let SimulateArgs {
        model: name,
        spec,
        strength,
        height,
        surface,
        plan,
        json,
    } = a;
    let name = chosen(name, spec.as_deref())?;
    give_strength(&name, strength.as_deref())?;
    let m = model(&name)?;
    let inputs = format!("touchdown simulate --model {name} --height {height} --surface {surface}");
    let out = crate::predict::simulate_command(m, height, &surface, plan.as_deref())?;
    finite(&out, || inputs.clone())?;
    landing_text(o, &out, json);
    Ok(())
}

/// `touchdown predict`.
fn predict(a: PredictArgs, o: &mut String) -> Result<(), CliError> {
    let PredictArgs {
        model: name,
        spec,
        strength,
        progress: show_progress,
        height,
        surface,
        sweep,
        heights,
        surfaces,
        out,
        objective: _,
        starts,
        evaluations,
        method,
        solver,
        json,
    } = a;
    let name = chosen(name, spec.as_deref())?;
    give_strength(&name, strength.as_deref())?;
    if !json && (show_progress || std::io::IsTerminal::is_terminal(&std::io::stderr())) {
        crate::progress::enable();
    }
    let m = model(&name)?;
    match solver {
        Some(_) if method != crate::predict::Method::Collocation => {
            return Err(CliError::SolverArgs)
        }
        Some(s) if !s.available() => {
            return Err(CliError::NoIpopt(
                crate::collocation::CollocationError::NoIpopt,
            ))
        }
        _ => {}
    }
    if sweep {
        let out_err = |p: &PathBuf| {
            let arg = p.display().to_string();
            move |error: OutError| CliError::Out { arg, error }
        };
        if let Some(p) = &out {
            out_dir::check(p).map_err(|e| out_err(p)(e.into()))?;
        }
        let heights = heights.unwrap_or(crate::sweep::HEIGHTS.to_vec());
        if heights.len() > MAX_HEIGHTS {
            return Err(CliError::TooMany {
                arg: "predict --sweep --heights",
                given: heights.len(),
                max: MAX_HEIGHTS,
            });
        }
        if heights.windows(2).any(|w| w[1] <= w[0]) {
            return Err(CliError::SweepHeights(heights));
        }
        let surfaces = surfaces.unwrap_or(crate::sweep::SURFACES.map(String::from).to_vec());
        let surfaces: Vec<&str> = surfaces.iter().map(String::as_str).collect();
        if let Some(twice) =
            (surfaces.iter().enumerate()).find_map(|(i, s)| surfaces[..i].contains(s).then_some(*s))
        {
            return Err(CliError::SweepSurfaces(twice.into()));
        }
        let settings = crate::collocation::Settings::for_solver(solver.unwrap_or_default());
        let r = crate::sweep::sweep(
            m,
            &heights,
            &surfaces,
            starts.unwrap_or(1) as usize,
            evaluations as usize,
            (method == crate::predict::Method::Collocation).then_some(&settings),
            &|line| {
                if !json {
                    eprintln!("{line}");
                }
            },
        )?;
        finite(&r, || format!("touchdown predict --model {name} --sweep"))?;
        if let Some(p) = &out {
            let files = r.files(m);
            let refs: Vec<(&str, &[u8])> = files
                .iter()
                .map(|(n, t)| (n.as_str(), t.as_bytes()))
                .collect();
            let written = out_dir::check(p)
                .map_err(|e| out_err(p)(e.into()))?
                .write(&refs)
                .map_err(out_err(p))?;
            tell(&written);
        }
        if json {
            push_json(o, &r);
        } else {
            o.push_str(&r.text(false));
            if let Some(p) = &out {
                say!(o, "sweep report written to {}/sweep.md", p.display());
            }
        }
        return Ok(());
    }
    let (Some(height), Some(surface)) = (height, surface) else {
        return Err(CliError::PredictArgs);
    };
    let inputs = format!("touchdown predict --model {name} --height {height} --surface {surface}");
    let out = crate::predict::predict_command(
        m,
        height,
        &surface,
        starts.unwrap_or(2) as usize,
        evaluations as usize,
        method,
        solver.unwrap_or_default(),
        &|line| {
            if !json {
                eprintln!("{line}");
            }
        },
    )?;
    finite(&out, || inputs.clone())?;
    landing_text(o, &out, json);
    Ok(())
}

/// The text or JSON of a simulated or predicted landing.
fn landing_text(o: &mut String, out: &crate::predict::LandingOut, json: bool) {
    if json {
        push_json(o, out);
        return;
    }
    let bw = out.peak_vertical_grf_bw;
    say!(
        o,
        "model {}, drop height {} m, surface {} ({})",
        out.model,
        out.height_m,
        out.surface,
        out.surface_source
    );
    say!(o, "strength: {}", out.strength_source);
    say!(
        o,
        "{}: peak vertical ground reaction {:.3} kN = {:.2} BW at {:.1} ms",
        if out.feasible {
            "feasible"
        } else {
            "NOT feasible"
        },
        out.peak_vertical_grf_n / 1e3,
        bw,
        out.time_to_peak_s * 1e3
    );
    if !out.feasible {
        say!(
            o,
            "  violations: {:.4} (joint range beyond by {:.3} rad, final kinetic energy {:.1} J, completed {})",
            out.violation,
            out.range_violation_rad,
            out.final_kinetic_j,
            out.completed
        );
        if let Some(f) = out.strength_needed_factor {
            say!(o, "  a feasible landing needs {f}× the spec's strength");
        }
    }
    say!(
        o,
        "largest mat compression {:.1} mm; strength used at most {:.0} %",
        out.max_mat_compression_m * 1e3,
        out.strength_utilization_max * 100.0
    );
    for (j, v) in &out.peak_joint_moments_nm_per_kg {
        say!(o, "  peak {j} moment {v:.2} N·m/kg");
    }
    if let Some(s) = out.starts_agreeing {
        say!(
            o,
            "the starts' peaks spread over {:.2} % ((max − min)/min; {} starts feasible)",
            s * 100.0,
            out.start_peaks_bw.len()
        );
    }
    if let Some(c) = &out.collocation {
        say!(
            o,
            "collocation ({} intervals): {}, {} iterations, {:.1} s; KKT residual {:.1e} (primal {:.1e}, dual {:.1e}, complementarity {:.1e}); shooting warm start {:.2} BW; re-integrated peak {:+.1} %",
            c.intervals,
            c.status,
            c.iterations,
            c.solve_time_s,
            c.kkt_residual,
            c.primal_infeasibility,
            c.dual_infeasibility,
            c.complementarity,
            c.shooting_peak_bw,
            c.reintegration_mismatch * 100.0
        );
    }
    say!(
        o,
        "{} evaluations, {:.2} s",
        out.evaluations,
        out.solve_time_s
    );
    for w in &out.warnings {
        say!(o, "warning: {w}");
    }
}

/// Writes `text` to `--out FILE` (see `out_file`) or into the output.
fn write_or_print(
    o: &mut String,
    out: Option<&std::path::Path>,
    text: &str,
    marker: &str,
    by: &'static str,
) -> Result<(), CliError> {
    match out {
        None => o.push_str(text),
        Some(p) => {
            let written =
                crate::out_file::write(p, text.as_bytes(), marker, by).map_err(|error| {
                    CliError::OutFile {
                        arg: p.display().to_string(),
                        error,
                    }
                })?;
            notes(&written);
            say!(o, "wrote {}", p.display());
        }
    }
    Ok(())
}

/// `touchdown id`: checks every output path first, then reads, computes
/// and writes.
fn id(a: IdArgs, o: &mut String) -> Result<(), CliError> {
    use crate::id;
    let name = chosen(a.model.clone(), a.spec.as_deref())?;
    let m = model(&name)?;
    let out_err = |p: &std::path::Path| {
        let arg = p.display().to_string();
        move |error: crate::out_file::FileError| CliError::OutFile { arg, error }
    };
    if let (Some(out), Some(plot)) = (&a.out, &a.plot) {
        if same_path(out, plot) {
            return Err(CliError::SamePath {
                out: out.display().to_string(),
                plot: plot.display().to_string(),
            });
        }
    }
    if let Some(p) = &a.out {
        crate::out_file::check(p, id::MARKER, "touchdown id").map_err(|e| out_err(p)(e.into()))?;
    }
    if let Some(p) = &a.plot {
        out_dir::check(p).map_err(|e| CliError::Out {
            arg: p.display().to_string(),
            error: e.into(),
        })?;
    }
    let motion = crate::motion::read_table(&a.motion).map_err(id::IdError::from)?;
    let mut apply = a.apply.clone();
    let loads = match (&a.external_loads, &a.loads) {
        (Some(x), _) => {
            let setup = id::read_external_loads(x, a.datafile_anywhere)?;
            apply.extend(setup.forces);
            // The data file was named by the setup, not by the user: its
            // errors quote none of its text.
            let table =
                crate::motion::read_table(&setup.datafile).map_err(|e| CliError::DataFile {
                    setup: x.display().to_string(),
                    reason: e.redacted(),
                })?;
            Some(table)
        }
        (None, Some(p)) => Some(crate::motion::read_table(p).map_err(id::IdError::from)?),
        (None, None) => None,
    };
    if apply.len() > MAX_LOADS {
        return Err(CliError::TooMany {
            arg: "id: the measured loads (--apply and the setup's ExternalForces)",
            given: apply.len(),
            max: MAX_LOADS,
        });
    }
    let opts = id::Options {
        lowpass_hz: (a.lowpass > 0.0).then_some(a.lowpass),
        smooth_gcv: a.smooth.is_some(),
        convention: a.convention,
        per_kg: a.per_kg,
        apply,
    };
    let res = id::inverse_dynamics(m, &motion, loads.as_ref(), &opts)?;
    let sto = res.to_sto();
    if let Some(p) = &a.plot {
        let files = id::plots(&res);
        let refs: Vec<(&str, &[u8])> = files
            .iter()
            .map(|(n, t)| (n.as_str(), t.as_bytes()))
            .collect();
        let dir = out_dir::check(p).map_err(|e| CliError::Out {
            arg: p.display().to_string(),
            error: e.into(),
        })?;
        let written = dir.write(&refs).map_err(|error| CliError::Out {
            arg: p.display().to_string(),
            error,
        })?;
        tell(&written);
    }
    if let Some(p) = &a.out {
        let written = crate::out_file::write(p, sto.as_bytes(), id::MARKER, "touchdown id")
            .map_err(out_err(p))?;
        notes(&written);
    }
    if a.json {
        push_json(o, &res);
    } else if a.out.is_none() {
        o.push_str(&sto);
    } else {
        say!(
            o,
            "{} frames at {} Hz, {} columns: wrote {}",
            res.frames,
            res.sampling_hz,
            res.columns.len(),
            a.out
                .as_deref()
                .map(|p| p.display().to_string())
                .unwrap_or_default()
        );
    }
    Ok(())
}

/// Whether two paths name the same place: equal as given, or once the
/// existing parent directories are resolved.
fn same_path(a: &std::path::Path, b: &std::path::Path) -> bool {
    let norm = |p: &std::path::Path| {
        let name = p.file_name().map(|n| n.to_os_string());
        let parent = crate::out_path::parent_of(p);
        (std::fs::canonicalize(&parent).unwrap_or(parent), name)
    };
    a == b || norm(a) == norm(b)
}

/// q, q̇, q̈ in the model's coordinate order.
pub type StateVectors = (Vec<f64>, Vec<f64>, Vec<f64>);

/// A JSON object that refuses a repeated key (serde_json keeps the last).
struct Strict<V>(BTreeMap<String, V>);

impl<'de, V: serde::Deserialize<'de>> serde::Deserialize<'de> for Strict<V> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit<V>(std::marker::PhantomData<V>);
        impl<'de, V: serde::Deserialize<'de>> serde::de::Visitor<'de> for Visit<V> {
            type Value = Strict<V>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<Strict<V>, A::Error> {
                let mut m = BTreeMap::new();
                while let Some((k, v)) = a.next_entry::<String, V>()? {
                    if m.contains_key(&k) {
                        return Err(serde::de::Error::custom(format!("duplicate key \"{k}\"")));
                    }
                    m.insert(k, v);
                }
                Ok(Strict(m))
            }
        }
        d.deserialize_map(Visit(std::marker::PhantomData))
    }
}

/// Parses a state file against the model's coordinates; every value must
/// be a finite number within [`STATE_BOUNDS`].
pub fn parse_state(m: &Model, text: &str) -> Result<StateVectors, StateError> {
    let v = state_object(text)?;
    let [q, qd, qdd] = coordinate_vectors(m, &v, 3)?
        .try_into()
        .map_err(|_| StateError::Missing("qdd"))?;
    Ok((q, qd, qdd))
}

type StateObject = BTreeMap<String, Strict<serde_json::Value>>;

/// The keys of a state file; each command uses some of them and ignores
/// the others (one file serves inverse, forward and energy).
pub const STATE_KEYS: [&str; 4] = ["q", "qd", "qdd", "unknowns"];

fn state_object(text: &str) -> Result<StateObject, StateError> {
    let Strict(v): Strict<Strict<serde_json::Value>> =
        serde_json::from_str(text).map_err(StateError::Json)?;
    if let Some(k) = v.keys().find(|k| !STATE_KEYS.contains(&k.as_str())) {
        return Err(StateError::UnknownKey(k.clone(), "q, qd, qdd, unknowns"));
    }
    Ok(v)
}

/// The keys of a state file's text that a command using `used` ignores.
pub fn ignored_state_keys(text: &str, used: &[&str]) -> Vec<String> {
    serde_json::from_str::<serde_json::Map<String, serde_json::Value>>(text)
        .map(|v| {
            v.keys()
                .filter(|k| !used.contains(&k.as_str()))
                .cloned()
                .collect()
        })
        .unwrap_or_default()
}

/// The largest joint moment or contact load (N or N·m) a state may give.
pub const LOAD_BOUND: f64 = 1e6;

/// The first `count` of q, q̇, q̈ from a state object, in the model's
/// coordinate order.
fn coordinate_vectors(
    m: &Model,
    v: &StateObject,
    count: usize,
) -> Result<Vec<Vec<f64>>, StateError> {
    let mut vectors: Vec<Vec<f64>> = vec![Vec::new(); count];
    for (x, (key, bound, per, what)) in vectors.iter_mut().zip(STATE_BOUNDS) {
        let Strict(map) = v.get(key).ok_or(StateError::Missing(key))?;
        if let Some(name) = map.keys().find(|n| m.coordinate(n).is_none()) {
            return Err(StateError::Extra {
                key,
                name: name.clone(),
                model: m.name,
                coordinates: m.coordinates.join(", "),
            });
        }
        x.resize(m.n(), 0.0);
        for (i, &name) in m.coordinates.iter().enumerate() {
            let unit = m.coordinate_units[i];
            let val = map
                .get(name)
                .ok_or(StateError::MissingCoordinate { key, name, unit })?;
            let value =
                val.as_f64()
                    .filter(|f| f.is_finite())
                    .ok_or_else(|| StateError::NotANumber {
                        key,
                        name,
                        value: val.to_string(),
                    })?;
            if value.abs() > bound {
                return Err(StateError::OutOfRange {
                    key,
                    name,
                    value,
                    bound,
                    unit: format!("{unit}{per}"),
                    what,
                });
            }
            x[i] = value;
        }
    }
    Ok(vectors)
}

/// A state for `forward`: q, q̇, the joint moments τ and the contact loads.
pub fn parse_forward_state(m: &Model, text: &str) -> Result<[Vec<f64>; 4], StateError> {
    let v = state_object(text)?;
    let [q, qd]: [Vec<f64>; 2] = coordinate_vectors(m, &v, 2)?
        .try_into()
        .map_err(|_| StateError::Missing("qd"))?;
    let mut tau = vec![0.0; m.joint_moments.len()];
    let mut loads = vec![0.0; m.loads.len()];
    if let Some(Strict(map)) = v.get("unknowns") {
        for (name, val) in map {
            let slot = match (
                m.joint_moments.iter().position(|j| j == name),
                m.loads.iter().position(|l| l == name),
            ) {
                (Some(i), _) => &mut tau[i],
                (None, Some(i)) => &mut loads[i],
                (None, None) => {
                    return Err(StateError::UnknownInput {
                        name: name.clone(),
                        model: m.name,
                        known: m
                            .joint_moments
                            .iter()
                            .chain(m.loads)
                            .copied()
                            .collect::<Vec<_>>()
                            .join(", "),
                    })
                }
            };
            let key = "unknowns";
            let static_name = m
                .joint_moments
                .iter()
                .chain(m.loads)
                .find(|n| *n == name)
                .copied()
                .unwrap_or("");
            let value =
                val.as_f64()
                    .filter(|f| f.is_finite())
                    .ok_or_else(|| StateError::NotANumber {
                        key,
                        name: static_name,
                        value: val.to_string(),
                    })?;
            if value.abs() > LOAD_BOUND {
                return Err(StateError::OutOfRange {
                    key,
                    name: static_name,
                    value,
                    bound: LOAD_BOUND,
                    unit: "N or N·m".into(),
                    what: "loads",
                });
            }
            *slot = value;
        }
    }
    Ok([q, qd, tau, loads])
}

/// A state for `energy`: q and q̇.
pub fn parse_energy_state(m: &Model, text: &str) -> Result<[Vec<f64>; 2], StateError> {
    let v = state_object(text)?;
    coordinate_vectors(m, &v, 2)?
        .try_into()
        .map_err(|_| StateError::Missing("qd"))
}

#[derive(Serialize)]
struct UnknownOut {
    name: String,
    value: f64,
    unit: String,
}

#[derive(Serialize)]
struct InverseOut {
    model: String,
    unknowns: Vec<UnknownOut>,
}

#[derive(Serialize)]
struct ForwardOut {
    model: String,
    qdd: Vec<UnknownOut>,
}

#[derive(Serialize)]
struct EnergyOut {
    model: String,
    kinetic_j: f64,
    potential_j: f64,
    total_j: f64,
    centre_of_mass_m: [f64; 2],
    linear_momentum_kg_m_per_s: [f64; 2],
    angular_momentum_origin_kg_m2_per_s: f64,
    angular_momentum_com_kg_m2_per_s: f64,
}

#[derive(Serialize)]
struct ModelOut {
    name: String,
    spec: String,
    coordinates: Vec<String>,
    coordinate_units: Vec<String>,
    coordinate_meanings: Vec<String>,
    unknowns: Vec<String>,
    joint_moments: Vec<String>,
    loads: Vec<String>,
    total_mass_kg: f64,
    operations: usize,
}

#[derive(Serialize)]
struct ElasticOut {
    deformation_m: f64,
    peak_reaction_kn: f64,
    mean_reaction_kn: f64,
    duration_s: f64,
    exit_speed_m_per_s: f64,
    bottomed_out: bool,
}

#[derive(Serialize)]
struct PlasticOut {
    deformation_m: f64,
    entry_speed_m_per_s: f64,
    mean_reaction_kn: f64,
    duration_s: f64,
}

#[derive(Serialize)]
struct HistoryPoint {
    t_s: f64,
    compression_m: f64,
    reaction_kn: f64,
}

#[derive(Serialize)]
struct MatOut {
    height_m: f64,
    weight_kn: f64,
    mass_kg: f64,
    touchdown_speed_m_per_s: f64,
    elastic: Option<ElasticOut>,
    plastic: Option<PlasticOut>,
    reaction_kn: f64,
    compression_m: f64,
    duration_s: f64,
    history: Vec<HistoryPoint>,
}

impl MatOut {
    fn from(r: &crate::mat::MatResponse, weight_kn: f64) -> MatOut {
        let n = 50;
        MatOut {
            height_m: r.fall.height,
            weight_kn,
            mass_kg: r.fall.mass,
            touchdown_speed_m_per_s: r.v1,
            elastic: r.elastic.map(|e| ElasticOut {
                deformation_m: e.deformation,
                peak_reaction_kn: e.peak_reaction / 1e3,
                mean_reaction_kn: e.mean_reaction / 1e3,
                duration_s: e.duration,
                exit_speed_m_per_s: e.exit_speed,
                bottomed_out: e.bottomed_out,
            }),
            plastic: r.plastic.map(|p| PlasticOut {
                deformation_m: p.deformation,
                entry_speed_m_per_s: p.entry_speed,
                mean_reaction_kn: p.mean_reaction / 1e3,
                duration_s: p.duration,
            }),
            reaction_kn: r.reaction() / 1e3,
            compression_m: r.compression(),
            duration_s: r.duration(),
            history: (0..=n)
                .map(|i| {
                    let s = r.at(r.duration() * i as f64 / n as f64);
                    HistoryPoint {
                        t_s: s.t,
                        compression_m: s.y,
                        reaction_kn: s.reaction / 1e3,
                    }
                })
                .collect(),
        }
    }
}
