//! The direct-collocation refinement of the landing: its Jacobian against
//! finite differences of its constraints, the bed it declines, and a solve
//! whose result the test checks itself: the trapezoidal defects from the
//! generated forward dynamics, the activations within strength, the peak
//! bound over every node's force and the peak below the warm start's.

use touchdown::collocation::{self, CollocationError, Mesh, Settings};
use touchdown::models::{self, Model};
use touchdown::predict::Inputs;
use touchdown::simulate::Simulation;

/// The nominal landing of the search (a shooting plan) from `height`,
/// recorded: the warm start.
fn warm(m: &'static Model, inputs: &Inputs, height: f64) -> Simulation {
    let problem = inputs.problem(m, height, 1, 1);
    problem
        .score(problem.nominal(), 1.0, true)
        .unwrap()
        .simulation
}

/// A coarse mesh for a debug build: 2 ms steps at the impact, to 50 ms.
const COARSE: Mesh = Mesh {
    fine_step: 2e-3,
    fine_span: 0.02,
    growth: 1.25,
    max_step: 0.05,
};

#[test]
fn the_collocation_jacobian_matches_finite_differences_of_its_constraints() {
    let m = models::find("gymnast").unwrap();
    for surface in ["competition", "rigid"] {
        let inputs = Inputs::load(m, surface).unwrap();
        let sim = warm(m, &inputs, 0.72);
        let settings = Settings {
            mesh: COARSE,
            ..Settings::default()
        };
        let problem = inputs.problem(m, 0.72, 1, 1);
        let e = collocation::jacobian_check(&problem, &sim, 60, &settings).unwrap();
        assert!(e < 1e-6, "{surface}: relative Jacobian error {e:e}");
    }
}

/// Every inner node's exact output Jacobian (the generated residual
/// Jacobian, the contact law in closed form) against central differences
/// of the node's outputs.
#[test]
fn the_exact_node_jacobians_match_central_differences() {
    let m = models::find("gymnast").unwrap();
    for surface in ["competition", "rigid"] {
        let inputs = Inputs::load(m, surface).unwrap();
        let sim = warm(m, &inputs, 0.72);
        let settings = Settings {
            mesh: COARSE,
            ..Settings::default()
        };
        let problem = inputs.problem(m, 0.72, 1, 1);
        let e = collocation::block_check(&problem, &sim, &settings).unwrap();
        assert!(e < 1e-5, "{surface}: relative node Jacobian error {e:e}");
    }
}

/// The Hessian by the chain rule through the nodes' outputs against
/// central differences of the Lagrangian's gradient (the analytic
/// Jacobian, itself checked above), with multipliers of both signs on
/// every kind of row.
#[test]
fn the_collocation_hessian_matches_differences_of_the_lagrangian_gradient() {
    let m = models::find("gymnast").unwrap();
    for surface in ["competition", "rigid"] {
        let inputs = Inputs::load(m, surface).unwrap();
        let sim = warm(m, &inputs, 0.72);
        let settings = Settings {
            mesh: COARSE,
            ..Settings::default()
        };
        let problem = inputs.problem(m, 0.72, 1, 1);
        let lambda = |r: usize| ((r * 7919) % 13) as f64 / 6.0 - 1.0;
        let e = collocation::hessian_check(&problem, &sim, 40, &settings, &lambda).unwrap();
        assert!(e < 1e-5, "{surface}: relative Hessian error {e:e}");
    }
}

#[test]
fn the_mesh_is_fine_at_impact_and_graded_to_its_largest_step() {
    let t = Mesh::DEFAULT.times(1.0);
    assert_eq!(t[0], 0.0);
    assert!((t[t.len() - 1] - 1.0).abs() < 1e-12);
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(h
        .iter()
        .all(|&h| h > 0.0 && h <= collocation::MAX_STEP + 1e-12));
    assert!((h[0] - collocation::FINE_STEP).abs() < 1e-12);
    // Growing by at most the factor (the last two steps may share a short
    // remainder).
    let inner = &h[..h.len() - 2];
    assert!(inner
        .windows(2)
        .all(|w| w[1] <= w[0] * collocation::GROWTH + 1e-12));
    assert!((50..=200).contains(&h.len()), "{} intervals", h.len());
}

