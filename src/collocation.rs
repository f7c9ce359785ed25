//! The optimal landing refined by direct collocation: the shooting
//! optimum of [`crate::predict`] as the initial guess of an optimal-control
//! problem over the whole trajectory, solved by the interior-point method
//! of `ripopt` (Ipopt's algorithm: Wächter & Biegler 2006) or, in a build
//! with the `ipopt` feature, by Ipopt itself ([`Solver`]; the module `ipopt`),
//! whose KKT measures at the end are the evidence of (local) optimality
//! the shooting search cannot give.
//!
//! The transcription is trapezoidal collocation (Betts, *Practical Methods
//! for Optimal Control*, 2010, §4.5; Kelly 2017, "An introduction to
//! trajectory optimization", §3): on a mesh 0 = t_0 < … < t_N = T graded
//! from [`Mesh::fine_step`] at the impact to [`Mesh::max_step`], the
//! variables of every node are q, v = q̇ and the joints' activations
//! a ∈ [−1, 1]; with h_k = t_{k+1} − t_k the defects
//!
//! q_{k+1} − q_k − h_k/2·(v_k + v_{k+1}) = 0,
//! v_{k+1} − v_k − h_k/2·(q̈_k + q̈_{k+1}) = 0
//!
//! hold, q̈ the generated forward dynamics under the joint moments of the
//! torque generators (the simulation's law with the switch between
//! extensors and flexors at a = 0 smoothed,
//! [`crate::strength::JointStrength::acting_smooth`]) and the loads of the surface's smoothed columns
//! ([`Surface::column_smooth`], [`Surface::friction_smooth`]).
//!
//! On a surface with a plastic bed (`paper-b`, `paper-c`) the bed is the
//! regularised slider of [`Surface::column_bed_smooth`] ([`SmoothBed`]: a
//! spring in series with a smooth plastic slider, strength-and-mats.md
//! §2): each node carries, after its activations, the set p_c of every
//! surface contact c, the column's force is the smoothed elastic force of
//! the compression δ − p_c, and the sets obey their own trapezoidal
//! defects
//!
//! p_{k+1} − p_k − h_k/2·(ṗ_k + ṗ_{k+1}) = 0, ṗ = softplus((F − R)/ε)/η,
//!
//! with p_0 = 0 at touchdown; R is the paper's eq. (5) from the touchdown
//! speed (eq. 1) through the elastic phase (eq. 3), a constant of the
//! landing ([`Surface::smooth_bed`]). p ≥ 0 is no bound of the problem:
//! it follows from p_0 = 0, ṗ > 0 and the defects. A bed has no thickness
//! bound ([`Surface::thickness`] is `None`): the set takes what the elastic
//! layer cannot. The
//! objective is the peak bound s (body weights): the total vertical force
//! ≤ s at every node and at every interval's midpoint, whose state is the
//! cubic Hermite interpolant of the nodes' (q, v, q̈) (Kelly 2017, §4.4),
//! and of the sets' (p, ṗ) on a bed, so that the peak cannot hide between
//! the nodes (given the defect, p's Hermite midpoint is
//! p_k + h/8·(3ṗ_k + ṗ_{k+1}), between p_k and p_{k+1} since ṗ > 0, the
//! trapezoid's own quadratic interpolant; a linear midpoint of p would
//! shift the compression δ − p at a flowing midpoint by the Hermite term
//! of δ that p no longer follows). The joints stay in
//! their anatomical ranges at every node and, on a surface of finite
//! thickness, the contacts above its bottom; the touchdown is
//! [`crate::simulate::Landing::touchdown`]'s (the lowest contact of the
//! warm start on the surface, the others not below it, the centre of mass
//! falling at √(2gh), the joints' flexions and rates within the strength
//! file's touchdown ranges); at T the body is at rest by the shooting's
//! criterion (kinetic energy ≤ 1 % of the fall's, at least 1 J) with its
//! centre of mass between the rearmost and foremost surface contacts.
//!
//! Derivatives: the constraint Jacobian is sparse by construction (a
//! node's q̈ and ṗ depend on that node's variables only). Each inner node's
//! block comes from the chain rule on the generated equations: q̈'s rows
//! from the generated residual Jacobian ∂r/∂(q, q̇, q̈, τ, loads) (so
//! M·dq̈ = −∂r/∂(q, q̇, τ, loads)·d(…), solved by Cholesky), the contact
//! law and friction in closed form ([`Surface::column_smooth_d`],
//! [`Surface::friction_smooth_d`]), the contact points' Jacobian J from the
//! generated `contact_jacobians`; on a bed the slider in closed form too
//! ([`Surface::column_bed_smooth_d`]: ∂F/∂p = −∂F/∂δ, and the set's rate
//! dṗ = σ((F − R)/ε)/(η·ε)·dF, σ the logistic); central differences
//! remain only for the torque generators (scalar functions of a, ψ, ψ̇) and
//! for ∂(J·q̇)/∂q, which is J's derivative along q̇ (the points' second
//! derivatives are symmetric): one difference of J, not one per
//! coordinate. No evaluation allocates but for its result. The two
//! end nodes, whose centre of mass, energy and momentum are constrained
//! too, take central differences of the node's evaluation. The midpoints'
//! force gradient is the closed-form contact law through the same
//! Jacobians. The Hessian of the Lagrangian is block-tridiagonal (the
//! midpoints couple neighbouring nodes) and comes from the chain rule
//! through the nodes' outputs: every constraint is linear in its nodes'
//! outputs but the midpoints' force, so the Hessian is each node's
//! outputs' Hessians weighted by what the multipliers put on them (central
//! differences of the exact node Jacobian; at the inner nodes none in the
//! base's x nor in the activations: `Core::activation_block`) plus, per interval,
//! λ·Aᵀ·∇²F·A (A the Hermite midpoint's Jacobian over both nodes, ∇²F by
//! central differences of the closed-form force gradient: a
//! finite-difference gradient there, multiplied by h/8 times a stiff q̈,
//! had put 20 % errors into the coupling blocks). Tests check the node
//! blocks, the Jacobian and the Hessian against central differences.
//! ripopt's L-BFGS ([`Settings::exact_hessian`] false) stalled on this
//! problem (dual infeasibility stuck near 1 after hundreds of iterations,
//! ending in "numerical difficulties").
//!
//! On a bed the node blocks grow by the sets (nz = 2n + n_j + n_c instead
//! of 2n + n_j), the midpoint state by p_mid (2n + n_c: A gains its rows,
//! the weights the midpoints' first-order dependence on ṗ), the
//! block-tridiagonal pattern unchanged; the Hessian's differences take a
//! smaller step there (`BED_HESSIAN_STEP`, 10⁻⁶: the slider is sharp in the
//! depth).
//!
//! The collocated trajectory is then re-integrated by RK4 on fine steps
//! under its activations (linear between the nodes), on the same
//! smoothed contact and bed (the sets states beside q and q̇, the step
//! below the slider's relaxation time), twice: restarted from every
//! node's state over its interval (what the mesh misses within one
//! interval), and open loop from the touchdown state (which also drifts:
//! a balancing body is unstable without feedback). Both peaks are
//! compared with the collocated one.
//!
//! Where the restarted re-integration peaks more than
//! [`REINTEGRATION_TOLERANCE`] above the collocated peak, the mesh is
//! refined (with Ipopt; [`Solver::mesh_rounds`]): every interval whose
//! re-integrated force exceeds what its nodes and midpoint see by more than
//! [`MESH_TOLERANCE`] of the peak is split into √(excess / tolerance)
//! equal pieces (2 to 4; the trapezoid's error falls with h²), the new
//! nodes interpolated from the solution (cubic Hermite in q, v and the
//! sets, linear in the activations), and the problem solved again from
//! there, up to [`MESH_ROUNDS`] times (Betts 2010, §4.7, refines by the
//! local error of the discretised dynamics; here the error that matters
//! is the peak's). The optimiser can put force where the mesh is coarse
//! (on the rigid floor the heel pads' stiff mode), so a refinement can
//! move the hidden force to another interval: hence the rounds.

use crate::models::Model;
use crate::predict::{Problem, DURATION};
use crate::simulate::{surface_contacts, SimulateError, Simulation};
use crate::surface::{SmoothBed, Surface};
use rayon::prelude::*;
use ripopt::{NlpProblem, SolveStatus, SolverOptions};
use std::cell::RefCell;

/// The mesh step over the impact (s).
pub const FINE_STEP: f64 = 0.5e-3;
/// How long the impact's fine steps last (s).
pub const FINE_SPAN: f64 = 0.02;
/// The growth factor of the steps after the impact.
pub const GROWTH: f64 = 1.15;
/// The largest mesh step (s).
pub const MAX_STEP: f64 = 0.015;
/// The largest step of the mesh a refinement starts from
/// ([`Mesh::REFINED_START`]; s).
pub const REFINED_START_STEP: f64 = 0.03;
/// The solver's convergence tolerance (its scaled KKT error).
pub const TOLERANCE: f64 = 1e-6;
/// The solver's iteration limit.
pub const MAX_ITERATIONS: usize = 1500;
/// The solver's wall-clock limit (s).
pub const MAX_SECONDS: f64 = 300.0;
/// The solver's initial barrier parameter: ripopt's. Ipopt documents
/// `mu_init` as used by its monotone strategy only, and under its adaptive
/// one (ours) it is inert: the re-solves of refined meshes took the same
/// iterations at 10⁻³, 10⁻⁵ and 10⁻⁷ (competition 0.32 m: 139; rigid
/// 0.72 m: 870). Tried for those re-solves and not kept (competition
/// 0.32 m, whose re-solve takes 139 iterations from the interpolated
/// solution): Ipopt's `bound_mult_init_method` "mu-based" (bound
/// multipliers μ/slack) 139 at μ = 10⁻⁶ and 199 at 10⁻⁸ (the floor from
/// 0.72 m: 286 and a further refinement's 163, and 267, against 870); the
/// coarser solution's multipliers carried to the refined mesh
/// (`warm_start_init_point`; the defects' λ/m per piece, the new nodes'
/// zero) 215 (the floor from 0.72 m: 550 over two refinements against
/// 870 over one), 150 with the multipliers lifted to 10⁻⁵, 235 and 305 with
/// the monotone barrier from μ = 10⁻⁶ and 10⁻⁸; the monotone barrier from
/// 10⁻⁶ without them 152. The re-solve's iterations are the new mesh's,
/// not its start's.
pub const MU_INIT: f64 = 1e-3;
/// The span of the open-loop re-integration after the solve (s); the
/// restarted one covers the whole landing.
pub const REINTEGRATION_SPAN: f64 = 0.3;
/// The re-integration's relative peak difference above which `predict`
/// warns that the collocated peak is approximate.
pub const REINTEGRATION_TOLERANCE: f64 = 0.05;
/// The RK4 step of the re-integration (s).
pub const REINTEGRATION_STEP: f64 = 2.0e-5;
/// At most this many mesh refinements after the first solve, with Ipopt
/// ([`Settings::mesh_rounds`], [`Solver::mesh_rounds`]).
pub const MESH_ROUNDS: usize = 3;
/// An interval is split when the largest force of its restarted
/// re-integration exceeds the collocated force at its nodes and midpoint by
/// more than this fraction of the collocated peak
/// ([`Settings::mesh_tolerance`]).
pub const MESH_TOLERANCE: f64 = 0.02;
/// The central finite-difference step of the end nodes' blocks of the
/// Jacobian and of the checks' references (relative, at least absolute:
/// h = step·max(|z|, 1)).
pub const FD_STEP: f64 = 1e-6;
/// The central-difference step of the Hessian's columns (relative).
const HESSIAN_STEP: f64 = 3e-6;
/// The same on a plastic bed: the regularised slider's force width ε over
/// the stiff bottom (about 3·10⁻⁵ m of depth on paper-b) is sharper than
/// the bed-less column's, and [`HESSIAN_STEP`]'s truncation put 1.5·10⁻⁵
/// of the largest entry into paper-b's Hessian (2.5·10⁻⁷ at this step).
const BED_HESSIAN_STEP: f64 = 1e-6;
/// The scale of the velocity defects (m/s²): they are divided by h_k and by
/// this, so that a defect of 1 is an acceleration error of about g.
pub const ACC_SCALE: f64 = 10.0;
/// The largest violation of any constraint (unscaled, as the NLP states
/// it: a q defect over h_k in m/s or rad/s, a q̇ defect over h_k·[`ACC_SCALE`])
/// that a converged solve may leave (Ipopt's and ripopt's
/// `constr_viol_tol`, their default, set explicitly): the scaled KKT
/// error [`TOLERANCE`] alone would let a stiff row, which Ipopt's
/// gradient-based scaling shrinks, keep more.
pub const CONSTRAINT_TOLERANCE: f64 = 1e-4;
/// The second difference's step in an activation for τ_j''(a) (the
/// smoothed switch's width is [`crate::strength::SMOOTH_ACTIVATION`],
/// 0.02: a truncation of (h/0.02)²/12 ≈ 2·10⁻⁶ of it, a rounding of about
/// 10⁻⁷ of its peak).
const ACTIVATION_STEP: f64 = 1e-4;

/// A graded mesh: [`Mesh::fine_step`] until [`Mesh::fine_span`], then
/// steps growing by [`Mesh::growth`] up to [`Mesh::max_step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mesh {
    pub fine_step: f64,
    pub fine_span: f64,
    pub growth: f64,
    pub max_step: f64,
}

impl Mesh {
    /// The default mesh ([`FINE_STEP`], [`FINE_SPAN`], [`GROWTH`], [`MAX_STEP`]).
    pub const DEFAULT: Mesh = Mesh {
        fine_step: FINE_STEP,
        fine_span: FINE_SPAN,
        growth: GROWTH,
        max_step: MAX_STEP,
    };
    /// The mesh the refinements start from ([`Solver::mesh`]): the default
    /// one with steps up to [`REFINED_START_STEP`] (95 intervals instead
    /// of 123), its coarse steps refined where the re-integration finds
    /// force between the nodes. With Ipopt on seven rows (floor 0.32,
    /// 0.72, 1.28 m; competition 0.32, 0.72, 1.28 m; paper-c 0.32 m) it
    /// took 12.6–28.0 s instead of 17.4–46.9 s (the restarted
    /// re-integration then checked through 0.3 s), its peaks within 0.6 %
    /// of the default mesh's but on the floor from 1.28 m (8.73 against
    /// 8.33 BW: another local optimum).
    pub const REFINED_START: Mesh = Mesh {
        max_step: REFINED_START_STEP,
        ..Mesh::DEFAULT
    };

    /// The node times over [0, `duration`].
    pub fn times(&self, duration: f64) -> Vec<f64> {
        let mut t = vec![0.0];
        let mut h = self.fine_step;
        let mut now = 0.0;
        while now < duration - 1e-12 {
            if now >= self.fine_span - 1e-12 {
                h = (h * self.growth).min(self.max_step);
            }
            now = (now + h).min(duration);
            t.push(now);
        }
        // A last step under a third of the one before: the two share
        // their span.
        let k = t.len();
        if k >= 3 && t[k - 1] - t[k - 2] < (t[k - 2] - t[k - 3]) / 3.0 {
            t[k - 2] = 0.5 * (t[k - 3] + t[k - 1]);
        }
        t
    }
}

