use std::time::Instant;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let src = std::fs::read_to_string(&path).unwrap();
    let t = Instant::now();
    let m = touchdown_derive::parse("chain.toml", &src).unwrap();
    let t1 = t.elapsed();
    let eq = touchdown_derive::derive(&m).unwrap();
    let t2 = t.elapsed();
    let tt: usize = eq.kinetic.terms().len();
    let te: usize = eq.lagrange.iter().map(|l| l.lhs.terms().len()).sum();
    let tall: usize = eq
        .lagrange
        .iter()
        .map(|l| {
            l.lhs.terms().len()
                + l.momentum.terms().len()
                + l.momentum_rate.terms().len()
                + l.dl_dq.terms().len()
        })
        .sum();
    let stats = touchdown_derive::code_stats(&eq);
    let t3 = t.elapsed();
    let (rust, _) = touchdown_derive::emit_rust(&eq);
    let t4 = t.elapsed();
    let audit = touchdown_derive::emit_audit(&eq, &stats);
    let t5 = t.elapsed();
    println!("parse {:?} derive {:?} cse {:?} emit_rust {:?} audit {:?}; T {} E {} all {} ops {} rs {} md {}", t1, t2-t1, t3-t2, t4-t3, t5-t4, tt, te, tall, stats.ops, rust.len(), audit.len());
}
