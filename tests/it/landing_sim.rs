//! The simulated landing against the paper's closed forms: a rigid single
//! rod dropped on the paper's three mats (Table 1) through the same
//! simulation code the gymnast uses, and the surfaces' data.

use touchdown::mat::{touchdown as closed_form, Fall, Mat};
use touchdown::models;
use touchdown::simulate::{Landing, Plan};
use touchdown::surface::{self, Surface};

fn rod_on(surface: &Surface, height: f64) -> touchdown::simulate::Simulation {
    let m = models::find("single_rod").unwrap();
    let plan = Plan {
        posture: vec![0.0],
        nodes: vec![0.0],
        activation: vec![],
        target: vec![],
        gains: vec![],
    };
    Landing {
        model: m,
        surface,
        strength: &[],
        strength_scale: 1.0,
        plan: &plan,
        height,
        duration: 0.6,
    }
    .simulate()
    .unwrap()
}

#[test]
fn the_surfaces_file_parses_and_names_its_surfaces() {
    let all = surface::parse(surface::SURFACES_FILE, surface::SURFACES_TOML).unwrap();
    let names: Vec<&str> = all.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        ["rigid", "paper-a", "paper-b", "paper-c", "competition"]
    );
    let err = surface::find("trampoline").unwrap_err().to_string();
    assert!(
        err.contains("trampoline") && err.contains("competition"),
        "{err}"
    );
    let bad = surface::parse(
        "bad.toml",
        "[[surface]]\nname = \"x\"\ntitle = \"\"\nsource = \"\"\nstiffness = \"-3 N/m\"\nfriction = \"1\"\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        bad.starts_with("bad.toml:5:13:") && bad.contains("> 0"),
        "{bad}"
    );
}

#[test]
fn a_rigid_rod_on_the_paper_mats_reproduces_table_1() {
    let m = models::find("single_rod").unwrap();
    let fall = Fall {
        mass: m.total_mass,
        height: 5.0,
        gravity: m.gravity,
    };
    for (name, mat) in [
        (
            "paper-a",
            Mat {
                stiffness: Some(32e3),
                elastic_limit: None,
                plastic: None,
            },
        ),
        (
            "paper-b",
            Mat {
                stiffness: None,
                elastic_limit: None,
                plastic: Some(0.1),
            },
        ),
        (
            "paper-c",
            Mat {
                stiffness: Some(32e3),
                elastic_limit: Some(0.12),
                plastic: Some(0.1),
            },
        ),
    ] {
        let want = closed_form(fall, mat).unwrap().reaction();
        let s = surface::find(name).unwrap();
        let sim = rod_on(&s, 5.0);
        let got = sim.peak_vertical_grf_n;
        let rel = (got - want).abs() / want;
        eprintln!(
            "{name}: simulated {got:.1} N, closed form {want:.1} N ({:+.3} %), {} steps",
            100.0 * (got / want - 1.0),
            sim.steps
        );
        assert!(
            rel <= 0.005,
            "{name}: simulated peak {got} N vs closed form {want} N"
        );
    }
}