#[test]
fn a_surface_with_a_plastic_bed_is_declined_by_name() {
    let m = models::find("gymnast").unwrap();
    let inputs = Inputs::load(m, "paper-c").unwrap();
    let problem = inputs.problem(m, 0.32, 1, 1);
    let s = problem.score(problem.nominal(), 1.0, true).unwrap();
    match collocation::refine(&problem, &s.simulation, &s.plan) {
        Err(e @ CollocationError::Bed { .. }) => assert!(e.to_string().contains("paper-c")),
        other => panic!("expected the bed's error, got {other:?}"),
    }
}

/// The competition mat from 0.32 m on a coarse mesh: converged, within
/// strength, the defects and the peak bound recomputed here from the
/// returned trajectory, the peak below the warm start's. About a minute in
/// a release build, far longer in a debug one (the Hessian by finite
/// differences of a finite-difference Jacobian):
/// `cargo test --release --test it collocation -- --include-ignored`.
#[test]
#[ignore = "about a minute in a release build, too slow for debug: cargo test --release --test it collocation -- --include-ignored"]
fn a_collocated_landing_satisfies_its_dynamics_and_bounds_its_peak() {
    let m = models::find("gymnast").unwrap();
    let inputs = Inputs::load(m, "competition").unwrap();
    let height = 0.32;
    let sim = warm(m, &inputs, height);
    let problem = inputs.problem(m, height, 1, 1);
    let plan = problem.nominal();
    let settings = Settings {
        mesh: COARSE,
        ..Settings::default()
    };
    let c = collocation::refine_with(&problem, &sim, &plan, &settings).unwrap();
    assert!(
        c.status == "Optimal" || c.status == "Acceptable",
        "status {}",
        c.status
    );
    assert!(c.kkt_residual < 1e-4, "KKT residual {}", c.kkt_residual);
    let weight = m.total_mass * m.gravity;
    let n = m.n();
    // The surface contacts: the load contacts (heel, toe) of the gymnast.
    let contacts: Vec<usize> = (0..m.contacts.len())
        .filter(|&k| m.contact_is_load[k])
        .collect();
    let share = 1.0 / contacts.len() as f64;
    let surface = &inputs.surface;
    let mut acc = Vec::new();
    let mut forces = Vec::new();
    for node in &c.nodes {
        assert!(node.activation.iter().all(|a| a.abs() <= 1.0 + 1e-9));
        let (q, v) = (&node.q, &node.qd);
        let mut pos = vec![0.0; 2 * m.contacts.len()];
        let mut vel = vec![0.0; 2 * m.contacts.len()];
        m.contact_positions(q, &mut pos).unwrap();
        m.contact_velocities(q, v, &mut vel).unwrap();
        let mut loads = vec![0.0; m.loads.len()];
        let mut total = 0.0;
        for &k in &contacts {
            let (off, count) = m.contact_load_ranges[k];
            assert_eq!(count, 3);
            let f = surface.column_smooth(share, -pos[2 * k + 1], -vel[2 * k + 1]);
            loads[off] = surface.friction_smooth(share, f, vel[2 * k]);
            loads[off + 1] = f;
            total += f;
        }
        forces.push(total);
        let mut psi = vec![0.0; m.joint_moments.len()];
        let mut psid = vec![0.0; m.joint_moments.len()];
        m.joint_angles_of(q, &mut psi).unwrap();
        m.joint_angles_of(v, &mut psid).unwrap();
        let tau: Vec<f64> = inputs
            .strength
            .iter()
            .enumerate()
            .map(|(j, g)| g.acting_smooth(node.activation[j], 1.0, psi[j], psid[j]).0)
            .collect();
        let mut qdd = vec![0.0; n];
        m.forward_dynamics(q, v, &tau, &loads, &mut qdd).unwrap();
        acc.push(qdd);
    }
    for (k, w) in c.nodes.windows(2).enumerate() {
        let h = w[1].t_s - w[0].t_s;
        for (i, (a0, a1)) in acc[k].iter().zip(&acc[k + 1]).enumerate() {
            let dq = w[1].q[i] - w[0].q[i] - 0.5 * h * (w[0].qd[i] + w[1].qd[i]);
            let dv = w[1].qd[i] - w[0].qd[i] - 0.5 * h * (a0 + a1);
            // The defects per unit time, as the NLP holds them (its rows
            // are the defects over h): a rate error of 1e-4 m/s or rad/s,
            // an acceleration error of 1e-5 g.
            assert!(
                dq.abs() / h <= 1e-4,
                "q defect {dq:e} over h = {h} s at node {k}, coordinate {i}"
            );
            assert!(
                dv.abs() / h <= 1e-4,
                "v defect {dv:e} over h = {h} s at node {k}, coordinate {i}"
            );
        }
    }
    for (k, f) in forces.iter().enumerate() {
        assert!(
            f / weight <= c.peak_bound_bw + 1e-6,
            "node {k}: {} BW above the bound {}",
            f / weight,
            c.peak_bound_bw
        );
    }
    let warm_peak = sim.peak_vertical_grf_n / weight;
    assert!(
        c.max_vertical_grf_bw <= warm_peak + 0.01,
        "collocated {} BW, warm start {warm_peak} BW",
        c.max_vertical_grf_bw
    );
}

