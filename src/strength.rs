//! Joint strength: torque generators bounding each joint moment, after the
//! form used by Millard et al. (2016) and Anderson, Madigan & Nussbaum
//! (2007): τ_max(θ, ω) = τ_0 · f_θ(θ) · f_v(ω), one generator for the
//! extensors and one for the flexors of every joint.
//!
//! - θ is the joint's flexion angle (dorsiflexion at the ankle), zero at
//!   the anatomical neutral: θ = s·ψ + θ_0 with ψ the spec's relative joint
//!   angle (the coordinate the joint moment works on), s = ±1 and θ_0 given
//!   per joint in the spec.
//! - f_θ(θ) = 2^(−((θ − θ_peak)/w)²): 1 at the angle of peak torque, ½ at
//!   θ_peak ± w.
//! - f_v: Hill's hyperbola for shortening, f_v(v) = (1 − v/ω_max)/(1 +
//!   v/(k·ω_max)) with k set by f_v(ω_max/2) = the data's "tv at ½ω_max";
//!   for lengthening (eccentric, v < 0) a rise to the data's eccentric ratio,
//!   f_v = r − (r − 1)·e^(σ·v/ω_max), with σ matching the concentric slope
//!   at v = 0 (continuous and smooth at isometric).
//!
//! An activation a ∈ [−1, 1] (extensors for a > 0, flexors for a < 0) gives
//! the moment |a|·τ_max, so that a moment within strength is one with
//! |a| ≤ 1; the utilisation is |a|.

/// One muscle group's torque generator (both sides of a lumped joint
/// included).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Generator {
    /// Peak isometric moment τ_0 (N·m).
    pub peak: f64,
    /// Maximal shortening velocity ω_max (rad/s).
    pub max_velocity: f64,
    /// Flexion angle of the peak (rad).
    pub angle_at_peak: f64,
    /// Angular half-width w (rad).
    pub width: f64,
    /// τ_max at fast lengthening over isometric (≥ 1).
    pub eccentric: f64,
    /// f_v at ω_max/2 (in (0, ½)).
    pub half_velocity: f64,
}

impl Generator {
    /// f_θ at flexion angle `theta` (rad).
    #[inline]
    pub fn angle_factor(&self, theta: f64) -> f64 {
        let x = (theta - self.angle_at_peak) / self.width;
        (-(x * x) * core::f64::consts::LN_2).exp()
    }
    /// f_v at shortening velocity `v` (rad/s; negative: lengthening).
    #[inline]
    pub fn velocity_factor(&self, v: f64) -> f64 {
        let k = 0.5 / (0.5 / self.half_velocity - 1.0);
        let x = v / self.max_velocity;
        if x >= 0.0 {
            ((1.0 - x) / (1.0 + x / k)).max(0.0)
        } else {
            let r = self.eccentric;
            if r <= 1.0 {
                return 1.0;
            }
            let sigma = (1.0 + 1.0 / k) / (r - 1.0);
            r - (r - 1.0) * (sigma * x).exp()
        }
    }
    /// τ_max (N·m) at flexion angle `theta` and shortening velocity `v`.
    #[inline]
    pub fn max_moment(&self, theta: f64, v: f64) -> f64 {
        self.peak * self.angle_factor(theta) * self.velocity_factor(v)
    }
}

/// The strength of one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointStrength {
    /// Extensors (plantarflexors at the ankle): they decrease θ.
    pub extensors: Generator,
    /// Flexors (dorsiflexors at the ankle): they increase θ.
    pub flexors: Generator,
    /// s of θ = s·ψ + θ_0.
    pub sign: f64,
    /// θ_0 (rad).
    pub offset: f64,
    /// The anatomical range of θ (rad).
    pub range: (f64, f64),
}

impl JointStrength {
    /// The flexion angle θ and its rate from ψ and ψ̇.
    #[inline]
    pub fn flexion(&self, psi: f64, psi_rate: f64) -> (f64, f64) {
        (self.sign * psi + self.offset, self.sign * psi_rate)
    }
    /// The joint moment (N·m, the spec's convention: conjugate to ψ) of an
    /// activation `a` ∈ [−1, 1] at (ψ, ψ̇).
    #[inline]
    pub fn moment(&self, a: f64, psi: f64, psi_rate: f64) -> f64 {
        let (theta, omega) = self.flexion(psi, psi_rate);
        let a = a.clamp(-1.0, 1.0);
        // Moment in the flexion sense.
        let m_theta = if a >= 0.0 {
            -a * self.extensors.max_moment(theta, -omega)
        } else {
            -a * self.flexors.max_moment(theta, omega)
        };
        self.sign * m_theta
    }
    /// The strongest moment available (N·m, ≥ 0) against a moment `tau` at
    /// (ψ, ψ̇): the extensors' or the flexors', by the sign of `tau`.
    #[inline]
    pub fn available(&self, tau: f64, psi: f64, psi_rate: f64) -> f64 {
        let (theta, omega) = self.flexion(psi, psi_rate);
        // tau in the flexion sense: positive flexes.
        if self.sign * tau >= 0.0 {
            self.flexors.max_moment(theta, omega)
        } else {
            self.extensors.max_moment(theta, -omega)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn knee() -> Generator {
        // RBDL Millard2016 gymnast knee extension, one side.
        Generator {
            peak: 285.6,
            max_velocity: 19.2,
            angle_at_peak: 0.942,
            width: 0.510,
            eccentric: 1.133,
            half_velocity: 0.115,
        }
    }

    #[test]
    fn the_generator_meets_its_data_points() {
        let g = knee();
        assert!((g.max_moment(0.942, 0.0) - 285.6).abs() < 1e-9);
        assert!((g.angle_factor(0.942 + 0.510) - 0.5).abs() < 1e-12);
        assert!((g.velocity_factor(9.6) - 0.115).abs() < 1e-12);
        assert!(g.velocity_factor(19.2).abs() < 1e-12);
        assert!((g.velocity_factor(-1e3) - 1.133).abs() < 1e-9);
        // Smooth at isometric: the one-sided slopes agree.
        let h = 1e-6;
        let right = (g.velocity_factor(h) - 1.0) / h;
        let left = (1.0 - g.velocity_factor(-h)) / h;
        assert!(
            (right - left).abs() < 1e-3 * right.abs(),
            "{right} vs {left}"
        );
    }
}
