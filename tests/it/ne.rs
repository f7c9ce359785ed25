//! An independent planar Newton–Euler inverse dynamics and kinematics,
//! written from the spec's numbers with nalgebra and never from the derived
//! expressions. Shared by the tests and the benchmark (as the generic
//! runtime baseline).

#![allow(dead_code, clippy::needless_range_loop)]

use nalgebra::Vector2;
use touchdown_derive::{Direction, Model};

/// The numbers of a parsed spec, as plain f64 arrays.
#[derive(Clone, Debug)]
pub struct Body {
    pub n: usize,
    pub parent: Vec<Option<usize>>,
    pub attach: Vec<f64>,
    pub sigma: Vec<f64>,
    pub mass: Vec<f64>,
    pub length: Vec<f64>,
    pub com: Vec<f64>,
    pub inertia: Vec<f64>,
    pub has_joint: Vec<bool>,
    pub contact_segment: usize,
    pub contact_at: f64,
    pub g: f64,
    /// For each segment, whether each segment lies in its subtree.
    pub in_subtree: Vec<Vec<bool>>,
}

/// Buffers for one evaluation, allocated once.
#[derive(Clone, Debug)]
pub struct Workspace {
    pub prox: Vec<[Vector2<f64>; 3]>,
    pub cm: Vec<[Vector2<f64>; 3]>,
    pub units: Vec<[Vector2<f64>; 3]>,
    pub force: Vec<Vector2<f64>>,
    pub spin: Vec<f64>,
    pub contact: Vector2<f64>,
}

impl Workspace {
    pub fn new(n: usize) -> Workspace {
        let z = [Vector2::zeros(); 3];
        Workspace {
            prox: vec![z; n],
            cm: vec![z; n],
            units: vec![z; n],
            force: vec![Vector2::zeros(); n],
            spin: vec![0.0; n],
            contact: Vector2::zeros(),
        }
    }
}

impl Body {
    pub fn from_spec(m: &Model) -> Body {
        let n = m.segments.len();
        Body {
            n,
            parent: m.segments.iter().map(|s| s.parent).collect(),
            attach: m
                .segments
                .iter()
                .map(|s| match (s.parent, s.attach) {
                    (None, _) => 0.0,
                    (Some(p), None) => m.segments[p].length.to_f64(),
                    (Some(_), Some(a)) => a.to_f64(),
                })
                .collect(),
            sigma: m
                .segments
                .iter()
                .map(|s| {
                    if s.direction == Direction::Up {
                        1.0
                    } else {
                        -1.0
                    }
                })
                .collect(),
            mass: m.segments.iter().map(|s| s.mass.to_f64()).collect(),
            length: m.segments.iter().map(|s| s.length.to_f64()).collect(),
            com: m.segments.iter().map(|s| s.com.to_f64()).collect(),
            inertia: m.segments.iter().map(|s| s.inertia.to_f64()).collect(),
            has_joint: m.segments.iter().map(|s| s.joint.is_some()).collect(),
            contact_segment: m.contacts[0].segment,
            contact_at: m.contacts[0].at.to_f64(),
            g: m.gravity.to_f64(),
            in_subtree: (0..n)
                .map(|k| {
                    (0..n)
                        .map(|i| {
                            let mut j = Some(i);
                            while let Some(x) = j {
                                if x == k {
                                    return true;
                                }
                                j = m.segments[x].parent;
                            }
                            false
                        })
                        .collect()
                })
                .collect(),
        }
    }

    fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
        a.x * b.y - a.y * b.x
    }

    /// Unit vector, its velocity and acceleration for segment i.
    fn unit(&self, i: usize, q: f64, w: f64, a: f64) -> [Vector2<f64>; 3] {
        let (s, c) = q.sin_cos();
        let sg = self.sigma[i];
        [
            Vector2::new(s, sg * c),
            Vector2::new(c * w, -sg * s * w),
            Vector2::new(c * a - s * w * w, sg * (-s * a - c * w * w)),
        ]
    }

    /// Proximal joints, centres of mass and unit vectors (position,
    /// velocity, acceleration) and the contact point, into `w`.
    pub fn kinematics(&self, w: &mut Workspace, q: &[f64], qd: &[f64], qdd: &[f64]) {
        let n = self.n;
        for i in 0..n {
            w.units[i] = self.unit(i, q[i], qd[i], qdd[i]);
            w.prox[i] = match self.parent[i] {
                None => [
                    Vector2::new(q[n], q[n + 1]),
                    Vector2::new(qd[n], qd[n + 1]),
                    Vector2::new(qdd[n], qdd[n + 1]),
                ],
                Some(p) => {
                    let a = self.attach[i];
                    [0, 1, 2].map(|k| w.prox[p][k] + w.units[p][k] * a)
                }
            };
            w.cm[i] = [0, 1, 2].map(|k| w.prox[i][k] + w.units[i][k] * self.com[i]);
        }
        let s = self.contact_segment;
        w.contact = w.prox[s][0] + w.units[s][0] * self.contact_at;
    }

    /// T and V from the kinematics [J].
    fn energies(&self, q: &[f64], qd: &[f64]) -> (f64, f64) {
        let mut w = Workspace::new(self.n);
        self.kinematics(&mut w, q, qd, &vec![0.0; q.len()]);
        let t = (0..self.n)
            .map(|i| {
                0.5 * self.mass[i] * w.cm[i][1].norm_squared()
                    + 0.5 * self.inertia[i] * qd[i] * qd[i]
            })
            .sum();
        let v = (0..self.n)
            .map(|i| self.mass[i] * self.g * w.cm[i][0].y)
            .sum();
        (t, v)
    }

    /// T + V [J].
    pub fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let (t, v) = self.energies(q, qd);
        t + v
    }

    /// The Lagrangian L = T − V [J].
    pub fn lagrangian(&self, q: &[f64], qd: &[f64]) -> f64 {
        let (t, v) = self.energies(q, qd);
        t - v
    }

    /// Unknowns in the generated order: R_x, R_y, M_g, then the joint
    /// moments in segment order (each: the moment the parent exerts on the
    /// segment, positive in the sense of increasing φ).
    pub fn inverse(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        let mut w = Workspace::new(self.n);
        let mut out = vec![0.0; self.n + 2];
        self.inverse_into(&mut w, q, qd, qdd, &mut out);
        out
    }

    /// [`Body::inverse`] without allocation: the forces each segment needs
    /// (m(a + g)), the ground reaction as their sum, the ground moment from
    /// the whole body's moment balance about the contact point, and each
    /// joint moment from the moment balance of its subtree about the joint.
    pub fn inverse_into(
        &self,
        w: &mut Workspace,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        out: &mut [f64],
    ) {
        self.kinematics(w, q, qd, qdd);
        let n = self.n;
        let gy = Vector2::new(0.0, self.g);
        let mut r = Vector2::zeros();
        for i in 0..n {
            w.force[i] = (w.cm[i][2] + gy) * self.mass[i];
            w.spin[i] = self.inertia[i] * -self.sigma[i] * qdd[i];
            r += w.force[i];
        }
        // Physical (counter-clockwise) ground moment about the contact point.
        let mut mg = 0.0;
        for i in 0..n {
            mg += Self::cross(w.cm[i][0] - w.contact, w.force[i]) + w.spin[i];
        }
        let s = self.contact_segment;
        out[0] = r.x;
        out[1] = r.y;
        out[2] = -self.sigma[s] * mg;
        let mut k = 3;
        for j in 0..n {
            if !self.has_joint[j] {
                continue;
            }
            let p = w.prox[j][0];
            let mut tau = 0.0;
            for i in 0..n {
                if self.in_subtree[j][i] {
                    tau += Self::cross(w.cm[i][0] - p, w.force[i]) + w.spin[i];
                }
            }
            if self.in_subtree[j][s] {
                tau -= Self::cross(w.contact - p, r) + mg;
            }
            out[k] = -self.sigma[j] * tau;
            k += 1;
        }
    }
}

/// A small deterministic generator (xorshift64*), so the tests need no crate.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    /// `n` values in [−scale, scale].
    pub fn vec(&mut self, n: usize, scale: f64) -> Vec<f64> {
        (0..n).map(|_| scale * (2.0 * self.next() - 1.0)).collect()
    }
    /// A random state: angles in [−π, π], base in [−1, 1] m, rates and
    /// accelerations of either sign.
    pub fn state(&mut self, n_seg: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let nq = n_seg + 2;
        let q = (0..nq)
            .map(|i| {
                if i < n_seg {
                    self.range(-std::f64::consts::PI, std::f64::consts::PI)
                } else {
                    self.range(-1.0, 1.0)
                }
            })
            .collect();
        let qd = (0..nq).map(|_| self.range(-6.0, 6.0)).collect();
        let qdd = (0..nq).map(|_| self.range(-60.0, 60.0)).collect();
        (q, qd, qdd)
    }
}