/// The closed-form derivatives of the smoothed column and friction (the
/// collocation's exact Jacobian) against central differences of the
/// functions themselves, across the contact's onset, the bottoming of the
/// elastic layer and the damping's cut-off.
#[test]
fn the_smooth_contact_derivatives_match_central_differences() {
    let surfaces = touchdown::surface::surfaces().unwrap();
    let mut checked = 0;
    for s in surfaces.iter().filter(|s| s.bed.is_none()) {
        for &depth in &[-1e-3, -1e-4, 0.0, 1e-4, 5e-3, 0.05, 0.119, 0.12, 0.121, 0.3] {
            for &rate in &[-60.0, -50.0, -2.0, 0.0, 1.5, 8.0] {
                let (f, dd, dr) = s.column_smooth_d(0.5, depth, rate);
                assert_eq!(f, s.column_smooth(0.5, depth, rate));
                let h = 1e-7;
                let fd_d = (s.column_smooth(0.5, depth + h, rate)
                    - s.column_smooth(0.5, depth - h, rate))
                    / (2.0 * h);
                let fd_r = (s.column_smooth(0.5, depth, rate + 1e-5)
                    - s.column_smooth(0.5, depth, rate - 1e-5))
                    / 2e-5;
                let tol = |x: f64| 1e-5 * x.abs().max(1.0);
                assert!(
                    (dd - fd_d).abs() <= tol(fd_d),
                    "{} d={depth} r={rate}: ∂/∂depth {dd} vs {fd_d}",
                    s.name
                );
                assert!(
                    (dr - fd_r).abs() <= tol(fd_r),
                    "{} d={depth} r={rate}: ∂/∂rate {dr} vs {fd_r}",
                    s.name
                );
                for &vx in &[-0.5, -1e-3, 0.0, 2e-4, 0.3] {
                    let (fx, dn, dv) = s.friction_smooth_d(0.5, f, vx);
                    assert_eq!(fx, s.friction_smooth(0.5, f, vx));
                    let hn = 1e-6 * f.abs().max(1.0);
                    let fd_n = (s.friction_smooth(0.5, f + hn, vx)
                        - s.friction_smooth(0.5, f - hn, vx))
                        / (2.0 * hn);
                    let fd_v = (s.friction_smooth(0.5, f, vx + 1e-9)
                        - s.friction_smooth(0.5, f, vx - 1e-9))
                        / 2e-9;
                    if f > 1e-3 {
                        assert!(
                            (dn - fd_n).abs() <= tol(fd_n),
                            "{}: ∂fx/∂F {dn} vs {fd_n}",
                            s.name
                        );
                        assert!(
                            (dv - fd_v).abs() <= 1e-4 * fd_v.abs().max(1.0),
                            "{}: ∂fx/∂vx {dv} vs {fd_v}",
                            s.name
                        );
                    }
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 500, "{checked} cases");
    // A normal force far below the onset's softplus: finite derivatives.
    for s in surfaces.iter().filter(|s| s.bed.is_none()) {
        for f in [1e-300, 1e-30, 0.0] {
            let (fx, dn, dv) = s.friction_smooth_d(0.5, f, 0.3);
            assert!(
                fx.is_finite() && dn.is_finite() && dv.is_finite(),
                "{}: F = {f}",
                s.name
            );
        }
    }
}