/// The refinement's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub mesh: Mesh,
    pub tolerance: f64,
    pub max_iterations: usize,
    /// ripopt's print level (0: silent).
    pub print_level: u8,
    /// The Hessian of the Lagrangian by the chain rule through the nodes'
    /// outputs (block-tridiagonal, see the module's derivatives); without,
    /// by ripopt's L-BFGS.
    pub exact_hessian: bool,
    /// The initial barrier parameter ([`MU_INIT`]).
    pub mu_init: f64,
    /// ripopt's adaptive barrier strategy (else monotone).
    pub adaptive_mu: bool,
    /// The solver's wall-clock limit (s; 0: none).
    pub max_seconds: f64,
    /// The central-difference step ([`FD_STEP`]) of the end nodes' blocks
    /// and of the Jacobian and Hessian checks' references. The regularised bed is
    /// sharp in the depth (its force width ε over the stiff bottom's K_b,
    /// about 3·10⁻⁵ m on paper-b from 0.72 m): the default step's
    /// truncation error there is about 10⁻³ of the largest entry, and
    /// falls with the step's square.
    pub jacobian_step: f64,
    /// The interior-point solver.
    pub solver: Solver,
    /// How many times the mesh may be refined where the restarted
    /// re-integration finds force the collocation does not see (0: the
    /// graded mesh only).
    pub mesh_rounds: usize,
    /// The hidden force (fraction of the collocated peak) above which an
    /// interval is split.
    pub mesh_tolerance: f64,
    /// Ipopt stops a solve whose primal infeasibility stayed above
    /// `.1` for `.0` iterations in a row ([`STALL_ITERATIONS`],
    /// [`STALL_INFEASIBILITY`]; `None`: never; ripopt has no such rule).
    pub stall: Option<(usize, f64)>,
}

/// How many iterations in a row a collocation solve may stay above
/// [`STALL_INFEASIBILITY`] before Ipopt is stopped (status
/// `Infeasibility_Stalled`). In the Ipopt logs of two sweeps and a single
/// `predict` (every iteration printed; `predict --sweep --method
/// collocation` on paper-b and on the competition mat, 38,040 iterations
/// in 36 solves), none of the 19 solves that converged had more than 94
/// iterations in a row above it, while 11 of the 17 starts that failed
/// (15 at the 1500-iteration limit) spent over 490 there, most of them
/// from their start (the stiff contact's defects at 10²–10⁵): the rule
/// would have stopped those 11 after 400–631 iterations, 10,769
/// iterations (about 18 min) that the sweep's next start can use
/// instead. (At 10 instead of 100, one converged solve had 253
/// iterations in a row above it: too close.) The logs print the unscaled
/// violation of the constraints; the rule sees what Ipopt 3.11's
/// intermediate callback gets, the infeasibility of its scaled problem
/// with the inequalities' slacks, which can differ from it either way
/// (rows scaled down by their gradients, an inequality's slack residual
/// in place of its bound's violation): the logs are the evidence for the
/// thresholds; the release tests (a start stopped at 955 iterations that
/// ran to its limit without the rule) and the paper-b sweep in the README
/// check the rule as built.
pub const STALL_ITERATIONS: usize = 400;
/// The primal infeasibility (the largest constraint violation, of Ipopt's
/// scaled problem) of [`STALL_ITERATIONS`].
pub const STALL_INFEASIBILITY: f64 = 100.0;

/// The interior-point solver of the collocation (the default: Ipopt in a
/// build with the `ipopt` feature, else ripopt).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// ripopt (pure Rust, in every build).
    Ripopt,
    /// Ipopt through its C interface with its own sparse LDLᵀ (MUMPS), about 4× faster here;
    /// needs a build with `--features ipopt`, which links the system library libipopt.
    Ipopt,
}

/// Where the collocation started.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum WarmStart {
    /// The shooting search's optimum.
    Shooting,
    /// The search's nominal landing (`predict` starts from it first when
    /// the shooting optimum is infeasible, after it when the optimum's
    /// collocation fails: `predict::collocate`).
    Nominal,
    /// The collocated landing of the sweep's row below on the same surface
    /// (a continuation in the drop height: `predict --sweep --method
    /// collocation` starts there first).
    Below,
    /// The landing of a higher row on the same surface (the sweep's way
    /// down, for a row infeasible or harder than a feasible row above it:
    /// `predict::collocate_from_above`).
    Above,
}

impl Default for Solver {
    fn default() -> Solver {
        if cfg!(feature = "ipopt") {
            Solver::Ipopt
        } else {
            Solver::Ripopt
        }
    }
}

impl WarmStart {
    /// Its name in the JSON (its serde name) and the sweep's table.
    pub fn name(self) -> &'static str {
        match self {
            WarmStart::Shooting => "shooting",
            WarmStart::Nominal => "nominal",
            WarmStart::Below => "below",
            WarmStart::Above => "above",
        }
    }
}

impl Solver {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Solver::Ripopt => "ripopt",
            Solver::Ipopt => "ipopt",
        }
    }
    /// The mesh refinements it makes by default: [`MESH_ROUNDS`] with
    /// Ipopt, none with ripopt, whose solves take minutes each (a
    /// refinement would run into the wall-clock limit).
    pub fn mesh_rounds(self) -> usize {
        match self {
            Solver::Ripopt => 0,
            Solver::Ipopt => MESH_ROUNDS,
        }
    }
    /// The mesh it starts from by default: [`Mesh::REFINED_START`] where it
    /// refines, else [`Mesh::DEFAULT`].
    pub fn mesh(self) -> Mesh {
        if self.mesh_rounds() > 0 {
            Mesh::REFINED_START
        } else {
            Mesh::DEFAULT
        }
    }
    /// Whether this build can run it.
    pub fn available(self) -> bool {
        self == Solver::Ripopt || cfg!(feature = "ipopt")
    }
}

impl Default for Settings {
    /// [`Settings::for_solver`] of the build's default solver.
    fn default() -> Settings {
        Settings::for_solver(Solver::default())
    }
}

impl Settings {
    /// The defaults for `solver`: its mesh ([`Solver::mesh`]) and its
    /// refinements ([`Solver::mesh_rounds`]).
    pub fn for_solver(solver: Solver) -> Settings {
        Settings {
            mesh: solver.mesh(),
            tolerance: TOLERANCE,
            max_iterations: MAX_ITERATIONS,
            print_level: 0,
            exact_hessian: true,
            mu_init: MU_INIT,
            adaptive_mu: true,
            max_seconds: MAX_SECONDS,
            jacobian_step: FD_STEP,
            solver,
            mesh_rounds: solver.mesh_rounds(),
            mesh_tolerance: MESH_TOLERANCE,
            stall: Some((STALL_ITERATIONS, STALL_INFEASIBILITY)),
        }
    }
}

/// Why a landing cannot be refined (the shooting result then stands).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CollocationError {
    #[error("the warm start has no recorded samples (simulate it with record: true)")]
    NoSamples,
    #[error("the dynamics cannot be evaluated at the warm start (a singular configuration)")]
    Evaluation,
    #[error("{0}")]
    Simulate(#[from] SimulateError),
    #[error("this build has no Ipopt: build with `cargo build --release --features ipopt`, which links the system library libipopt (Debian: apt-get install coinor-libipopt-dev)")]
    NoIpopt,
}

/// One node of the collocated landing.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Node {
    pub t_s: f64,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// Activation a ∈ [−1, 1] per joint (extensors > 0).
    pub activation: Vec<f64>,
    /// Joint moments (N·m), active and passive, in the model's joint order.
    pub moments_nm: Vec<f64>,
    /// The strength available to the acting muscles per joint (N·m): the
    /// smoothed generators' τ_max at the node ([`JointStrength::acting_smooth`](crate::strength::JointStrength::acting_smooth)).
    pub strength_nm: Vec<f64>,
    /// Vertical force of each surface contact (N).
    pub grf_y_n: Vec<f64>,
    /// Friction of each surface contact (N).
    pub grf_x_n: Vec<f64>,
    /// Depth of each surface contact below the undeformed surface (m).
    pub depth_m: Vec<f64>,
    /// The bed's set p under each surface contact (m; empty without a bed).
    pub set_m: Vec<f64>,
}

/// The collocated landing.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Collocation {
    /// The solver that ran.
    pub solver: Solver,
    /// The warm start: the shooting optimum ([`refine_with`]'s) unless its
    /// caller says otherwise.
    pub warm_start: WarmStart,
    /// The solver's status (ripopt: `Optimal`, `Acceptable`,
    /// `MaxIterations`, …; Ipopt: `Solve_Succeeded`, …).
    pub status: String,
    /// Whether the status is `Optimal` or `Acceptable`.
    pub converged: bool,
    pub iterations: usize,
    /// Wall time of all the solves and of the re-integrations between
    /// them (s).
    pub solve_time_s: f64,
    /// The mesh's intervals at the end, on the graded mesh before any
    /// refinement, and the refinements made.
    pub intervals: usize,
    pub graded_intervals: usize,
    pub mesh_refinements: usize,
    /// Why the last refinement's solve was not kept (its status), if one
    /// failed: the landing is then the coarser mesh's.
    pub refinement_failed: Option<String>,
    /// The peak bound s at the solution (BW and N).
    pub peak_bound_bw: f64,
    pub peak_bound_n: f64,
    /// The largest total vertical force over the nodes and the midpoints
    /// (N) and its time (s).
    pub max_vertical_grf_n: f64,
    pub max_vertical_grf_bw: f64,
    pub time_to_peak_s: f64,
    /// ripopt's final primal infeasibility, dual infeasibility and
    /// complementarity, and their maximum.
    pub primal_infeasibility: f64,
    pub dual_infeasibility: f64,
    pub complementarity: f64,
    pub kkt_residual: f64,
    /// The largest trapezoidal defect, unscaled (rad, m; rad/s, m/s).
    pub max_defect: f64,
    /// The warm start's own peak (BW): the shooting optimum's or the
    /// nominal landing's as simulated (the exact contact); from the row
    /// below ([`WarmStart::Below`]) that row's collocated peak, at its own
    /// lower height; from a row above ([`WarmStart::Above`]) that row's
    /// peak, at its higher height.
    pub shooting_peak_bw: f64,
    /// The warm start's peak (BW) on the smoothed contact, at the nodes
    /// and midpoints of the mesh.
    pub warm_smooth_peak_bw: f64,
    /// Whether the refinement converged below the warm start's own peak
    /// (`shooting_peak_bw`; from the row below a higher fall's peak seldom
    /// is).
    pub improved: bool,
    /// The largest |a| (≤ 1: within strength).
    pub strength_utilization_max: f64,
    /// The kinetic energy at T (J).
    pub final_kinetic_j: f64,
    /// The peak (N) of the open-loop re-integration from touchdown over
    /// [`REINTEGRATION_SPAN`], and its difference from the collocated peak
    /// over the same span, over that peak (the replay's drift included).
    pub reintegrated_peak_n: f64,
    pub reintegration_mismatch: f64,
    /// The same with the re-integration restarted from every node's
    /// state over its interval, over the whole landing, against the
    /// collocated peak: what the mesh misses within one interval.
    pub restarted_peak_n: f64,
    /// The mesh interval [t_k, t_k+1] (s) in which the restarted
    /// re-integration peaks: where a finer mesh or more peak-bound points
    /// would go ([0, 0] when no interval could be integrated).
    pub restarted_peak_interval_s: [f64; 2],
    pub interval_mismatch: f64,
    /// The regularised bed's resistance R (N, whole footprint; `None`
    /// without a bed) and the largest set at T (m).
    pub bed_resistance_n: Option<f64>,
    pub max_set_m: f64,
    /// The trajectory (not printed: `predict --json` shows it as its history).
    #[serde(skip)]
    pub nodes: Vec<Node>,
}

impl Collocation {
    /// The collocated landing as a [`Simulation`] of model `m` with the
    /// joints' generators `strength`, one sample per node (for the
    /// histories and plots that [`crate::simulate`] landings feed): the
    /// peak over the nodes and midpoints, the centre of pressure from the
    /// contacts' forces, the flexion angles from the generators.
    pub fn simulation(
        &self,
        m: &'static Model,
        strength: &[crate::strength::JointStrength],
    ) -> Simulation {
        let points: Vec<usize> = crate::simulate::surface_points(m).collect();
        let mut pos = vec![0.0; 2 * m.contacts.len()];
        let mut psi = vec![0.0; strength.len()];
        let mut psid = vec![0.0; strength.len()];
        let samples: Vec<crate::simulate::Sample> = self
            .nodes
            .iter()
            .map(|x| {
                let fy: f64 = x.grf_y_n.iter().sum();
                let cop = (fy > 0.0 && m.contact_positions(&x.q, &mut pos).is_ok()).then(|| {
                    points
                        .iter()
                        .zip(&x.grf_y_n)
                        .map(|(&k, f)| f * pos[2 * k])
                        .sum::<f64>()
                        / fy
                });
                let angles = m.joint_angles_of(&x.q, &mut psi).is_ok()
                    && m.joint_angles_of(&x.qd, &mut psid).is_ok();
                crate::simulate::Sample {
                    t_s: x.t_s,
                    q: x.q.clone(),
                    qd: x.qd.clone(),
                    activation: x.activation.clone(),
                    grf_y_n: x.grf_y_n.clone(),
                    grf_x_n: x.grf_x_n.clone(),
                    cop_m: cop,
                    compression_m: x.depth_m.iter().copied().fold(0.0, f64::max),
                    moments_nm: x.moments_nm.clone(),
                    utilization: x.activation.iter().map(|a| a.abs().min(1.0)).collect(),
                    strength_nm: x.strength_nm.clone(),
                    flexion_rad: (strength.iter().enumerate())
                        .map(|(j, g)| {
                            if angles {
                                g.flexion(psi[j], psid[j]).0
                            } else {
                                f64::NAN
                            }
                        })
                        .collect(),
                }
            })
            .collect();
        Simulation {
            contacts: points.iter().map(|&k| m.contacts[k].to_string()).collect(),
            peak_vertical_grf_n: self.max_vertical_grf_n,
            time_to_peak_s: self.time_to_peak_s,
            aborted: false,
            max_compression_m: samples.iter().map(|s| s.compression_m).fold(0.0, f64::max),
            range_violation_rad: 0.0,
            bottoming_m: 0.0,
            final_kinetic_j: self.final_kinetic_j,
            final_balance_m: 0.0,
            completed: true,
            simulated_s: samples.last().map_or(0.0, |s| s.t_s),
            steps: samples.len(),
            samples,
        }
    }
}

/// A column's normal force (N), its derivatives over the depth (N/m) and
/// the depth rate (N·s/m), and on a bed the set's rate ṗ (m/s) with dṗ/dF
/// (∂F/∂p = −∂F/∂δ).
struct Column {
    force: f64,
    d_depth: f64,
    d_rate: f64,
    bed: Option<(f64, f64)>,
}

/// The buffers of one evaluation.
struct Buf {
    /// The generated `landing_state`: positions, velocities, centre of
    /// mass, momentum (see [`Model::landing_state`]).
    state: Vec<f64>,
    pos: Vec<f64>,
    vel: Vec<f64>,
    psi: Vec<f64>,
    psid: Vec<f64>,
    loads: Vec<f64>,
    tau: Vec<f64>,
    /// The strength available to each joint's acting muscles (N·m).
    avail: Vec<f64>,
    acc: Vec<f64>,
    fy: Vec<f64>,
    fx: Vec<f64>,
    /// The set's rate ṗ of each surface contact (m/s; 0 without a bed).
    flow: Vec<f64>,
    /// The node Jacobian's intermediate arrays ([`Core::block_exact`]),
    /// sized once per buffer so that no evaluation allocates.
    scratch: Scratch,
}

/// [`Core::block_exact`]'s and [`Core::force_gradient`]'s working arrays
/// (row-major; n coordinates, nz node variables, nq = 2 × the model's
/// contact points, nl loads, nj joints, nb sets), zeroed where an
/// evaluation relies on zeros.
struct Scratch {
    /// ∂(x, y)/∂q of every contact point (nq × n), and at q ± h·q̇
    /// ([`Core::contact_jacobians`]).
    jc: Vec<f64>,
    jp: Vec<f64>,
    jm: Vec<f64>,
    /// ∂(J·q̇)/∂q (nq × n).
    kc: Vec<f64>,
    /// q ± h·q̇ (n).
    qq: Vec<f64>,
    /// d(loads)/dz (nl × nz), d(total vertical force)/dz (nz), dṗ/dz
    /// (nb × nz), dτ/dz (nj × nz).
    lz: Vec<f64>,
    fz: Vec<f64>,
    pz: Vec<f64>,
    tz: Vec<f64>,
    /// The generated residual Jacobian's values, and dense (n × (3n + nj +
    /// nl)).
    rj: Vec<f64>,
    rd: Vec<f64>,
    /// dq̈/dz (n × nz) and the mass matrix (n × n).
    x: Vec<f64>,
    mm: Vec<f64>,
}

