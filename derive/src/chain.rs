//! A family of test bodies: serial chains of any length, for the scale
//! benchmarks and tests (`derive/benches/derive.rs`, the scale tests).

/// The spec of a serial chain of `n` upright segments `s0 … s{n−1}` standing
/// on its base point `b`, with varied masses, lengths and inertias, a joint
/// moment `m{i}` at every joint and the contact (R_x, R_y, M_g) at the base.
pub fn chain_spec(n: usize) -> String {
    let mut s = String::from("[model]\nname = \"chain\"\nsource = \"bench\"\ngravity = \"9.81 m/s^2\"\n[base]\nname = \"b\"\nx = \"X\"\ny = \"Y\"\n");
    for i in 0..n {
        let parent = if i == 0 {
            "b".to_string()
        } else {
            format!("s{}", i - 1)
        };
        s.push_str(&format!(
            "[[segment]]\nname = \"s{i}\"\nparent = \"{parent}\"\ndirection = \"up\"\nangle = \"q{i}\"\nmass = \"{}.5 kg\"\nlength = \"0.{} m\"\ncom = \"0.2 m\"\ninertia = \"0.0{} kg m^2\"\n",
            1 + i % 3,
            4 + i % 5,
            1 + i % 7
        ));
        if i > 0 {
            s.push_str(&format!(
                "joint = {{ name = \"j{i}\", moment = \"m{i}\" }}\n"
            ));
        }
    }
    s.push_str("[[contact]]\nsegment = \"s0\"\nat = \"0 m\"\nforce_x = \"Rx\"\nforce_y = \"Ry\"\nmoment = \"Mg\"\n");
    s
}
