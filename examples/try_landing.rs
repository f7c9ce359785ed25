use touchdown::models;
use touchdown::simulate::{Landing, Plan};
use touchdown::strength::{Generator, JointStrength};
use touchdown::surface;

fn g(peak: f64, w: f64, ap: f64, wd: f64, ecc: f64, half: f64) -> Generator {
    Generator {
        peak: 2.0 * peak,
        max_velocity: w,
        angle_at_peak: ap,
        width: wd,
        eccentric: ecc,
        half_velocity: half,
    }
}

fn main() {
    let m = models::find("gymnast").unwrap();
    // joints in order: shoulder (arms), hip (thigh), knee (shank), ankle (foot)
    let st = [
        JointStrength {
            extensors: g(127.4, 16.2, 2.147, 1.831, 1.1, 0.25),
            flexors: g(91.1, 19.1, 0.89, 1.29, 1.23, 0.25),
            sign: -1.0,
            offset: std::f64::consts::PI,
            range: (-1.0, 3.5),
        },
        JointStrength {
            extensors: g(175.7, 9.02, 1.065, 1.059, 1.1, 0.164),
            flexors: g(157.3, 9.18, 0.733, 1.22, 1.119, 0.25),
            sign: 1.0,
            offset: 0.0,
            range: (-0.35, 2.3),
        },
        JointStrength {
            extensors: g(285.6, 19.2, 0.942, 0.51, 1.133, 0.115),
            flexors: g(98.8, 16.6, 1.03, 1.11, 1.12, 0.197),
            sign: -1.0,
            offset: 0.0,
            range: (0.0, 2.6),
        },
        JointStrength {
            extensors: g(127.6, 11.8, 0.408, 0.661, 1.159, 0.411),
            flexors: g(44.3, 17.3, -0.187, 0.609, 1.266, 0.112),
            sign: 1.0,
            offset: -std::f64::consts::FRAC_PI_2,
            range: (-0.87, 0.6),
        },
    ];
    let h: f64 = std::env::args().nth(1).map_or(0.5, |s| s.parse().unwrap());
    let sname = std::env::args().nth(2).unwrap_or("rigid".into());
    let s = surface::find(&sname).unwrap();
    let plan = Plan {
        posture: vec![0.1, 0.0, 0.3, -0.3, 1.57],
        nodes: vec![0.0, 0.1, 0.3],
        activation: vec![
            vec![0.0, 0.0, 0.0],
            vec![0.8, 1.0, 0.5],
            vec![1.0, 1.0, 0.6],
            vec![0.8, 1.0, 0.5],
        ],
        target: vec![],
        gains: vec![],
    };
    let l = Landing {
        model: m,
        surface: &s,
        strength: &st,
        strength_scale: 1.0,
        plan: &plan,
        height: h,
        duration: 1.0,
    };
    if std::env::args().nth(3).is_some() {
        let p = touchdown::predict::Problem {
            model: m,
            surface: &s,
            strength: &st,
            height: h,
            evaluations: 1500,
            starts: 2,
        };
        let t = std::time::Instant::now();
        let r = p.solve().unwrap();
        eprintln!("predict {:?}: {} evals, peak {:.2} BW feasible {} viol {:.3} spread {:?} need {:?} peaks {:?}", t.elapsed(), r.evaluations, r.best.peak_bw, r.best.feasible, r.best.violation, r.starts_spread, r.strength_needed, r.start_peaks_bw);
        let sim = &r.best.simulation;
        println!(
            "range {:.3}; KE {:.2}; bal {:.3}; comp {:.3} bottom {:.3} completed {} t_peak {:.3}",
            sim.range_violation_rad,
            sim.final_kinetic_j,
            sim.final_balance_m,
            sim.max_compression_m,
            sim.bottoming_m,
            sim.completed,
            sim.time_to_peak_s
        );
        println!("plan {:?}", r.best.plan);
        for s in sim.samples.iter().step_by((sim.samples.len() / 15).max(1)) {
            println!(
                "t {:.3} F {:?} m {:?} flex {:?}",
                s.t_s,
                s.grf_y_n.iter().map(|x| x.round()).collect::<Vec<_>>(),
                s.moments_nm.iter().map(|x| x.round()).collect::<Vec<_>>(),
                s.flexion_rad
                    .iter()
                    .map(|x| (x * 100.0).round() / 100.0)
                    .collect::<Vec<_>>()
            );
        }
        return;
    }
    let t = std::time::Instant::now();
    let sim = l.simulate().unwrap();
    eprintln!("{:?}", t.elapsed());
    println!("peak {:.1} N = {:.2} BW at {:.4} s; steps {}; completed {}; range {:.3}; KE {:.2}; bal {:.3}; comp {:.3}", sim.peak_vertical_grf_n, sim.peak_vertical_grf_n / (m.total_mass*9.81), sim.time_to_peak_s, sim.steps, sim.completed, sim.range_violation_rad, sim.final_kinetic_j, sim.final_balance_m, sim.max_compression_m);
    for s in sim.samples.iter().step_by((sim.samples.len() / 15).max(1)) {
        println!(
            "t {:.3} F {:?} m {:?} flex {:?}",
            s.t_s,
            s.grf_y_n.iter().map(|x| x.round()).collect::<Vec<_>>(),
            s.moments_nm.iter().map(|x| x.round()).collect::<Vec<_>>(),
            s.flexion_rad
                .iter()
                .map(|x| (x * 100.0).round() / 100.0)
                .collect::<Vec<_>>()
        );
    }
}
#[allow(dead_code)]
fn unused() {}