impl Scratch {
    /// The arrays sized for `core`'s model and node variables.
    fn new(core: &Core) -> Scratch {
        let (n, nz, nj) = (core.n, core.nz, core.nj);
        let (nq, nl) = (2 * core.m.contacts.len(), core.m.loads.len());
        let nr = 3 * n + nj + nl;
        Scratch {
            jc: vec![0.0; nq * n],
            jp: vec![0.0; nq * n],
            jm: vec![0.0; nq * n],
            kc: vec![0.0; nq * n],
            qq: vec![0.0; n],
            lz: vec![0.0; nl * nz],
            fz: vec![0.0; nz],
            pz: vec![0.0; core.nb * nz],
            tz: vec![0.0; nj * nz],
            rj: vec![0.0; core.m.residual_jacobian_rows.len()],
            rd: vec![0.0; n * nr],
            x: vec![0.0; n * nz],
            mm: vec![0.0; n * n],
        }
    }
}

/// Every node's outputs at `x`, and whether all could be evaluated.
#[derive(Default)]
struct Values {
    x: Vec<f64>,
    outs: Vec<Vec<f64>>,
    ok: bool,
}

/// Every node's output Jacobian and every midpoint's force gradient at `x`.
#[derive(Default)]
struct Derivatives {
    x: Vec<f64>,
    blocks: Vec<Vec<f64>>,
    mids: Vec<Vec<f64>>,
    ok: bool,
}

/// How a constraint row depends on the nodes' outputs (the Hessian's
/// view of [`Nlp::walk`]): linearly, `coef` times output `output` of node
/// `node`, or as the vertical force at the Hermite midpoint of interval
/// `k` (a function of both nodes' q, v and q̈, and on a bed of their sets
/// p and rates ṗ).
#[derive(Clone, Copy, Debug)]
enum Dep {
    Out(usize, usize, f64),
    Mid(usize),
}

/// The collocation problem: what it is, without the caches of its
/// evaluations (so that threads can share it).
#[derive(Clone)]
struct Core<'a> {
    m: &'static Model,
    surface: &'a Surface,
    strength: &'a [crate::strength::JointStrength],
    joints: &'a [crate::strength::spec::Joint],
    /// (contact index, loads offset) of the surface contacts.
    contacts: Vec<(usize, usize)>,
    share: f64,
    weight: f64,
    times: Vec<f64>,
    n: usize,
    nj: usize,
    /// The regularised bed, and the number of sets per node (the surface
    /// contacts with a bed, 0 without).
    bed: Option<SmoothBed>,
    nb: usize,
    /// A node's variables: q, v, a, p (2n + nj + nb).
    nz: usize,
    /// The surface contact on the surface at touchdown.
    lowest: usize,
    /// The rearmost and foremost surface contacts (indices into `contacts`).
    rear: usize,
    fore: usize,
    /// x of the base at touchdown (fixed: the surface is uniform in x).
    x0: f64,
    fall_speed: f64,
    /// The fall's energy (J, ≥ 1), the scale of the rest condition.
    fall: f64,
    rest: f64,
    x_init: Vec<f64>,
    /// The central-difference step ([`Settings::jacobian_step`]).
    fd_step: f64,
    /// The Hessian's central-difference step ([`HESSIAN_STEP`], on a bed
    /// [`BED_HESSIAN_STEP`]).
    hessian_step: f64,
    /// The joint angles' linear map ψ = P·q (nj × n, row-major).
    jmap: Vec<f64>,
}

/// The collocation problem with the buffers and caches of its evaluations
/// (one thread's: the parallel parts take their own [`Buf`]).
struct Nlp<'a> {
    core: Core<'a>,
    buf: RefCell<Buf>,
    values: RefCell<Values>,
    jac: RefCell<Derivatives>,
}

impl<'a> Nlp<'a> {
    /// The problem `core` with empty caches.
    fn new(core: Core<'a>) -> Nlp<'a> {
        Nlp {
            buf: RefCell::new(core.buf()),
            values: RefCell::new(Values::default()),
            jac: RefCell::new(Derivatives::default()),
            core,
        }
    }
}

impl<'a> std::ops::Deref for Nlp<'a> {
    type Target = Core<'a>;
    fn deref(&self) -> &Core<'a> {
        &self.core
    }
}

impl Core<'_> {
    /// The buffers of one evaluation, sized for this problem.
    fn buf(&self) -> Buf {
        let (n, nj, nc, nl) = (self.n, self.nj, self.contacts.len(), self.m.contacts.len());
        Buf {
            state: vec![0.0; 4 * nl + 5],
            pos: vec![0.0; 2 * nl],
            vel: vec![0.0; 2 * nl],
            psi: vec![0.0; nj],
            psid: vec![0.0; nj],
            loads: vec![0.0; self.m.loads.len()],
            tau: vec![0.0; nj],
            avail: vec![0.0; nj],
            acc: vec![0.0; n],
            fy: vec![0.0; nc],
            fx: vec![0.0; nc],
            flow: vec![0.0; nc],
            scratch: Scratch::new(self),
        }
    }
    fn nodes(&self) -> usize {
        self.times.len()
    }
    fn s_index(&self) -> usize {
        self.nodes() * self.nz
    }
    /// Offsets in a node's outputs: q̈ (n), F/W, each contact's depth,
    /// each contact's x, the flexions, the flexion rates, the sets' rates
    /// ṗ (nb), x of the centre of mass, T/E_fall, p_x/M, p_y/M.
    fn o_force(&self) -> usize {
        self.n
    }
    fn o_depth(&self) -> usize {
        self.n + 1
    }
    fn o_x(&self) -> usize {
        self.o_depth() + self.contacts.len()
    }
    fn o_flex(&self) -> usize {
        self.o_x() + self.contacts.len()
    }
    fn o_rate(&self) -> usize {
        self.o_flex() + self.nj
    }
    fn o_flow(&self) -> usize {
        self.o_rate() + self.nj
    }
    fn o_com(&self) -> usize {
        self.o_flow() + self.nb
    }
    /// The offset of the sets p in a node's variables.
    fn z_set(&self) -> usize {
        2 * self.n + self.nj
    }
    /// A node's activations among its variables.
    fn activations(&self) -> std::ops::Range<usize> {
        2 * self.n..self.z_set()
    }
    /// The base's x among a node's variables (the base's x and y are
    /// q's last two coordinates).
    fn base_x(&self) -> usize {
        self.n - 2
    }
    /// The columns of a node's variables the contact forces depend on:
    /// q, v and the sets.
    fn contact_columns(&self) -> impl Iterator<Item = usize> {
        (0..2 * self.n).chain(self.z_set()..self.nz)
    }
    fn o_ke(&self) -> usize {
        self.o_com() + 1
    }
    fn o_p(&self) -> usize {
        self.o_ke() + 1
    }
    fn n_out(&self) -> usize {
        self.o_p() + 2
    }

    /// The contact forces at (q, v) and the bed's sets `p` (empty without
    /// a bed) into `b` (positions, velocities, fy, fx, loads, the sets'
    /// rates); the total vertical force (N).
    fn contact(&self, q: &[f64], v: &[f64], p: &[f64], b: &mut Buf) -> Option<f64> {
        self.m.landing_state(q, v, &mut b.state).ok()?;
        let nc = b.pos.len();
        b.pos.copy_from_slice(&b.state[..nc]);
        b.vel.copy_from_slice(&b.state[nc..2 * nc]);
        b.loads.fill(0.0);
        let mut total = 0.0;
        for (k, &(c, off)) in self.contacts.iter().enumerate() {
            let y = 2 * c + 1;
            let col = self.column(k, -b.pos[y], -b.vel[y], p);
            let f = col.force;
            b.flow[k] = col.bed.map_or(0.0, |(flow, _)| flow);
            let fx = self.surface.friction_smooth(self.share, f, b.vel[2 * c]);
            b.loads[off] = fx;
            b.loads[off + 1] = f;
            b.fy[k] = f;
            b.fx[k] = fx;
            total += f;
        }
        Some(total)
    }

    /// Surface contact `k`'s column at the depth `depth` (m) and its rate
    /// (m/s), on a bed at its set in `p` ([`Surface::column_bed_smooth_d`]),
    /// else the bed-less [`Surface::column_smooth_d`].
    fn column(&self, k: usize, depth: f64, rate: f64, p: &[f64]) -> Column {
        match (&self.bed, p.get(k)) {
            (Some(bed), Some(&set)) => {
                let (force, d_depth, d_rate, flow, d_flow) = self
                    .surface
                    .column_bed_smooth_d(bed, self.share, depth, rate, set);
                Column {
                    force,
                    d_depth,
                    d_rate,
                    bed: Some((flow, d_flow)),
                }
            }
            _ => {
                let (force, d_depth, d_rate) =
                    self.surface.column_smooth_d(self.share, depth, rate);
                Column {
                    force,
                    d_depth,
                    d_rate,
                    bed: None,
                }
            }
        }
    }

    /// q̈ at (q, v, a) and the sets `p` into `b.acc` (the moments into
    /// `b.tau`, the strength available to them into `b.avail`, the sets'
    /// rates into `b.flow`); the total vertical force (N).
    fn dynamics(&self, q: &[f64], v: &[f64], a: &[f64], p: &[f64], b: &mut Buf) -> Option<f64> {
        let m = self.m;
        let total = self.contact(q, v, p, b)?;
        m.joint_angles_of(q, &mut b.psi).ok()?;
        m.joint_angles_of(v, &mut b.psid).ok()?;
        for (j, g) in self.strength.iter().enumerate() {
            (b.tau[j], b.avail[j]) = g.acting_smooth(a[j], 1.0, b.psi[j], b.psid[j]);
        }
        m.forward_dynamics(q, v, &b.tau, &b.loads, &mut b.acc)
            .ok()?;
        Some(total)
    }

    /// A node's outputs (see [`Core::o_force`]) from its variables; the
    /// centre of mass, kinetic energy and momentum only when `ends` (the
    /// touchdown and final nodes, where they are constrained).
    fn node(&self, z: &[f64], ends: bool, out: &mut [f64], b: &mut Buf) -> bool {
        let n = self.n;
        let (q, rest) = z.split_at(n);
        let (v, rest) = rest.split_at(n);
        let (a, p) = rest.split_at(self.nj);
        let Some(total) = self.dynamics(q, v, a, p, b) else {
            return false;
        };
        out[..n].copy_from_slice(&b.acc);
        out[self.o_force()] = total / self.weight;
        for k in 0..self.nb {
            out[self.o_flow() + k] = b.flow[k];
        }
        for (k, &(c, _)) in self.contacts.iter().enumerate() {
            out[self.o_depth() + k] = -b.pos[2 * c + 1];
            out[self.o_x() + k] = b.pos[2 * c];
        }
        for (j, g) in self.strength.iter().enumerate() {
            let (th, om) = g.flexion(b.psi[j], b.psid[j]);
            out[self.o_flex() + j] = th;
            out[self.o_rate() + j] = om;
        }
        if !ends {
            return out[..self.o_com()].iter().all(|x| x.is_finite());
        }
        // The centre of mass and the momentum from the same landing state.
        let m = self.m;
        let at = 2 * b.pos.len();
        let mut e = [0.0; 2];
        if m.energy(q, v, &mut e).is_err() {
            return false;
        }
        out[self.o_com()] = b.state[at];
        out[self.o_ke()] = e[0] / self.fall;
        out[self.o_p()] = b.state[at + 2] / m.total_mass;
        out[self.o_p() + 1] = b.state[at + 3] / m.total_mass;
        out.iter().all(|x| x.is_finite())
    }

    /// The midpoint state of interval k by cubic Hermite interpolation:
    /// q, v and the sets p (from their rates ṗ at the nodes, as q from v),
    /// in one vector of 2n + nb.
    fn midpoint(&self, x: &[f64], outs: &[Vec<f64>], k: usize) -> Vec<f64> {
        let (n, nz, zs, of) = (self.n, self.nz, self.z_set(), self.o_flow());
        let h = self.times[k + 1] - self.times[k];
        let (z0, z1) = (&x[k * nz..], &x[(k + 1) * nz..]);
        let q = (0..n).map(|i| 0.5 * (z0[i] + z1[i]) + h / 8.0 * (z0[n + i] - z1[n + i]));
        let v =
            (0..n).map(|i| 0.5 * (z0[n + i] + z1[n + i]) + h / 8.0 * (outs[k][i] - outs[k + 1][i]));
        let p = (0..self.nb).map(|c| {
            0.5 * (z0[zs + c] + z1[zs + c]) + h / 8.0 * (outs[k][of + c] - outs[k + 1][of + c])
        });
        q.chain(v).chain(p).collect()
    }
}

impl Nlp<'_> {
    /// The total vertical force (BW) at a midpoint state (q, v, p).
    fn mid_force(&self, w: &[f64]) -> Option<f64> {
        let n = self.n;
        let b = &mut *self.buf.borrow_mut();
        Some(self.contact(&w[..n], &w[n..2 * n], &w[2 * n..], b)? / self.weight)
    }

    /// Every node's outputs at `x` (cached).
    fn outputs(&self, x: &[f64]) -> bool {
        let mut c = self.values.borrow_mut();
        if c.x == x {
            return c.ok;
        }
        c.x = x.to_vec();
        let nz = self.nz;
        let mut ok = true;
        c.outs = (0..self.nodes())
            .map(|k| {
                let mut o = vec![0.0; self.n_out()];
                let ends = k == 0 || k + 1 == self.nodes();
                ok &= self.node(
                    &x[k * nz..(k + 1) * nz],
                    ends,
                    &mut o,
                    &mut self.buf.borrow_mut(),
                );
                o
            })
            .collect();
        c.ok = ok;
        ok
    }
}

