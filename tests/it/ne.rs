//! An independent planar Newton–Euler inverse dynamics and kinematics,
//! written from the spec's numbers with nalgebra and never from the derived
//! expressions. Shared by the tests and the benchmark (as the generic
//! runtime baseline).

#![allow(dead_code)]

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

    /// Proximal joints and centres of mass: positions, velocities and
    /// accelerations, and the contact point's position.
    pub fn kinematics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Kin {
        let n = self.n;
        let mut prox = vec![[Vector2::zeros(); 3]; n];
        let mut cm = vec![[Vector2::zeros(); 3]; n];
        let mut units = vec![[Vector2::zeros(); 3]; n];
        for i in 0..n {
            units[i] = self.unit(i, q[i], qd[i], qdd[i]);
            prox[i] = match self.parent[i] {
                None => [
                    Vector2::new(q[n], q[n + 1]),
                    Vector2::new(qd[n], qd[n + 1]),
                    Vector2::new(qdd[n], qdd[n + 1]),
                ],
                Some(p) => {
                    let a = self.attach[i];
                    [0, 1, 2].map(|k| prox[p][k] + units[p][k] * a)
                }
            };
            cm[i] = [0, 1, 2].map(|k| prox[i][k] + units[i][k] * self.com[i]);
        }
        let s = self.contact_segment;
        let contact = prox[s][0] + units[s][0] * self.contact_at;
        Kin { prox, cm, contact }
    }

    /// T + V from the kinematics [J].
    pub fn energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        let zero = vec![0.0; q.len()];
        let k = self.kinematics(q, qd, &zero);
        (0..self.n)
            .map(|i| {
                0.5 * self.mass[i] * k.cm[i][1].norm_squared()
                    + 0.5 * self.inertia[i] * qd[i] * qd[i]
                    + self.mass[i] * self.g * k.cm[i][0].y
            })
            .sum()
    }

    /// The Lagrangian L = T − V [J].
    pub fn lagrangian(&self, q: &[f64], qd: &[f64]) -> f64 {
        let zero = vec![0.0; q.len()];
        let k = self.kinematics(q, qd, &zero);
        (0..self.n)
            .map(|i| {
                0.5 * self.mass[i] * k.cm[i][1].norm_squared()
                    + 0.5 * self.inertia[i] * qd[i] * qd[i]
                    - self.mass[i] * self.g * k.cm[i][0].y
            })
            .sum()
    }

    fn subtree(&self, k: usize) -> Vec<usize> {
        (0..self.n)
            .filter(|&i| {
                let mut j = Some(i);
                while let Some(x) = j {
                    if x == k {
                        return true;
                    }
                    j = self.parent[x];
                }
                false
            })
            .collect()
    }

    /// Unknowns in the generated order: R_x, R_y, M_g, then the joint
    /// moments in segment order (each: the moment the parent exerts on the
    /// segment, positive in the sense of increasing φ).
    pub fn inverse(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        let k = self.kinematics(q, qd, qdd);
        let n = self.n;
        let kappa = |i: usize| -self.sigma[i];
        let gy = Vector2::new(0.0, self.g);
        let f: Vec<Vector2<f64>> = (0..n).map(|i| (k.cm[i][2] + gy) * self.mass[i]).collect();
        let spin: Vec<f64> = (0..n)
            .map(|i| self.inertia[i] * kappa(i) * qdd[i])
            .collect();
        let r: Vector2<f64> = f.iter().sum();
        // Physical (counter-clockwise) ground moment about the contact point.
        let mg: f64 = (0..n)
            .map(|i| Self::cross(k.cm[i][0] - k.contact, f[i]) + spin[i])
            .sum();
        let s = self.contact_segment;
        let mut out = vec![r.x, r.y, kappa(s) * mg];
        for j in 0..n {
            if !self.has_joint[j] {
                continue;
            }
            let p = k.prox[j][0];
            let sub = self.subtree(j);
            let mut tau: f64 = sub
                .iter()
                .map(|&i| Self::cross(k.cm[i][0] - p, f[i]) + spin[i])
                .sum();
            if sub.contains(&s) {
                tau -= Self::cross(k.contact - p, r) + mg;
            }
            out.push(kappa(j) * tau);
        }
        out
    }
}

pub struct Kin {
    pub prox: Vec<[Vector2<f64>; 3]>,
    pub cm: Vec<[Vector2<f64>; 3]>,
    pub contact: Vector2<f64>,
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
    /// A random state: angles in [−π, π], base in [−1, 1] m, rates and
    /// accelerations of either sign.
    pub fn state(&mut self, n_seg: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let nq = n_seg + 2;
        let q = (0..nq)
            .map(|i| {
                if i < n_seg {
                    self.range(-3.14159, 3.14159)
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
