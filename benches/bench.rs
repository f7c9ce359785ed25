//! Runtime speed: `cargo bench -p touchdown`.
//!
//! - `inverse/generated`: one evaluation of the generated five-rod inverse
//!   dynamics, sines and cosines included;
//! - `inverse/newton_euler_nalgebra`: the generic runtime Newton–Euler of
//!   the tests (nalgebra, no allocation per call) on the same model;
//! - `optimize/*`: one landing optimization;
//! - `paper_process`: the whole `touchdown paper` process, report written.

use divan::black_box;
use touchdown::models::gymnast;

#[path = "../tests/it/ne.rs"]
mod ne;

fn main() {
    divan::main();
}

fn states() -> Vec<([f64; 7], [f64; 7], [f64; 7])> {
    let mut rng = ne::Rng(1);
    (0..64)
        .map(|_| {
            let (q, qd, qdd) = rng.state(5);
            (
                q.try_into().unwrap(),
                qd.try_into().unwrap(),
                qdd.try_into().unwrap(),
            )
        })
        .collect()
}

mod inverse {
    use super::*;

    /// Benches `f` on the 64 states in turn (so that no branch is learnt
    /// from a single state).
    pub(super) fn cycle<S, R>(bencher: divan::Bencher, s: &[S], mut f: impl FnMut(&S) -> R) {
        let mut i = 0;
        bencher.bench_local(|| {
            i = (i + 1) & 63;
            f(black_box(&s[i]))
        });
    }

    #[divan::bench(sample_count = 2000, sample_size = 500)]
    fn generated(bencher: divan::Bencher) {
        cycle(bencher, &states(), |(q, qd, qdd)| {
            gymnast::inverse_dynamics(q, qd, qdd)
        });
    }

    #[divan::bench(sample_count = 2000, sample_size = 500)]
    fn generated_f32(bencher: divan::Bencher) {
        let f32s = |a: [f64; 7]| a.map(|x| x as f32);
        let s: Vec<_> = states()
            .into_iter()
            .map(|(a, b, c)| (f32s(a), f32s(b), f32s(c)))
            .collect();
        cycle(bencher, &s, |(q, qd, qdd)| {
            gymnast::inverse_dynamics_f32(q, qd, qdd)
        });
    }

    #[divan::bench(sample_count = 2000, sample_size = 500)]
    fn newton_euler_nalgebra(bencher: divan::Bencher) {
        let src = include_str!("../model-spec/gymnast.toml");
        let body =
            ne::Body::from_spec(&touchdown_derive::parse("model-spec/gymnast.toml", src).unwrap());
        let mut w = ne::Workspace::new(body.n);
        let mut out = [0.0; 7];
        cycle(bencher, &states(), |(q, qd, qdd)| {
            body.inverse_into(&mut w, q, qd, qdd, &mut out);
            out
        });
    }
}

mod optimize {
    use super::*;
    use touchdown::optimize::{solve, Formulation, Problem};
    use touchdown::paper;

    fn problem(paper_body: bool, f: Formulation) -> Problem {
        let mb = touchdown::report::body_from_model(touchdown::models::find("gymnast").unwrap())
            .unwrap();
        let body = if paper_body {
            paper::fitted_body(mb.limits).0
        } else {
            mb
        };
        Problem::new(body, 5.0, f)
    }

    #[divan::bench]
    fn paper_formulation(bencher: divan::Bencher) {
        let p = problem(true, Formulation::Paper);
        bencher.bench(|| solve(black_box(&p)).peak);
    }

    #[divan::bench]
    fn physical_formulation(bencher: divan::Bencher) {
        let p = problem(true, Formulation::Physical);
        bencher.bench(|| solve(black_box(&p)).peak);
    }

    #[divan::bench]
    fn physical_formulation_gymnast_model(bencher: divan::Bencher) {
        let p = problem(false, Formulation::Physical);
        bencher.bench(|| solve(black_box(&p)).peak);
    }
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn paper_process() {
    let dir = std::env::temp_dir().join(format!("touchdown-bench-report-{}", std::process::id()));
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_touchdown"))
        .arg("paper")
        .arg("--out")
        .arg(&dir)
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
}

mod trig {
    use super::*;

    fn angles() -> Vec<f64> {
        let mut rng = ne::Rng(9);
        (0..64).map(|_| rng.range(-3.2, 3.2)).collect()
    }

    #[divan::bench(sample_count = 2000, sample_size = 500)]
    fn sincos_libm(bencher: divan::Bencher) {
        super::inverse::cycle(bencher, &angles(), |&x| libm::sincos(x));
    }

    #[divan::bench(sample_count = 2000, sample_size = 500)]
    fn sin_cos_std(bencher: divan::Bencher) {
        super::inverse::cycle(bencher, &angles(), |&x| x.sin_cos());
    }
}
