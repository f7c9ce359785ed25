//! Refines a saved plan by collocation (development aid):
//! `collocate MODEL SURFACE HEIGHT PLAN.json [PRINT_LEVEL]`.
use touchdown::collocation::{refine_with, Settings};
use touchdown::predict::Inputs;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let m = touchdown::models::find(&a[1]).expect("model");
    let inputs = Inputs::load(m, &a[2]).expect("inputs");
    let height: f64 = a[3].parse().expect("height");
    let text = std::fs::read_to_string(&a[4]).expect("plan file");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let plan: touchdown::simulate::Plan =
        serde_json::from_value(v.get("plan").cloned().unwrap_or(v)).expect("plan");
    let problem = inputs.problem(m, height, 1, 1);
    let s = problem.score(plan, 1.0, true).expect("score");
    let mut settings = Settings {
        print_level: a.get(5).map_or(0, |p| p.parse().unwrap_or(0)),
        exact_hessian: std::env::var_os("LBFGS").is_none(),
        ..Settings::default()
    };
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(v) = env("MU") {
        settings.mu_init = v;
    }
    settings.adaptive_mu = std::env::var_os("MONOTONE").is_none();
    if let Ok(m) = std::env::var("MESH") {
        let v: Vec<f64> = m.split(',').map(|x| x.parse().unwrap()).collect();
        settings.mesh = touchdown::collocation::Mesh {
            fine_step: v[0],
            fine_span: v[1],
            growth: v[2],
            max_step: v[3],
        };
    }
    if std::env::var_os("CHECK").is_some() {
        let e = touchdown::collocation::jacobian_check(&problem, &s.simulation, 40, &settings);
        println!("jacobian check: {e:?}");
        return;
    }
    let c = refine_with(&problem, &s.simulation, &s.plan, &settings).expect("refine");
    let mut j = serde_json::to_value(&c).unwrap();
    j.as_object_mut().unwrap().remove("nodes");
    println!("{}", serde_json::to_string_pretty(&j).unwrap());
}