impl Core<'_> {
    /// Node `k`'s output Jacobian (n_out × nz, row-major) at its
    /// variables `z`, by central differences.
    fn block(&self, k: usize, z: &[f64], b: &mut Buf) -> Option<Vec<f64>> {
        let (nz, no) = (self.nz, self.n_out());
        let (mut op, mut om) = (vec![0.0; no], vec![0.0; no]);
        let mut z = z.to_vec();
        let mut jk = vec![0.0; no * nz];
        let ends = k == 0 || k + 1 == self.nodes();
        for i in 0..nz {
            let zi = z[i];
            let h = self.fd_step * zi.abs().max(1.0);
            z[i] = zi + h;
            let ok_p = self.node(&z, ends, &mut op, b);
            z[i] = zi - h;
            let ok_m = self.node(&z, ends, &mut om, b);
            z[i] = zi;
            if !(ok_p && ok_m) {
                return None;
            }
            for r in 0..no {
                jk[r * nz + i] = (op[r] - om[r]) / (2.0 * h);
            }
        }
        Some(jk)
    }

    /// The contact points' Jacobian J = ∂(x, y)/∂q = ∂(ẋ, ẏ)/∂q̇ (2C × n,
    /// row-major, exact: the generated `contact_jacobians`) into `s.jc`,
    /// and K = ∂(J·q̇)/∂q at (q, v) into `s.kc`. The points' second
    /// derivatives are symmetric, so K's column k, Σ_i ∂²p/∂q_i∂q_k·q̇_i,
    /// is the derivative of J's column k along q̇: K = dJ(q + σ·q̇)/dσ at 0,
    /// one central difference of J (a step of [`FD_STEP`]·max(|q|∞, 1)
    /// in q) instead of one per coordinate.
    fn contact_jacobians(&self, q: &[f64], v: &[f64], s: &mut Scratch) -> Option<()> {
        let m = self.m;
        m.contact_jacobians(q, &mut s.jc).ok()?;
        let speed = v.iter().fold(0.0_f64, |a, &x| a.max(x.abs()));
        if speed == 0.0 {
            // J·q̇ is 0 at every q.
            s.kc.fill(0.0);
            return Some(());
        }
        let size = q.iter().fold(1.0_f64, |a, &x| a.max(x.abs()));
        let h = FD_STEP * size / speed;
        for (d, (&qi, &vi)) in s.qq.iter_mut().zip(q.iter().zip(v)) {
            *d = qi + h * vi;
        }
        m.contact_jacobians(&s.qq, &mut s.jp).ok()?;
        for (d, (&qi, &vi)) in s.qq.iter_mut().zip(q.iter().zip(v)) {
            *d = qi - h * vi;
        }
        m.contact_jacobians(&s.qq, &mut s.jm).ok()?;
        for (k, (&p, &n)) in s.kc.iter_mut().zip(s.jp.iter().zip(&s.jm)) {
            *k = (p - n) / (2.0 * h);
        }
        Some(())
    }

    /// Node `k`'s output Jacobian (n_out × nz, row-major) at its
    /// variables `z`, by the chain rule: q̈'s rows from the generated
    /// residual Jacobian ∂r/∂(q, q̇, q̈, τ, loads) (M·dq̈ = −∂r/∂(q, q̇, τ,
    /// loads)·d(…), exact), the contact law and friction in closed form
    /// ([`Surface::column_smooth_d`], [`Surface::friction_smooth_d`]), the
    /// contact points' Jacobian exact (the generated velocities at unit
    /// rates), on a bed the slider in closed form
    /// ([`Surface::column_bed_smooth_d`]: ∂F/∂p = −∂F/∂δ, the rows of the
    /// sets' rates dṗ = σ((F − R)/ε)/(η·ε)·dF), and by central differences
    /// only the torque generators (scalar functions of a, ψ, ψ̇) and
    /// ∂(J·q̇)/∂q (one difference along q̇, [`Core::contact_jacobians`]);
    /// no allocation but the result's. The touchdown and
    /// final nodes, whose centre of mass, energy and momentum are
    /// constrained too, by [`Core::block`].
    fn block_exact(&self, k: usize, z: &[f64], b: &mut Buf) -> Option<Vec<f64>> {
        let mut jk = vec![0.0; self.n_out() * self.nz];
        self.block_exact_into(k, z, b, &mut jk)?;
        Some(jk)
    }

    /// [`Core::block_exact`] into `jk` (n_out × nz), without allocating
    /// at an inner node.
    fn block_exact_into(&self, k: usize, z: &[f64], b: &mut Buf, jk: &mut [f64]) -> Option<()> {
        if k == 0 || k + 1 == self.nodes() {
            jk.copy_from_slice(&self.block(k, z, b)?);
            return Some(());
        }
        let m = self.m;
        let (n, nz, nj) = (self.n, self.nz, self.nj);
        let (q, rest) = z.split_at(n);
        let (v, rest) = rest.split_at(n);
        let (a, p) = rest.split_at(nj);
        self.dynamics(q, v, a, p, b)?;
        let nl = m.loads.len();
        let s = &mut b.scratch;
        // ∂(contact velocities)/∂q̇ = J (the positions' Jacobian), and
        // ∂(J·q̇)/∂q.
        self.contact_jacobians(q, v, s)?;
        let (jc, kc) = (&s.jc[..], &s.kc[..]);
        // d(loads)/dz (nl × nz) and d(total vertical force)/dz.
        let lz = &mut s.lz[..];
        lz.fill(0.0);
        let fz = &mut s.fz[..];
        fz.fill(0.0);
        // d(ṗ)/dz of each set (nb × nz): dṗ/dF times the column's dF.
        let pz = &mut s.pz[..];
        pz.fill(0.0);
        let zs = self.z_set();
        for (kk, &(c, off)) in self.contacts.iter().enumerate() {
            let (y, x) = (2 * c + 1, 2 * c);
            // On a bed also dṗ/dF, and the set's column: ∂F/∂p = −∂F/∂δ.
            let col = self.column(kk, -b.pos[y], -b.vel[y], p);
            let (f, f_d, f_r) = (col.force, col.d_depth, col.d_rate);
            let (_, fx_f, fx_v) = self.surface.friction_smooth_d(self.share, f, b.vel[x]);
            if let Some((_, rate_f)) = col.bed {
                lz[(off + 1) * nz + zs + kk] = -f_d;
                lz[off * nz + zs + kk] = -fx_f * f_d;
                fz[zs + kk] -= f_d;
                for i in 0..n {
                    pz[kk * nz + i] = -rate_f * (f_d * jc[y * n + i] + f_r * kc[y * n + i]);
                    pz[kk * nz + n + i] = -rate_f * f_r * jc[y * n + i];
                }
                pz[kk * nz + zs + kk] = -rate_f * f_d;
            }
            for i in 0..n {
                let dfq = -f_d * jc[y * n + i] - f_r * kc[y * n + i];
                let dfv = -f_r * jc[y * n + i];
                lz[(off + 1) * nz + i] = dfq;
                lz[(off + 1) * nz + n + i] = dfv;
                lz[off * nz + i] = fx_f * dfq + fx_v * kc[x * n + i];
                lz[off * nz + n + i] = fx_f * dfv + fx_v * jc[x * n + i];
                fz[i] += dfq;
                fz[n + i] += dfv;
            }
        }
        // d(τ)/dz (nj × nz): the generators by central differences.
        let tz = &mut s.tz[..];
        tz.fill(0.0);
        for (j, g) in self.strength.iter().enumerate() {
            let t = |a: f64, p: f64, r: f64| g.acting_smooth(a, 1.0, p, r).0;
            let (aj, pj, rj) = (a[j], b.psi[j], b.psid[j]);
            let ha = FD_STEP;
            let hp = FD_STEP * pj.abs().max(1.0);
            let hr = FD_STEP * rj.abs().max(1.0);
            let d_a = (t(aj + ha, pj, rj) - t(aj - ha, pj, rj)) / (2.0 * ha);
            let d_p = (t(aj, pj + hp, rj) - t(aj, pj - hp, rj)) / (2.0 * hp);
            let d_r = (t(aj, pj, rj + hr) - t(aj, pj, rj - hr)) / (2.0 * hr);
            for i in 0..n {
                tz[j * nz + i] = d_p * self.jmap[j * n + i];
                tz[j * nz + n + i] = d_r * self.jmap[j * n + i];
            }
            tz[j * nz + 2 * n + j] = d_a;
        }
        // The residual's Jacobian, dense: columns q, q̇, q̈, τ, loads.
        let nr = 3 * n + nj + nl;
        let rj = &mut s.rj[..];
        m.residual_jacobian([q, v, &b.acc, &b.tau, &b.loads], rj)
            .ok()?;
        let rd = &mut s.rd[..];
        rd.fill(0.0);
        for (e, (&r, &c)) in m
            .residual_jacobian_rows
            .iter()
            .zip(m.residual_jacobian_cols)
            .enumerate()
        {
            rd[r * nr + c] += rj[e];
        }
        // M·X = −(R_q·dq + R_v·dv + R_τ·dτ + R_L·dL) over z.
        // Row by row: the direct columns, then each τ and load row of
        // d(…)/dz scaled by its residual coefficient (most are zero).
        let x = &mut s.x[..];
        x.fill(0.0);
        for (xr, rr) in x.chunks_exact_mut(nz).zip(rd.chunks_exact(nr)) {
            for (d, &v) in xr.iter_mut().zip(&rr[..2 * n]) {
                *d = -v;
            }
            let through = tz.chunks_exact(nz).chain(lz.chunks_exact(nz));
            for (&w, row) in rr[3 * n..].iter().zip(through) {
                if w != 0.0 {
                    for (d, &v) in xr.iter_mut().zip(row) {
                        *d -= w * v;
                    }
                }
            }
        }
        let mm = &mut s.mm[..];
        for r in 0..n {
            for c in 0..n {
                mm[r * n + c] = rd[r * nr + 2 * n + c];
            }
        }
        cholesky_solve(mm, n, x, nz)?;
        jk.fill(0.0);
        jk[..n * nz].copy_from_slice(x);
        for c in 0..nz {
            jk[self.o_force() * nz + c] = fz[c] / self.weight;
        }
        for (kk, &(c, _)) in self.contacts.iter().enumerate() {
            for i in 0..n {
                jk[(self.o_depth() + kk) * nz + i] = -jc[(2 * c + 1) * n + i];
                jk[(self.o_x() + kk) * nz + i] = jc[2 * c * n + i];
            }
        }
        for (j, g) in self.strength.iter().enumerate() {
            for i in 0..n {
                let p = g.sign * self.jmap[j * n + i];
                jk[(self.o_flex() + j) * nz + i] = p;
                jk[(self.o_rate() + j) * nz + n + i] = p;
            }
        }
        let of = self.o_flow();
        jk[of * nz..(of + self.nb) * nz].copy_from_slice(pz);
        jk.iter().all(|d| d.is_finite()).then_some(())
    }
}

impl Core<'_> {
    /// Completes an inner node's Hessian block `block` (column i at
    /// `block[c·nz + i]`, Σ_r w_r ∂²o_r/∂z_c∂z_i with the outputs' weights
    /// `w`) where [`Nlp::lagrangian_hessian`] took no differences, from the
    /// node's exact Jacobian `jac` at `z`: the base's x, in which every
    /// output is linear (the surface is uniform in x), has a zero row and
    /// column; an activation's column is its row (symmetry), taken by the
    /// differences in the other variables, but between activations. Those
    /// enter q̈ alone, through their own joint's moment τ_j(a_j) (q̈ is
    /// linear in τ): ∂²q̈/∂a_j∂a_l = 0 for j ≠ l, and
    /// ∂²q̈/∂a_j² = ∂q̈/∂a_j · τ_j''/τ_j', with τ_j' by the central difference
    /// the Jacobian took and τ_j'' by a second difference.
    fn activation_block(
        &self,
        k: usize,
        z: &[f64],
        w: &[f64],
        jac: &[f64],
        block: &mut [f64],
        b: &mut Buf,
    ) -> Option<()> {
        debug_assert!(k > 0 && k + 1 < self.nodes());
        let (n, nz, nj) = (self.n, self.nz, self.nj);
        let (q, rest) = z.split_at(n);
        let (v, rest) = rest.split_at(n);
        let a = &rest[..nj];
        self.m.joint_angles_of(q, &mut b.psi).ok()?;
        self.m.joint_angles_of(v, &mut b.psid).ok()?;
        let bx = self.base_x();
        for c in 0..nz {
            block[c * nz + bx] = 0.0;
            block[bx * nz + c] = 0.0;
        }
        let acts = self.activations();
        for i in acts.clone() {
            for c in (0..nz).filter(|c| !acts.contains(c)) {
                block[c * nz + i] = block[i * nz + c];
            }
            for c in acts.clone() {
                block[c * nz + i] = 0.0;
            }
        }
        for (j, g) in self.strength.iter().enumerate() {
            let t = |a: f64| g.acting_smooth(a, 1.0, b.psi[j], b.psid[j]).0;
            let aj = a[j];
            let d1 = (t(aj + FD_STEP) - t(aj - FD_STEP)) / (2.0 * FD_STEP);
            let h2 = ACTIVATION_STEP;
            let d2 = (t(aj + h2) - 2.0 * t(aj) + t(aj - h2)) / (h2 * h2);
            // τ_j' = 0 only where no strength is available (τ_j ≡ 0
            // near a_j, and τ_j'' with it).
            let col = 2 * n + j;
            if d1 != 0.0 {
                let s: f64 = (0..n).map(|r| w[r] * jac[r * nz + col]).sum();
                block[col * nz + col] = s * d2 / d1;
            }
        }
        Some(())
    }
}

impl Nlp<'_> {
    /// Every midpoint's force gradient over its (q, v, p) (2n + nb) at
    /// `x` with the nodes' outputs `outs` ([`Core::force_gradient`]).
    fn mid_gradients(&self, x: &[f64], outs: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
        let (core, nw) = (&self.core, 2 * self.n + self.nb);
        (0..self.nodes() - 1)
            .into_par_iter()
            .map_init(
                || core.buf(),
                |b, k| {
                    let mut w = core.midpoint(x, outs, k);
                    let mut g = vec![0.0; nw];
                    core.force_gradient(&mut w, &mut g, b)?;
                    Some(g)
                },
            )
            .collect()
    }

    /// Every node's output Jacobian and every midpoint's force gradient at
    /// `x` (cached).
    fn jacobians(&self, x: &[f64]) -> bool {
        if !self.outputs(x) {
            return false;
        }
        let mut jc = self.jac.borrow_mut();
        if jc.x == x {
            return jc.ok;
        }
        jc.x = x.to_vec();
        let (core, nz) = (&self.core, self.nz);
        let blocks: Option<Vec<Vec<f64>>> = (0..self.nodes())
            .into_par_iter()
            .map_init(
                || core.buf(),
                |b, k| core.block_exact(k, &x[k * nz..(k + 1) * nz], b),
            )
            .collect();
        let vals = self.values.borrow();
        let mids = self.mid_gradients(x, &vals.outs);
        jc.ok = blocks.is_some() && mids.is_some();
        jc.blocks = blocks.unwrap_or_default();
        jc.mids = mids.unwrap_or_default();
        jc.ok
    }

    /// Walks the constraints in order: `row(lo, hi)` for each row's bounds,
    /// `val(row, value)` for its value, `entry(row, col, d)` for each
    /// Jacobian entry, `dep(row, how)` for how the row depends on the
    /// nodes' outputs (for the Hessian). With `x` `None`, only the
    /// structure, the bounds and the dependencies (values and derivatives 0).
    fn walk(
        &self,
        x: Option<&[f64]>,
        row: &mut dyn FnMut(f64, f64),
        val: &mut dyn FnMut(usize, f64),
        entry: &mut dyn FnMut(usize, usize, f64),
        dep: &mut dyn FnMut(usize, Dep),
    ) {
        let (n, nz, nc) = (self.n, self.nz, self.contacts.len());
        let s_col = self.s_index();
        let vals = self.values.borrow();
        let jac = self.jac.borrow();
        let have = x.is_some();
        let o = |k: usize, r: usize| if have { vals.outs[k][r] } else { 0.0 };
        // The derivatives only where they were evaluated (`constraints`
        // walks with the values alone).
        let d = |k: usize, r: usize, i: usize| {
            jac.blocks
                .get(k)
                .filter(|_| have && jac.ok)
                .map_or(0.0, |b| b[r * nz + i])
        };
        let xv = |i: usize| x.map_or(0.0, |x| x[i]);
        let mut r = 0;
        // Defects.
        for k in 0..self.nodes() - 1 {
            let h = self.times[k + 1] - self.times[k];
            let (b0, b1) = (k * nz, (k + 1) * nz);
            for i in 0..n {
                row(0.0, 0.0);
                val(
                    r,
                    (xv(b1 + i) - xv(b0 + i)) / h - 0.5 * (xv(b0 + n + i) + xv(b1 + n + i)),
                );
                entry(r, b0 + i, -1.0 / h);
                entry(r, b0 + n + i, -0.5);
                entry(r, b1 + i, 1.0 / h);
                entry(r, b1 + n + i, -0.5);
                r += 1;
            }
            for i in 0..n {
                row(0.0, 0.0);
                val(
                    r,
                    ((xv(b1 + n + i) - xv(b0 + n + i)) / h - 0.5 * (o(k, i) + o(k + 1, i)))
                        / ACC_SCALE,
                );
                for kk in [k, k + 1] {
                    dep(r, Dep::Out(kk, i, -0.5 / ACC_SCALE));
                }
                for (kk, b, sign) in [(k, b0, -1.0), (k + 1, b1, 1.0)] {
                    for c in 0..nz {
                        let direct = if c == n + i { sign / h } else { 0.0 };
                        entry(r, b + c, (direct - 0.5 * d(kk, i, c)) / ACC_SCALE);
                    }
                }
                r += 1;
            }
            // The bed's sets: (p_{k+1} − p_k)/h − (ṗ_k + ṗ_{k+1})/2 = 0.
            let (zs, of) = (self.z_set(), self.o_flow());
            for c in 0..self.nb {
                row(0.0, 0.0);
                val(
                    r,
                    (xv(b1 + zs + c) - xv(b0 + zs + c)) / h
                        - 0.5 * (o(k, of + c) + o(k + 1, of + c)),
                );
                for kk in [k, k + 1] {
                    dep(r, Dep::Out(kk, of + c, -0.5));
                }
                for (kk, b, sign) in [(k, b0, -1.0), (k + 1, b1, 1.0)] {
                    for col in self.contact_columns() {
                        let direct = if col == zs + c { sign / h } else { 0.0 };
                        entry(r, b + col, direct - 0.5 * d(kk, of + c, col));
                    }
                }
                r += 1;
            }
        }
        // The peak bound at the nodes.
        for k in 0..self.nodes() {
            row(f64::NEG_INFINITY, 0.0);
            val(r, o(k, self.o_force()) - xv(s_col));
            dep(r, Dep::Out(k, self.o_force(), 1.0));
            for c in self.contact_columns() {
                entry(r, k * nz + c, d(k, self.o_force(), c));
            }
            entry(r, s_col, -1.0);
            r += 1;
        }
        // The peak bound at the midpoints.
        for k in 0..self.nodes() - 1 {
            row(f64::NEG_INFINITY, 0.0);
            let h = self.times[k + 1] - self.times[k];
            if let Some(x) = x {
                let w = self.midpoint(x, &vals.outs, k);
                val(r, self.mid_force(&w).unwrap_or(f64::NAN) - x[s_col]);
            } else {
                val(r, 0.0);
            }
            dep(r, Dep::Mid(k));
            let g = |i: usize| {
                jac.mids
                    .get(k)
                    .filter(|_| have && jac.ok)
                    .map_or(0.0, |m| m[i])
            };
            let (zs, of) = (self.z_set(), self.o_flow());
            for (kk, sign) in [(k, 1.0), (k + 1, -1.0)] {
                for c in 0..nz {
                    // Through the interpolated q (q/2 ± h/8·v), v
                    // (v/2 ± h/8·q̈) and on a bed p (p/2 ± h/8·ṗ).
                    let mut dv = 0.0;
                    if c < n {
                        dv += 0.5 * g(c);
                    } else if c < 2 * n {
                        dv += sign * h / 8.0 * g(c - n) + 0.5 * g(c);
                    } else if c >= zs {
                        dv += 0.5 * g(2 * n + c - zs);
                    }
                    for l in 0..n {
                        dv += g(n + l) * sign * h / 8.0 * d(kk, l, c);
                    }
                    for l in 0..self.nb {
                        dv += g(2 * n + l) * sign * h / 8.0 * d(kk, of + l, c);
                    }
                    entry(r, kk * nz + c, dv);
                }
            }
            entry(r, s_col, -1.0);
            r += 1;
        }
        // The joints within their ranges.
        for k in 0..self.nodes() {
            for (j, g) in self.strength.iter().enumerate() {
                row(g.range.0, g.range.1);
                val(r, o(k, self.o_flex() + j));
                dep(r, Dep::Out(k, self.o_flex() + j, 1.0));
                for c in 0..n {
                    entry(r, k * nz + c, d(k, self.o_flex() + j, c));
                }
                r += 1;
            }
        }
        // The contacts above the bottom of a surface of finite thickness.
        if let Some(l) = self.surface.thickness() {
            for k in 0..self.nodes() {
                for c in 0..nc {
                    row(f64::NEG_INFINITY, l);
                    val(r, o(k, self.o_depth() + c));
                    dep(r, Dep::Out(k, self.o_depth() + c, 1.0));
                    for i in 0..n {
                        entry(r, k * nz + i, d(k, self.o_depth() + c, i));
                    }
                    r += 1;
                }
            }
        }
        // Touchdown: flexions and rates within the touchdown ranges.
        for (j, jt) in self.joints.iter().enumerate() {
            row(jt.touchdown.0, jt.touchdown.1);
            val(r, o(0, self.o_flex() + j));
            dep(r, Dep::Out(0, self.o_flex() + j, 1.0));
            for c in 0..n {
                entry(r, c, d(0, self.o_flex() + j, c));
            }
            r += 1;
            row(jt.touchdown_rate.0, jt.touchdown_rate.1);
            val(r, o(0, self.o_rate() + j));
            dep(r, Dep::Out(0, self.o_rate() + j, 1.0));
            for c in n..2 * n {
                entry(r, c, d(0, self.o_rate() + j, c));
            }
            r += 1;
        }
        // Touchdown: the lowest contact on the surface, the others not below.
        for c in 0..nc {
            if c == self.lowest {
                row(0.0, 0.0);
            } else {
                row(f64::NEG_INFINITY, 0.0);
            }
            val(r, o(0, self.o_depth() + c));
            dep(r, Dep::Out(0, self.o_depth() + c, 1.0));
            for i in 0..n {
                entry(r, i, d(0, self.o_depth() + c, i));
            }
            r += 1;
        }
        // Touchdown: the centre of mass falling at √(2gh).
        for (i, want) in [0.0, -self.fall_speed].into_iter().enumerate() {
            row(want, want);
            val(r, o(0, self.o_p() + i));
            dep(r, Dep::Out(0, self.o_p() + i, 1.0));
            for c in 0..2 * n {
                entry(r, c, d(0, self.o_p() + i, c));
            }
            r += 1;
        }
        // At T: at rest, the centre of mass over the support.
        let last = self.nodes() - 1;
        row(f64::NEG_INFINITY, self.rest);
        val(r, o(last, self.o_ke()));
        dep(r, Dep::Out(last, self.o_ke(), 1.0));
        for c in 0..2 * n {
            entry(r, last * nz + c, d(last, self.o_ke(), c));
        }
        r += 1;
        for (c, sign) in [(self.rear, 1.0), (self.fore, -1.0)] {
            row(0.0, f64::INFINITY);
            val(r, sign * (o(last, self.o_com()) - o(last, self.o_x() + c)));
            dep(r, Dep::Out(last, self.o_com(), sign));
            dep(r, Dep::Out(last, self.o_x() + c, -sign));
            for i in 0..n {
                entry(
                    r,
                    last * nz + i,
                    sign * (d(last, self.o_com(), i) - d(last, self.o_x() + c, i)),
                );
            }
            r += 1;
        }
    }

    /// ∇ₓ(λᵀg) at `x` into `grad`.
    fn lagrangian_gradient(&self, x: &[f64], lambda: &[f64], grad: &mut [f64]) -> bool {
        if !self.jacobians(x) {
            return false;
        }
        grad.fill(0.0);
        self.walk(
            Some(x),
            &mut |_, _| {},
            &mut |_, _| {},
            &mut |r, c, d| grad[c] += lambda[r] * d,
            &mut |_, _| {},
        );
        grad.iter().all(|g| g.is_finite())
    }
}

impl Core<'_> {
    /// The gradient of the vertical force (BW) over a midpoint state
    /// `w` = (q, v, p) into `g`: the contact law in closed form
    /// ([`Surface::column_smooth_d`]; on a bed
    /// [`Surface::column_bed_smooth_d`], ∂F/∂p = −∂F/∂δ) through the
    /// contact points' Jacobians ([`Core::contact_jacobians`]). Exact up to K's central
    /// differences, so that the Hessian's differences of it stay precise
    /// where the midpoint's q̇ carries h/8 times a stiff q̈.
    fn force_gradient(&self, w: &mut [f64], g: &mut [f64], b: &mut Buf) -> Option<()> {
        let n = self.n;
        let (q, rest) = w.split_at(n);
        let (v, p) = rest.split_at(n);
        self.contact(q, v, p, b)?;
        self.contact_jacobians(q, v, &mut b.scratch)?;
        let (jc, kc) = (&b.scratch.jc[..], &b.scratch.kc[..]);
        g.fill(0.0);
        for (kk, &(c, _)) in self.contacts.iter().enumerate() {
            let y = 2 * c + 1;
            let col = self.column(kk, -b.pos[y], -b.vel[y], p);
            let (f_d, f_r) = (col.d_depth, col.d_rate);
            if col.bed.is_some() {
                g[2 * n + kk] = -f_d / self.weight;
            }
            for i in 0..n {
                g[i] -= (f_d * jc[y * n + i] + f_r * kc[y * n + i]) / self.weight;
                g[n + i] -= f_r * jc[y * n + i] / self.weight;
            }
        }
        g.iter().all(|d| d.is_finite()).then_some(())
    }
}

impl Nlp<'_> {
    /// The Hessian of λᵀg at `x` by the chain rule through the nodes'
    /// outputs: every constraint is linear in the outputs of its nodes
    /// except the midpoints' force, so the Hessian is Σ_k Σ_r w_kr ∇²o_kr
    /// (each node's outputs o_k weighted by what the multipliers put on
    /// them, the midpoints' first-order dependence on q̈ and on a bed ṗ
    /// included) plus, per interval, λ_k·Aᵀ·∇²F·A, A the Jacobian of the
    /// Hermite midpoint state (q, v and on a bed p) over both nodes'
    /// variables. Each ∇²o_kr by central differences of the node's output
    /// Jacobian, ∇²F by central differences of its gradient (of the step
    /// [`HESSIAN_STEP`], on a bed [`BED_HESSIAN_STEP`]). Returns the diagonal blocks (nz × nz
    /// per node, row-major) and the blocks H[(k+1), k].
    fn lagrangian_hessian(&self, x: &[f64], lambda: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
        if !self.jacobians(x) {
            return None;
        }
        let (n, nz, no, nodes) = (self.n, self.nz, self.n_out(), self.nodes());
        let mut w = vec![0.0; nodes * no];
        let mut mid = vec![0.0; nodes - 1];
        self.walk(
            None,
            &mut |_, _| {},
            &mut |_, _| {},
            &mut |_, _, _| {},
            &mut |r, dep| match dep {
                Dep::Out(k, o, c) => w[k * no + o] += lambda[r] * c,
                Dep::Mid(k) => mid[k] += lambda[r],
            },
        );
        let vals = self.values.borrow();
        let jac = self.jac.borrow();
        // The midpoints' first-order dependence on the nodes' q̈ and, on a
        // bed, ṗ: v_mid = (v_k + v_k+1)/2 + h/8·(q̈_k − q̈_k+1),
        // p_mid = (p_k + p_k+1)/2 + h/8·(ṗ_k − ṗ_k+1).
        let of = self.o_flow();
        for k in 0..nodes - 1 {
            let h = self.times[k + 1] - self.times[k];
            for l in 0..n {
                let c = mid[k] * jac.mids[k][n + l] * h / 8.0;
                w[k * no + l] += c;
                w[(k + 1) * no + l] -= c;
            }
            for l in 0..self.nb {
                let c = mid[k] * jac.mids[k][2 * n + l] * h / 8.0;
                w[k * no + of + l] += c;
                w[(k + 1) * no + of + l] -= c;
            }
        }
        let mut diag = vec![0.0; nodes * nz * nz];
        let mut low = vec![0.0; nodes * nz * nz];
        let core = &self.core;
        let (outs, blocks) = (&vals.outs[..], &jac.blocks[..]);
        // Σ_r w_kr ∇²o_kr, column by column, each node's block in parallel.
        let node_blocks: Option<Vec<Option<Vec<f64>>>> = (0..nodes)
            .into_par_iter()
            .map_init(
                || core.buf(),
                |b, k| {
                    let wk = &w[k * no..(k + 1) * no];
                    if wk.iter().all(|&v| v == 0.0) {
                        return Some(None);
                    }
                    let mut z = x[k * nz..(k + 1) * nz].to_vec();
                    let mut block = vec![0.0; nz * nz];
                    let (mut jp, mut jm) = (vec![0.0; no * nz], vec![0.0; no * nz]);
                    // An inner node's block needs no differences in the
                    // base's x (its outputs are linear in it) nor in the
                    // activations (see `activation_block`).
                    let inner = k > 0 && k + 1 < nodes;
                    for i in 0..nz {
                        if inner && (i == core.base_x() || core.activations().contains(&i)) {
                            continue;
                        }
                        let zi = z[i];
                        let h = core.hessian_step * zi.abs().max(1.0);
                        z[i] = zi + h;
                        core.block_exact_into(k, &z, b, &mut jp)?;
                        z[i] = zi - h;
                        core.block_exact_into(k, &z, b, &mut jm)?;
                        z[i] = zi;
                        for c in 0..nz {
                            let mut d = 0.0;
                            for (r, &wr) in wk.iter().enumerate() {
                                if wr != 0.0 {
                                    d += wr * (jp[r * nz + c] - jm[r * nz + c]);
                                }
                            }
                            block[c * nz + i] += d / (2.0 * h);
                        }
                    }
                    if inner {
                        core.activation_block(k, &z, wk, &blocks[k], &mut block, b)?;
                    }
                    Some(Some(block))
                },
            )
            .collect();
        for (k, block) in node_blocks?.into_iter().enumerate() {
            if let Some(block) = block {
                for (d, v) in diag[k * nz * nz..(k + 1) * nz * nz].iter_mut().zip(block) {
                    *d += v;
                }
            }
        }
        // λ_k·Aᵀ·∇²F·A per interval, over the midpoint state (q, v, p),
        // each interval's (2nz)² block in parallel.
        let m2 = 2 * n + self.nb;
        let wa = 2 * nz;
        let (zs, nb, mid) = (self.z_set(), self.nb, &mid[..]);
        let interval_blocks: Option<Vec<Option<Vec<f64>>>> = (0..nodes - 1)
            .into_par_iter()
            .map_init(
                || core.buf(),
                |b, k| {
                    if mid[k] == 0.0 {
                        return Some(None);
                    }
                    let (mut gm, mut gp) = (vec![0.0; m2], vec![0.0; m2]);
                    let mut hf = vec![0.0; m2 * m2];
                    let h = core.times[k + 1] - core.times[k];
                    let mut wv = core.midpoint(x, outs, k);
                    for i in 0..m2 {
                        let wi = wv[i];
                        let step = core.hessian_step * wi.abs().max(1.0);
                        wv[i] = wi + step;
                        core.force_gradient(&mut wv, &mut gp, b)?;
                        wv[i] = wi - step;
                        core.force_gradient(&mut wv, &mut gm, b)?;
                        wv[i] = wi;
                        for r in 0..m2 {
                            hf[r * m2 + i] = (gp[r] - gm[r]) / (2.0 * step);
                        }
                    }
                    for r in 0..m2 {
                        for c in 0..r {
                            let s = 0.5 * (hf[r * m2 + c] + hf[c * m2 + r]);
                            hf[r * m2 + c] = s;
                            hf[c * m2 + r] = s;
                        }
                    }
                    // A: rows (q_mid, v_mid, p_mid), columns (z_k, z_k+1).
                    let mut a = vec![0.0; m2 * wa];
                    for l in 0..nb {
                        let rp = (2 * n + l) * wa;
                        a[rp + zs + l] = 0.5;
                        a[rp + nz + zs + l] = 0.5;
                        for c in 0..nz {
                            a[rp + c] += h / 8.0 * blocks[k][(of + l) * nz + c];
                            a[rp + nz + c] -= h / 8.0 * blocks[k + 1][(of + l) * nz + c];
                        }
                    }
                    for i in 0..n {
                        a[i * wa + i] = 0.5;
                        a[i * wa + nz + i] = 0.5;
                        a[i * wa + n + i] = h / 8.0;
                        a[i * wa + nz + n + i] = -h / 8.0;
                        let rv = (n + i) * wa;
                        a[rv + n + i] += 0.5;
                        a[rv + nz + n + i] += 0.5;
                        for c in 0..nz {
                            a[rv + c] += h / 8.0 * blocks[k][i * nz + c];
                            a[rv + nz + c] -= h / 8.0 * blocks[k + 1][i * nz + c];
                        }
                    }
                    // ha = ∇²F·A, then λ·Aᵀ·ha.
                    let mut ha = vec![0.0; m2 * wa];
                    for r in 0..m2 {
                        for c in 0..wa {
                            ha[r * wa + c] = (0..m2).map(|l| hf[r * m2 + l] * a[l * wa + c]).sum();
                        }
                    }
                    let mut d = vec![0.0; wa * wa];
                    for r in 0..wa {
                        for c in 0..=r {
                            d[r * wa + c] = mid[k]
                                * (0..m2).map(|l| a[l * wa + r] * ha[l * wa + c]).sum::<f64>();
                        }
                    }
                    Some(Some(d))
                },
            )
            .collect();
        // Into the blocks: the lower triangle of each (2nz)² block (the
        // diagonal blocks are symmetrised where they are read).
        for (k, d) in interval_blocks?.into_iter().enumerate() {
            let Some(d) = d else { continue };
            for r in 0..wa {
                for c in 0..wa {
                    let v = if c <= r { d[r * wa + c] } else { d[c * wa + r] };
                    match (r < nz, c < nz) {
                        (true, true) => diag[(k * nz + r) * nz + c] += v,
                        (false, false) => diag[((k + 1) * nz + r - nz) * nz + c - nz] += v,
                        (false, true) => low[(k * nz + r - nz) * nz + c] += v,
                        (true, false) => {}
                    }
                }
            }
        }
        Some((diag, low))
    }
}

impl Core<'_> {
    /// The Hessian's lower triangle: each node's block and the block of
    /// each node with the next (the midpoints couple neighbours).
    fn hessian_walk(&self, entry: &mut dyn FnMut(usize, usize)) {
        let nz = self.nz;
        for k in 0..self.nodes() {
            for i in 0..nz {
                for j in 0..=i {
                    entry(k * nz + i, k * nz + j);
                }
            }
            if k + 1 < self.nodes() {
                for i in 0..nz {
                    for j in 0..nz {
                        entry((k + 1) * nz + i, k * nz + j);
                    }
                }
            }
        }
    }
}

impl Nlp<'_> {
    fn counts(&self) -> (usize, usize) {
        let (mut rows, mut nnz) = (0, 0);
        self.walk(
            None,
            &mut |_, _| rows += 1,
            &mut |_, _| {},
            &mut |_, _, _| nnz += 1,
            &mut |_, _| {},
        );
        (rows, nnz)
    }
}

impl NlpProblem for Nlp<'_> {
    fn num_variables(&self) -> usize {
        self.s_index() + 1
    }
    fn num_constraints(&self) -> usize {
        self.counts().0
    }
    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        let (n, nz) = (self.n, self.nz);
        lo.fill(f64::NEG_INFINITY);
        hi.fill(f64::INFINITY);
        for k in 0..self.nodes() {
            for j in 0..self.nj {
                lo[k * nz + 2 * n + j] = -1.0;
                hi[k * nz + 2 * n + j] = 1.0;
            }
        }
        // The base's x at touchdown (coordinate n − 2).
        lo[n - 2] = self.x0;
        hi[n - 2] = self.x0;
        // No set at touchdown. The sets' p ≥ 0 after it is no bound: it
        // follows from p_0 = 0, ṗ > 0 and the trapezoidal defects (p grows
        // from node to node), and a bound would have the interior point
        // start every set a bound push (1 cm) deep in the bed and hold
        // an idle bed's p off zero by its barrier.
        for c in 0..self.nb {
            lo[self.z_set() + c] = 0.0;
            hi[self.z_set() + c] = 0.0;
        }
        lo[self.s_index()] = 0.0;
        hi[self.s_index()] = f64::INFINITY;
    }
    fn constraint_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        let mut r = 0;
        self.walk(
            None,
            &mut |a, b| {
                lo[r] = a;
                hi[r] = b;
                r += 1;
            },
            &mut |_, _| {},
            &mut |_, _, _| {},
            &mut |_, _| {},
        );
    }
    fn initial_point(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x_init);
    }
    fn objective(&self, x: &[f64], _new_x: bool, f: &mut f64) -> bool {
        *f = x[self.s_index()];
        true
    }
    fn gradient(&self, _x: &[f64], _new_x: bool, g: &mut [f64]) -> bool {
        g.fill(0.0);
        g[self.s_index()] = 1.0;
        true
    }
    fn constraints(&self, x: &[f64], _new_x: bool, g: &mut [f64]) -> bool {
        if !self.outputs(x) {
            return false;
        }
        self.walk(
            Some(x),
            &mut |_, _| {},
            &mut |r, v| g[r] = v,
            &mut |_, _, _| {},
            &mut |_, _| {},
        );
        g.iter().all(|v| v.is_finite())
    }
    fn jacobian_structure(&self) -> (Vec<usize>, Vec<usize>) {
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        self.walk(
            None,
            &mut |_, _| {},
            &mut |_, _| {},
            &mut |r, c, _| {
                rows.push(r);
                cols.push(c);
            },
            &mut |_, _| {},
        );
        (rows, cols)
    }
    fn jacobian_values(&self, x: &[f64], _new_x: bool, vals: &mut [f64]) -> bool {
        if !self.jacobians(x) {
            return false;
        }
        let mut e = 0;
        self.walk(
            Some(x),
            &mut |_, _| {},
            &mut |_, _| {},
            &mut |_, _, d| {
                vals[e] = d;
                e += 1;
            },
            &mut |_, _| {},
        );
        vals.iter().all(|v| v.is_finite())
    }
    fn hessian_structure(&self) -> (Vec<usize>, Vec<usize>) {
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        self.hessian_walk(&mut |r, c| {
            rows.push(r);
            cols.push(c);
        });
        (rows, cols)
    }
    fn hessian_values(
        &self,
        x: &[f64],
        _new_x: bool,
        _obj_factor: f64,
        lambda: &[f64],
        vals: &mut [f64],
    ) -> bool {
        // The objective s is linear: the Hessian is the constraints'.
        let Some((diag, low)) = self.lagrangian_hessian(x, lambda) else {
            return false;
        };
        let nz = self.nz;
        let mut e = 0;
        let mut ok = true;
        self.hessian_walk(&mut |r, c| {
            let (kr, ir, kc, ic) = (r / nz, r % nz, c / nz, c % nz);
            let v = if kr == kc {
                0.5 * (diag[(kr * nz + ir) * nz + ic] + diag[(kr * nz + ic) * nz + ir])
            } else {
                low[(kc * nz + ir) * nz + ic]
            };
            ok &= v.is_finite();
            vals[e] = v;
            e += 1;
        });
        ok
    }
}

/// The largest difference, over the largest entry, between the analytic
/// sparse Jacobian at the warm start and central finite differences of
/// the whole constraint vector in `columns` evenly spread columns (a check
/// of the chain rules through the midpoints and defects).
pub fn jacobian_check(
    problem: &Problem,
    warm: &Simulation,
    columns: usize,
    settings: &Settings,
) -> Result<f64, CollocationError> {
    let nlp = build(problem, warm, settings)?;
    let nv = nlp.num_variables();
    let cols: Vec<usize> = (0..columns)
        .map(|i| ((i * nv) / columns.max(1) + i % 7).min(nv - 1))
        .collect();
    check_columns(&nlp, &cols)
}

/// [`jacobian_check`] on a bed surface's sets: every node's columns of p.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetCheck {
    /// The largest difference over the largest entry, in those columns.
    pub error: f64,
    /// The columns checked (nodes × surface contacts).
    pub columns: usize,
    /// The nodes of the initial point where a set flows faster than
    /// 1 mm/s (the columns there carry the slider's derivatives).
    pub flowing_nodes: usize,
}

/// The Jacobian's columns of the bed's sets p at the warm start against
/// central finite differences of the constraints ([`SetCheck`]); `None`
/// for a surface without a bed (no sets).
pub fn set_jacobian_check(
    problem: &Problem,
    warm: &Simulation,
    settings: &Settings,
) -> Result<Option<SetCheck>, CollocationError> {
    let nlp = build(problem, warm, settings)?;
    if nlp.nb == 0 {
        return Ok(None);
    }
    let x = nlp.x_init.clone();
    if !nlp.outputs(&x) {
        return Err(CollocationError::Evaluation);
    }
    let flowing_nodes = {
        let vals = nlp.values.borrow();
        vals.outs
            .iter()
            .filter(|o| o[nlp.o_flow()..nlp.o_com()].iter().any(|&r| r > 1e-3))
            .count()
    };
    let cols: Vec<usize> = (0..nlp.nodes())
        .flat_map(|k| (0..nlp.nb).map(move |c| (k, c)))
        .map(|(k, c)| k * nlp.nz + nlp.z_set() + c)
        .collect();
    Ok(Some(SetCheck {
        error: check_columns(&nlp, &cols)?,
        columns: cols.len(),
        flowing_nodes,
    }))
}

/// The Jacobian at the initial point in the columns `cols` against central
/// differences of the whole constraint vector, of the step
/// [`Settings::jacobian_step`]: the largest difference over the largest
/// entry.
fn check_columns(nlp: &Nlp, cols: &[usize]) -> Result<f64, CollocationError> {
    let x = nlp.x_init.clone();
    let (rows, jcols) = nlp.jacobian_structure();
    let mut vals = vec![0.0; rows.len()];
    if !nlp.jacobian_values(&x, true, &mut vals) {
        return Err(CollocationError::Evaluation);
    }
    let m = nlp.num_constraints();
    let column = |c: usize| {
        let mut dense = vec![0.0; m];
        for (e, (&r, &cc)) in rows.iter().zip(&jcols).enumerate() {
            if cc == c {
                dense[r] += vals[e];
            }
        }
        dense
    };
    against_differences(nlp, &x, cols, m, column, |x, g| nlp.constraints(x, true, g))
}

/// The largest difference, over the largest entry, between the analytic
/// columns `column(c)` (of length `len`) of the derivative of `f` at `x`
/// and central differences of `f` (of the step [`Settings::jacobian_step`])
/// in the columns `cols`.
fn against_differences(
    nlp: &Nlp,
    x: &[f64],
    cols: &[usize],
    len: usize,
    column: impl Fn(usize) -> Vec<f64>,
    f: impl Fn(&[f64], &mut [f64]) -> bool,
) -> Result<f64, CollocationError> {
    let (mut worst, mut scale) = (0.0f64, 1e-12f64);
    let (mut gp, mut gm) = (vec![0.0; len], vec![0.0; len]);
    let mut xp = x.to_vec();
    for &c in cols {
        let dense = column(c);
        let h = nlp.fd_step * x[c].abs().max(1.0);
        xp[c] = x[c] + h;
        let ok_p = f(&xp, &mut gp);
        xp[c] = x[c] - h;
        let ok_m = f(&xp, &mut gm);
        xp[c] = x[c];
        if !(ok_p && ok_m) {
            return Err(CollocationError::Evaluation);
        }
        for r in 0..len {
            let fd = (gp[r] - gm[r]) / (2.0 * h);
            worst = worst.max((fd - dense[r]).abs());
            scale = scale.max(fd.abs());
        }
    }
    Ok(worst / scale)
}

/// The largest difference, over the largest entry, between the Hessian
/// of the Lagrangian at the warm start (multipliers `lambda(row)`) and
/// central finite differences of its gradient ∇ₓ(λᵀg) (through the
/// analytic Jacobian, of the step [`Settings::jacobian_step`]) in
/// `columns` evenly spread columns.
pub fn hessian_check(
    problem: &Problem,
    warm: &Simulation,
    columns: usize,
    settings: &Settings,
    lambda: &dyn Fn(usize) -> f64,
) -> Result<f64, CollocationError> {
    let nlp = build(problem, warm, settings)?;
    let x = nlp.x_init.clone();
    let m = nlp.num_constraints();
    let nv = nlp.num_variables();
    let l: Vec<f64> = (0..m).map(lambda).collect();
    let (rows, cols) = nlp.hessian_structure();
    let mut vals = vec![0.0; rows.len()];
    if !nlp.hessian_values(&x, true, 1.0, &l, &mut vals) {
        return Err(CollocationError::Evaluation);
    }
    // The structure is one triangle: each entry in its row and its column.
    let column = |c: usize| {
        let mut dense = vec![0.0; nv];
        for (e, (&r, &cc)) in rows.iter().zip(&cols).enumerate() {
            if cc == c {
                dense[r] += vals[e];
            } else if r == c {
                dense[cc] += vals[e];
            }
        }
        dense
    };
    let picked: Vec<usize> = (0..columns)
        .map(|i| ((i * nv) / columns.max(1) + i % 5).min(nv - 1))
        .collect();
    against_differences(&nlp, &x, &picked, nv, column, |x, g| {
        nlp.lagrangian_gradient(x, &l, g)
    })
}

/// The largest difference, over the largest entry of its row, between
/// every inner node's exact output Jacobian (the chain rule on the
/// generated residual Jacobian and the closed-form contact law, on a bed
/// the slider's too) at the warm start and central differences of the
/// node's outputs.
pub fn block_check(
    problem: &Problem,
    warm: &Simulation,
    settings: &Settings,
) -> Result<f64, CollocationError> {
    let nlp = build(problem, warm, settings)?;
    let (nz, no) = (nlp.nz, nlp.n_out());
    let mut worst: f64 = 0.0;
    for k in 1..nlp.nodes() - 1 {
        let z = &nlp.x_init[k * nz..(k + 1) * nz];
        let b = &mut nlp.buf();
        let (Some(e), Some(f)) = (nlp.block_exact(k, z, b), nlp.block(k, z, b)) else {
            return Err(CollocationError::Evaluation);
        };
        for r in 0..no {
            let row = &f[r * nz..(r + 1) * nz];
            let scale = row.iter().fold(1e-9f64, |s, d| s.max(d.abs()));
            for c in 0..nz {
                worst = worst.max((e[r * nz + c] - row[c]).abs() / scale);
            }
        }
    }
    Ok(worst)
}

/// The collocation's problem built once at its warm start, for timing its
/// derivatives (`cargo bench`, `collocation/*`): what one interior-point
/// iteration asks of our code besides the factorisation.
pub struct Probe<'a> {
    nlp: Nlp<'a>,
    x: Vec<f64>,
    lambda: Vec<f64>,
    jacobian: Vec<f64>,
    hessian: Vec<f64>,
}

/// [`Probe`] of `problem` at `warm` (the multipliers `lambda(row)`).
pub fn probe<'a>(
    problem: &'a Problem,
    warm: &Simulation,
    settings: &Settings,
    lambda: &dyn Fn(usize) -> f64,
) -> Result<Probe<'a>, CollocationError> {
    let nlp = build(problem, warm, settings)?;
    let x = nlp.x_init.clone();
    let lambda = (0..nlp.num_constraints()).map(lambda).collect();
    let jacobian = vec![0.0; nlp.jacobian_structure().0.len()];
    let hessian = vec![0.0; nlp.hessian_structure().0.len()];
    Ok(Probe {
        nlp,
        x,
        lambda,
        jacobian,
        hessian,
    })
}

impl Probe<'_> {
    /// The constraint Jacobian at the warm start, the nodes' blocks
    /// evaluated anew (a new point each call, as in an iteration).
    pub fn jacobian(&mut self) -> Option<&[f64]> {
        self.nlp.jac.borrow_mut().x.clear();
        self.nlp
            .jacobian_values(&self.x, true, &mut self.jacobian)
            .then_some(&self.jacobian[..])
    }
    /// The Lagrangian's Hessian at the warm start (its node and interval
    /// blocks by differences of the exact node Jacobians and force
    /// gradients; the node Jacobians at the point itself cached).
    pub fn hessian(&mut self) -> Option<&[f64]> {
        self.nlp
            .hessian_values(&self.x, true, 1.0, &self.lambda, &mut self.hessian)
            .then_some(&self.hessian[..])
    }
}

/// Linear interpolation of the warm start's samples at `t`: (q, q̇, a).
fn warm_at(sim: &Simulation, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let s = &sim.samples;
    let i = s
        .partition_point(|x| x.t_s < t)
        .clamp(1, s.len().max(2) - 1);
    if s.len() < 2 || i >= s.len() {
        let x = &s[s.len() - 1];
        return (x.q.clone(), x.qd.clone(), x.activation.clone());
    }
    let (a, b) = (&s[i - 1], &s[i]);
    let w = if b.t_s > a.t_s {
        ((t - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let lerp = |x: &[f64], y: &[f64]| -> Vec<f64> {
        x.iter().zip(y).map(|(p, q)| p + w * (q - p)).collect()
    };
    (
        lerp(&a.q, &b.q),
        lerp(&a.qd, &b.qd),
        lerp(&a.activation, &b.activation),
    )
}

/// The compression (m) at which a column carrying `share` holds the force
/// `force` (N) at rest on the smoothed column ([`Surface::column_smooth`],
/// increasing in the depth): by bisection, at most 10 m.
fn held_compression(surface: &Surface, share: f64, force: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 10.0);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if surface.column_smooth(share, mid, 0.0) < force {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Refines the shooting optimum `warm` (its recorded simulation, samples
/// present) by direct collocation with the default settings.
pub fn refine(problem: &Problem, warm: &Simulation) -> Result<Collocation, CollocationError> {
    refine_with(problem, warm, &Settings::default())
}

/// The collocation problem of a warm start, its initial point set.
fn build<'a>(
    problem: &'a Problem,
    warm: &Simulation,
    settings: &Settings,
) -> Result<Nlp<'a>, CollocationError> {
    let m = problem.model;
    let surface = problem.surface;
    let nj = problem.strength.len();
    if warm.samples.is_empty()
        || warm
            .samples
            .iter()
            .any(|s| s.qd.len() != m.n() || s.activation.len() != nj)
    {
        return Err(CollocationError::NoSamples);
    }
    let contacts = surface_contacts(m)?;
    let n = m.n();
    let fall_speed = (2.0 * m.gravity * problem.height).sqrt();
    let bed = surface.smooth_bed(m.total_mass, m.gravity, fall_speed);
    let nb = if bed.is_some() { contacts.len() } else { 0 };
    let nz = 2 * n + nj + nb;
    let times = settings.mesh.times(DURATION);
    let weight = m.total_mass * m.gravity;
    let fall = (weight * problem.height).max(1.0);
    let nc = contacts.len();
    let first = &warm.samples[0];
    let last = &warm.samples[warm.samples.len() - 1];
    let mut pos0 = vec![0.0; 2 * m.contacts.len()];
    let mut pos1 = vec![0.0; 2 * m.contacts.len()];
    if m.contact_positions(&first.q, &mut pos0).is_err()
        || m.contact_positions(&last.q, &mut pos1).is_err()
    {
        return Err(CollocationError::Evaluation);
    }
    let by = |pos: &[f64], axis: usize, min: bool| {
        let key = |k: &usize| pos[2 * contacts[*k].0 + axis];
        let it = 0..nc;
        if min {
            it.min_by(|a, b| key(a).total_cmp(&key(b))).unwrap_or(0)
        } else {
            it.max_by(|a, b| key(a).total_cmp(&key(b))).unwrap_or(0)
        }
    };
    let lowest = by(&pos0, 1, true);
    let (rear, fore) = (by(&pos1, 0, true), by(&pos1, 0, false));
    // The sets' initial guess: the rate-independent bed along the warm
    // start, each set just deep enough to hold its column's force at the
    // resistance.
    let share = 1.0 / nc as f64;
    let hold = bed.map_or(f64::INFINITY, |b| {
        held_compression(surface, share, b.resistance * share)
    });
    let mut set: Vec<f64> = vec![0.0; nb];
    let mut pos = vec![0.0; 2 * m.contacts.len()];
    let mut x_init = Vec::with_capacity(times.len() * nz + 1);
    for (k, &t) in times.iter().enumerate() {
        let (q, v, a) = warm_at(warm, t);
        if k > 0 && nb > 0 && m.contact_positions(&q, &mut pos).is_ok() {
            for (p, &(c, _)) in set.iter_mut().zip(&contacts) {
                *p = (*p).max(-pos[2 * c + 1] - hold);
            }
        }
        x_init.extend(q);
        x_init.extend(v);
        x_init.extend(a.iter().map(|a| a.clamp(-1.0, 1.0)));
        x_init.extend(&set);
    }
    x_init.push(0.0);
    let mut jmap = vec![0.0; nj * n];
    let mut unit = vec![0.0; n];
    let mut psi = vec![0.0; nj];
    for i in 0..n {
        unit.fill(0.0);
        unit[i] = 1.0;
        if m.joint_angles_of(&unit, &mut psi).is_err() {
            return Err(CollocationError::Evaluation);
        }
        for j in 0..nj {
            jmap[j * n + i] = psi[j];
        }
    }
    let core = Core {
        m,
        surface,
        strength: problem.strength,
        joints: problem.joints,
        share,
        contacts,
        weight,
        n,
        nj,
        bed,
        nb,
        nz,
        lowest,
        rear,
        fore,
        x0: first.q[n - 2],
        fall_speed,
        fall,
        rest: (0.01 * fall).max(1.0) / fall,
        fd_step: settings.jacobian_step,
        hessian_step: if bed.is_some() {
            BED_HESSIAN_STEP
        } else {
            HESSIAN_STEP
        },
        times,
        x_init,
        jmap,
    };
    let mut nlp = Nlp::new(core);
    // The warm start's peak on the smoothed contact, nodes and midpoints.
    let x = nlp.x_init.clone();
    if !nlp.outputs(&x) {
        return Err(CollocationError::Evaluation);
    }
    let warm_peak = peak(&nlp, &x, f64::INFINITY).0;
    let mut x_init = x;
    let si = nlp.s_index();
    x_init[si] = warm_peak;
    nlp.core.x_init = x_init;
    Ok(nlp)
}

/// [`refine`] with its settings: the problem solved on the graded mesh,
/// then, up to [`Settings::mesh_rounds`] times, every interval in which the
/// restarted re-integration finds more force than the collocation sees
/// ([`Settings::mesh_tolerance`]) split in two and the problem solved again
/// from the last solution, interpolated (cubic Hermite in q, v and the
/// sets, linear in the activations). A refinement that does not converge
/// leaves the last converged solution standing, and says so
/// ([`Collocation::refinement_failed`]).
pub fn refine_with(
    problem: &Problem,
    warm: &Simulation,
    settings: &Settings,
) -> Result<Collocation, CollocationError> {
    refine_reporting(problem, warm, settings, &|_| {})
}

/// [`refine_with`], saying to `progress` a line per solve (its status,
/// iterations, intervals and peak) and per refinement.
pub fn refine_reporting(
    problem: &Problem,
    warm: &Simulation,
    settings: &Settings,
    progress: &dyn Fn(&str),
) -> Result<Collocation, CollocationError> {
    let mut nlp = build(problem, warm, settings)?;
    let graded_intervals = nlp.nodes() - 1;
    let weight = nlp.weight;
    let warm_peak = nlp.x_init[nlp.s_index()];
    let mut options = SolverOptions {
        hessian_approximation_lbfgs: !settings.exact_hessian,
        tol: settings.tolerance,
        max_iter: settings.max_iterations,
        print_level: settings.print_level,
        // A small initial barrier keeps the hundreds of peak constraints'
        // barriers from pushing s far above the peak (s − F ≈ N·μ; ripopt:
        // Ipopt's adaptive barrier ignores it, see MU_INIT).
        mu_init: settings.mu_init,
        mu_strategy_adaptive: settings.adaptive_mu,
        max_wall_time: settings.max_seconds,
        // B = σI + V·Vᵀ − U·Uᵀ in the augmented system, not a dense B.
        use_low_rank_kkt: true,
        // The activations' bounds |a| ≤ 1 are strength: relaxed by at most
        // 1e-10, not Ipopt's 1e-8.
        bound_relax_factor: 1e-10,
        constr_viol_tol: CONSTRAINT_TOLERANCE,
        ..SolverOptions::default()
    };
    let t0 = std::time::Instant::now();
    let said = |r: &Solved, nlp: &Nlp| {
        progress(&format!(
            "collocation ({}): {} after {} iterations on {} intervals, peak bound {:.3} BW, {:.1} s",
            settings.solver.name(),
            r.status,
            r.iterations,
            nlp.nodes() - 1,
            r.x.get(nlp.s_index()).copied().unwrap_or(f64::NAN),
            t0.elapsed().as_secs_f64()
        ))
    };
    let mut r = solve(&nlp, &options, settings)?;
    said(&r, &nlp);
    let mut iterations = r.iterations;
    let mut refinements = 0;
    let mut refinement_failed = None;
    let (x, assembled, replay) = loop {
        let x = r.x.clone();
        if !nlp.outputs(&x) {
            return Err(CollocationError::Evaluation);
        }
        let assembled = assemble(&nlp, &x);
        let replay = reintegrate(&nlp, &x, &assembled.nodes);
        let mismatch = (replay.restarted - replay.collocated) / replay.collocated;
        if refinements == settings.mesh_rounds
            || !r.converged
            || mismatch.is_nan()
            || mismatch <= REINTEGRATION_TOLERANCE
        {
            break (x, assembled, replay);
        }
        let split = hidden_force(&nlp, &x, &replay, settings.mesh_tolerance);
        if split.is_empty() {
            break (x, assembled, replay);
        }
        if settings.max_seconds > 0.0 {
            let left = settings.max_seconds - t0.elapsed().as_secs_f64();
            if left < 1.0 {
                refinement_failed = Some("no time left for it".to_string());
                break (x, assembled, replay);
            }
            options.max_wall_time = left;
        }
        // From a converged solution: the bounds hardly pushed (the
        // activations at full strength stay there).
        options.bound_push = REMESH_BOUND_PUSH;
        options.bound_frac = REMESH_BOUND_PUSH;
        options.slack_bound_push = REMESH_BOUND_PUSH;
        options.slack_bound_frac = REMESH_BOUND_PUSH;
        let finer = nlp.split(&x, &split);
        progress(&format!(
            "collocation: re-integrated, the landing peaks {:+.1} % above the collocated peak; {} intervals split ({} → {})",
            100.0 * mismatch,
            split.len(),
            nlp.nodes() - 1,
            finer.nodes() - 1
        ));
        let next = solve(&finer, &options, settings)?;
        said(&next, &finer);
        iterations += next.iterations;
        if !next.converged {
            refinement_failed = Some(format!(
                "{} after {} iterations on {} intervals",
                next.status,
                next.iterations,
                finer.nodes() - 1
            ));
            break (x, assembled, replay);
        }
        nlp = finer;
        r = next;
        refinements += 1;
    };
    let solve_time = t0.elapsed().as_secs_f64();
    let (max_bw, t_peak) = peak(&nlp, &x, f64::INFINITY);
    let converged = r.converged;
    let Assembled {
        nodes,
        max_defect,
        utilization: util,
    } = assembled;
    let mut e = [0.0; 2];
    let last = &nodes[nodes.len() - 1];
    let final_kinetic = if nlp.m.energy(&last.q, &last.qd, &mut e).is_ok() {
        e[0]
    } else {
        f64::NAN
    };
    let kkt = r.primal.max(r.dual).max(r.compl);
    let shooting_peak_bw = warm.peak_vertical_grf_n / weight;
    let peak_bound = x[nlp.s_index()];
    let Replay {
        open: ri_peak,
        restarted: restarted_peak,
        worst: restarted_interval,
        collocated: coll_peak,
        collocated_span: coll_span_peak,
        ..
    } = replay;
    let max_set = nodes[nodes.len() - 1]
        .set_m
        .iter()
        .copied()
        .fold(0.0, f64::max);
    Ok(Collocation {
        solver: settings.solver,
        warm_start: WarmStart::Shooting,
        status: r.status,
        converged,
        iterations,
        solve_time_s: solve_time,
        intervals: nlp.nodes() - 1,
        graded_intervals,
        mesh_refinements: refinements,
        refinement_failed,
        peak_bound_bw: peak_bound,
        peak_bound_n: peak_bound * weight,
        max_vertical_grf_n: max_bw * weight,
        max_vertical_grf_bw: max_bw,
        time_to_peak_s: t_peak,
        primal_infeasibility: r.primal,
        dual_infeasibility: r.dual,
        complementarity: r.compl,
        kkt_residual: kkt,
        max_defect,
        shooting_peak_bw,
        warm_smooth_peak_bw: warm_peak,
        improved: converged && max_bw < shooting_peak_bw,
        strength_utilization_max: util,
        final_kinetic_j: final_kinetic,
        reintegrated_peak_n: ri_peak,
        reintegration_mismatch: (ri_peak - coll_span_peak) / coll_span_peak,
        restarted_peak_n: restarted_peak,
        restarted_peak_interval_s: restarted_interval,
        interval_mismatch: (restarted_peak - coll_peak) / coll_peak,
        bed_resistance_n: nlp.bed.map(|b| b.resistance),
        max_set_m: max_set,
        nodes,
    })
}

/// The bound push and fraction, for the variables and the slacks, of a
/// solve on a refined mesh (Ipopt's `bound_push`, `bound_frac`,
/// `slack_bound_push`, `slack_bound_frac`; default 10⁻²): the initial point
/// is a converged solution, interpolated. On the floor from 0.32 m the
/// refinements took 512 iterations at 10⁻⁸, 613 at the default.
const REMESH_BOUND_PUSH: f64 = 1e-8;

/// The problem solved by `settings.solver` (Ipopt with the stall rule of
/// `settings.stall`).
fn solve(
    nlp: &Nlp,
    options: &SolverOptions,
    settings: &Settings,
) -> Result<Solved, CollocationError> {
    Ok(match settings.solver {
        Solver::Ripopt => {
            let r = ripopt::solve(nlp, options);
            let d = &r.diagnostics;
            Solved {
                converged: matches!(r.status, SolveStatus::Optimal | SolveStatus::Acceptable),
                status: format!("{:?}", r.status),
                iterations: r.iterations,
                primal: d.final_primal_inf,
                dual: d.final_dual_inf,
                compl: d.final_compl,
                x: r.x,
            }
        }
        Solver::Ipopt => with_ipopt(nlp, options, settings.stall)?,
    })
}

/// The collocated landing's nodes at `x` (its outputs evaluated), its
/// largest unscaled defect and the largest |a|.
struct Assembled {
    nodes: Vec<Node>,
    max_defect: f64,
    utilization: f64,
}

fn assemble(nlp: &Nlp, x: &[f64]) -> Assembled {
    let (n, nz) = (nlp.n, nlp.nz);
    let mut nodes = Vec::with_capacity(nlp.nodes());
    let mut max_defect: f64 = 0.0;
    let mut util: f64 = 0.0;
    let vals = nlp.values.borrow();
    for (k, &t) in nlp.times.iter().enumerate() {
        let z = &x[k * nz..(k + 1) * nz];
        let (q, rest) = z.split_at(n);
        let (v, rest) = rest.split_at(n);
        let (a, p) = rest.split_at(nlp.nj);
        let b = &mut *nlp.buf.borrow_mut();
        let _ = nlp.dynamics(q, v, a, p, b);
        util = a.iter().fold(util, |u, a| u.max(a.abs()));
        nodes.push(Node {
            t_s: t,
            q: q.to_vec(),
            qd: v.to_vec(),
            activation: a.to_vec(),
            moments_nm: b.tau.clone(),
            strength_nm: b.avail.clone(),
            grf_y_n: b.fy.clone(),
            grf_x_n: b.fx.clone(),
            depth_m: nlp
                .contacts
                .iter()
                .map(|&(c, _)| -b.pos[2 * c + 1])
                .collect(),
            set_m: p.to_vec(),
        });
        if k + 1 < nlp.nodes() {
            let h = nlp.times[k + 1] - t;
            let z1 = &x[(k + 1) * nz..(k + 2) * nz];
            for i in 0..n {
                let dq = z1[i] - z[i] - 0.5 * h * (z[n + i] + z1[n + i]);
                let dv = z1[n + i] - z[n + i] - 0.5 * h * (vals.outs[k][i] + vals.outs[k + 1][i]);
                max_defect = max_defect.max(dq.abs()).max(dv.abs());
            }
            let (zs, of) = (nlp.z_set(), nlp.o_flow());
            for c in 0..nlp.nb {
                let dp = z1[zs + c]
                    - z[zs + c]
                    - 0.5 * h * (vals.outs[k][of + c] + vals.outs[k + 1][of + c]);
                max_defect = max_defect.max(dp.abs());
            }
        }
    }
    Assembled {
        nodes,
        max_defect,
        utilization: util,
    }
}

/// The intervals in which the restarted re-integration's largest force
/// exceeds the collocated force at the interval's nodes and midpoint by
/// more than `tolerance` times the collocated peak (`x`'s outputs
/// evaluated), each with the pieces to split it into: the trapezoid's
/// error falls with the step's square, so √(excess / tolerance) of them,
/// 2 to [`MAX_PIECES`].
fn hidden_force(nlp: &Nlp, x: &[f64], replay: &Replay, tolerance: f64) -> Vec<(usize, usize)> {
    let of = nlp.o_force();
    let bar = tolerance * replay.collocated;
    let vals = nlp.values.borrow();
    let outs = &vals.outs;
    let mut split = Vec::new();
    for (k, &r) in replay.per_interval.iter().enumerate() {
        let seen = outs[k][of]
            .max(outs[k + 1][of])
            .max(nlp.mid_force(&nlp.midpoint(x, outs, k)).unwrap_or(f64::NAN))
            * nlp.weight;
        let excess = r - seen;
        if excess > bar {
            let pieces = (excess / bar).sqrt().ceil() as usize;
            split.push((k, pieces.clamp(2, MAX_PIECES)));
        }
    }
    split
}

/// The most pieces one refinement splits an interval into.
const MAX_PIECES: usize = 4;

impl<'a> Nlp<'a> {
    /// The same problem with the intervals `split` (ascending, each with
    /// its number of equal pieces) split, its initial point `x` (outputs
    /// evaluated) interpolated: the new nodes take the cubic Hermite
    /// interpolant of q, v and the sets (from v, q̈ and ṗ at the ends) and
    /// the linear one of the activations.
    fn split(&self, x: &[f64], split: &[(usize, usize)]) -> Nlp<'a> {
        let (n, nz, zs, of) = (self.n, self.nz, self.z_set(), self.o_flow());
        let vals = self.values.borrow();
        let outs = &vals.outs;
        let added: usize = split.iter().map(|&(_, m)| m - 1).sum();
        let mut times = Vec::with_capacity(self.nodes() + added);
        let mut x_init = Vec::with_capacity((self.nodes() + added) * nz + 1);
        let mut next = split.iter().peekable();
        for (k, &t) in self.times.iter().enumerate() {
            times.push(t);
            x_init.extend_from_slice(&x[k * nz..(k + 1) * nz]);
            let Some(&&(_, pieces)) = next.peek().filter(|&&&(i, _)| i == k) else {
                continue;
            };
            next.next();
            let h = self.times[k + 1] - t;
            let (z0, z1) = (&x[k * nz..(k + 1) * nz], &x[(k + 1) * nz..(k + 2) * nz]);
            for j in 1..pieces {
                let th = j as f64 / pieces as f64;
                let (t2, t3) = (th * th, th * th * th);
                let (h00, h10) = (2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + th);
                let (h01, h11) = (3.0 * t2 - 2.0 * t3, t3 - t2);
                let hermite = |y0: f64, y1: f64, d0: f64, d1: f64| {
                    h00 * y0 + h01 * y1 + h * (h10 * d0 + h11 * d1)
                };
                times.push(t + th * h);
                x_init.extend((0..n).map(|i| hermite(z0[i], z1[i], z0[n + i], z1[n + i])));
                x_init.extend(
                    (0..n).map(|i| hermite(z0[n + i], z1[n + i], outs[k][i], outs[k + 1][i])),
                );
                x_init.extend((2 * n..zs).map(|i| z0[i] + th * (z1[i] - z0[i])));
                x_init.extend((0..self.nb).map(|c| {
                    hermite(z0[zs + c], z1[zs + c], outs[k][of + c], outs[k + 1][of + c])
                }));
            }
        }
        x_init.push(x[self.s_index()]);
        Nlp::new(Core {
            times,
            x_init,
            ..self.core.clone()
        })
    }
}

/// What either solver returns: the solution, its status, iterations and
/// final KKT measures.
struct Solved {
    x: Vec<f64>,
    status: String,
    converged: bool,
    iterations: usize,
    primal: f64,
    dual: f64,
    compl: f64,
}

/// The problem solved by Ipopt with ripopt's `options` carried over (the
/// tolerance, iterations, print level, initial barrier, its strategy,
/// wall-clock limit, bound relaxation and Hessian); the complementarity is the
/// final barrier parameter μ (Ipopt's intermediate callback does not
/// report it apart).
#[cfg(feature = "ipopt")]
fn with_ipopt(
    nlp: &Nlp,
    options: &SolverOptions,
    stall: Option<(usize, f64)>,
) -> Result<Solved, CollocationError> {
    use crate::ipopt::Opt;
    let opts = [
        // No banner on stdout (it would break --json).
        Opt::Str("sb", "yes"),
        Opt::Num("tol", options.tol),
        Opt::Num("constr_viol_tol", options.constr_viol_tol),
        Opt::Int(
            "max_iter",
            i32::try_from(options.max_iter).unwrap_or(i32::MAX),
        ),
        Opt::Int("print_level", i32::from(options.print_level)),
        Opt::Num("mu_init", options.mu_init),
        Opt::Str(
            "mu_strategy",
            if options.mu_strategy_adaptive {
                "adaptive"
            } else {
                "monotone"
            },
        ),
        Opt::Num("bound_relax_factor", options.bound_relax_factor),
        Opt::Num("bound_push", options.bound_push),
        Opt::Num("bound_frac", options.bound_frac),
        Opt::Num("slack_bound_push", options.slack_bound_push),
        Opt::Num("slack_bound_frac", options.slack_bound_frac),
        Opt::Str(
            "hessian_approximation",
            if options.hessian_approximation_lbfgs {
                "limited-memory"
            } else {
                "exact"
            },
        ),
    ];
    let limits = crate::ipopt::Limits {
        seconds: options.max_wall_time,
        stall,
    };
    let r = crate::ipopt::solve(nlp, &opts, limits).ok_or(CollocationError::Evaluation)?;
    Ok(Solved {
        converged: r.converged(),
        status: r.status_name.to_string(),
        iterations: r.iterations,
        primal: r.primal_infeasibility,
        dual: r.dual_infeasibility,
        compl: r.mu,
        x: r.x,
    })
}

#[cfg(not(feature = "ipopt"))]
fn with_ipopt(
    _: &Nlp,
    _: &SolverOptions,
    _: Option<(usize, f64)>,
) -> Result<Solved, CollocationError> {
    Err(CollocationError::NoIpopt)
}

/// The largest total vertical force (BW) over the nodes and midpoints at
/// `x` (its outputs evaluated) up to the time `span` (s; the midpoints of
/// intervals that end by then), and its time.
fn peak(nlp: &Nlp, x: &[f64], span: f64) -> (f64, f64) {
    let vals = nlp.values.borrow();
    let mut best = (f64::NEG_INFINITY, 0.0);
    for k in 0..nlp.nodes() {
        if nlp.times[k] > span + 1e-12 {
            break;
        }
        let f = vals.outs[k][nlp.o_force()];
        if f > best.0 {
            best = (f, nlp.times[k]);
        }
        if k + 1 < nlp.nodes() && nlp.times[k + 1] <= span + 1e-12 {
            let w = nlp.midpoint(x, &vals.outs, k);
            let f = nlp.mid_force(&w).unwrap_or(f64::NAN);
            if f > best.0 {
                best = (f, 0.5 * (nlp.times[k] + nlp.times[k + 1]));
            }
        }
    }
    best
}

/// The collocated landing re-integrated: RK4 with steps of at most
/// [`REINTEGRATION_STEP`] (or, on a bed, a fifth of the slider's
/// relaxation time [`SmoothBed::relaxation_time`] if shorter: RK4 is
/// stable below 2.78 of it), the activations
/// linear between the nodes, the same smoothed contact and regularised
/// bed, the sets p states beside q and q̇; once open loop
/// from the first node's state over [`REINTEGRATION_SPAN`] (errors
/// accumulate, and a standing body is unstable open loop), once restarted
/// from every node's state over its interval, through the whole landing
/// (what the mesh misses within one interval; a plateau of force can
/// reach past the open loop's span). The two re-integrated peaks (N, open
/// loop and restarted), the interval of the restarted peak (s) and the
/// collocated peaks over the same spans (nodes and midpoints, N) at the
/// solution `x` (its outputs evaluated).
fn reintegrate(nlp: &Nlp, x: &[f64], nodes: &[Node]) -> Replay {
    let (n, nb) = (nlp.n, nlp.nb);
    let ny = 2 * n + nb;
    let span = REINTEGRATION_SPAN.min(DURATION);
    let step = nlp.bed.map_or(REINTEGRATION_STEP, |b| {
        REINTEGRATION_STEP.min(0.2 * b.relaxation_time())
    });
    // At most 10⁷ steps over the landing (a 100 ns step): beyond, no replay.
    if !(1.0..=1e7).contains(&(DURATION / step).ceil()) {
        return Replay::NONE;
    }
    let act = |t: f64| -> Vec<f64> {
        let k = nlp
            .times
            .partition_point(|&x| x <= t)
            .clamp(1, nlp.times.len() - 1);
        let (t0, t1) = (nlp.times[k - 1], nlp.times[k]);
        let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let (a0, a1) = (&nodes[k - 1].activation, &nodes[k].activation);
        a0.iter().zip(a1).map(|(a, b)| a + w * (b - a)).collect()
    };
    let f = |t: f64, y: &[f64], dy: &mut [f64]| -> Option<f64> {
        let a = act(t);
        let b = &mut *nlp.buf.borrow_mut();
        let fy = nlp.dynamics(&y[..n], &y[n..2 * n], &a, &y[2 * n..], b)?;
        dy[..n].copy_from_slice(&y[n..2 * n]);
        dy[n..2 * n].copy_from_slice(&b.acc);
        dy[2 * n..].copy_from_slice(&b.flow[..nb]);
        Some(fy)
    };
    let (mut k1, mut k2, mut k3, mut k4) =
        (vec![0.0; ny], vec![0.0; ny], vec![0.0; ny], vec![0.0; ny]);
    let mut tmp = vec![0.0; ny];
    // RK4 of `y` over [t0, t1]; the largest vertical force on the way.
    let mut across = |y: &mut [f64], t0: f64, t1: f64| -> Option<f64> {
        let steps = ((t1 - t0) / step).ceil().max(1.0) as usize;
        let h = (t1 - t0) / steps as f64;
        let mut best = f64::NEG_INFINITY;
        for i in 0..steps {
            let t = t0 + i as f64 * h;
            best = best.max(f(t, y, &mut k1)?);
            let mut stage = |c: f64, from: &[f64], to: &mut [f64], tt: f64| -> Option<f64> {
                for j in 0..ny {
                    tmp[j] = y[j] + c * h * from[j];
                }
                f(tt, &tmp, to)
            };
            stage(0.5, &k1, &mut k2, t + 0.5 * h)?;
            stage(0.5, &k2, &mut k3, t + 0.5 * h)?;
            stage(1.0, &k3, &mut k4, t + h)?;
            for j in 0..ny {
                y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
        Some(best.max(f(t1, y, &mut k1)?))
    };
    let state = |k: usize| -> Vec<f64> {
        let nd = &nodes[k];
        nd.q.iter()
            .chain(&nd.qd)
            .chain(&nd.set_m)
            .copied()
            .collect()
    };
    if nodes.iter().any(|nd| nd.set_m.len() != nb) {
        return Replay::NONE;
    }
    let (mut open, mut restarted) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    let mut worst = [0.0; 2];
    let mut per_interval = Vec::with_capacity(nodes.len());
    let mut y = state(0);
    for k in 0..nodes.len() - 1 {
        let (t0, t1) = (nlp.times[k], nlp.times[k + 1]);
        if t0 < span - 1e-12 {
            open = open.max(across(&mut y, t0, t1.min(span)).unwrap_or(f64::NAN));
        }
        let mut yk = state(k);
        let r = across(&mut yk, t0, t1).unwrap_or(f64::NAN);
        per_interval.push(r);
        // An interval that cannot be integrated (NaN) is left out, as
        // `f64::max` leaves it out of the open loop's peak.
        if r > restarted {
            restarted = r;
            worst = [t0, t1];
        }
    }
    // The collocated peaks over the same spans.
    let collocated = peak(nlp, x, f64::INFINITY).0 * nlp.weight;
    let collocated_span = peak(nlp, x, span).0 * nlp.weight;
    Replay {
        open,
        collocated_span,
        restarted,
        worst,
        collocated,
        per_interval,
    }
}

/// What [`reintegrate`] finds (N): the open-loop replay's peak over
/// [`REINTEGRATION_SPAN`] and the collocated peak there, the restarted
/// replay's peak over the landing, the interval where that peaks (s), the
/// collocated peak over the landing, and the restarted replay's largest
/// force in each interval (NaN where it cannot be integrated).
struct Replay {
    open: f64,
    collocated_span: f64,
    restarted: f64,
    worst: [f64; 2],
    collocated: f64,
    per_interval: Vec<f64>,
}

impl Replay {
    /// No replay (a step that would not fit, or sets of the wrong size).
    const NONE: Replay = Replay {
        open: f64::NAN,
        collocated_span: f64::NAN,
        restarted: f64::NAN,
        worst: [f64::NAN; 2],
        collocated: f64::NAN,
        per_interval: Vec::new(),
    };
}

/// Solves A·X = B in place for a symmetric positive definite `a` (n × n,
/// row-major; overwritten by its Cholesky factor) and `b` (n × cols,
/// row-major; overwritten by X). `None` when a pivot is not positive.
fn cholesky_solve(a: &mut [f64], n: usize, b: &mut [f64], cols: usize) -> Option<()> {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        // Not positive, or NaN.
        if d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    // Forward and back substitution on whole rows of B (all its columns
    // at once).
    for i in 0..n {
        let (done, rest) = b.split_at_mut(i * cols);
        let bi = &mut rest[..cols];
        for k in 0..i {
            let l = a[i * n + k];
            for (v, &u) in bi.iter_mut().zip(&done[k * cols..(k + 1) * cols]) {
                *v -= l * u;
            }
        }
        let d = a[i * n + i];
        bi.iter_mut().for_each(|v| *v /= d);
    }
    for i in (0..n).rev() {
        let (head, tail) = b.split_at_mut((i + 1) * cols);
        let bi = &mut head[i * cols..];
        for k in i + 1..n {
            let l = a[k * n + i];
            for (v, &u) in bi.iter_mut().zip(&tail[(k - i - 1) * cols..(k - i) * cols]) {
                *v -= l * u;
            }
        }
        let d = a[i * n + i];
        bi.iter_mut().for_each(|v| *v /= d);
    }
    Some(())
}
