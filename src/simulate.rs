//! The landing simulated: the body of any spec falls from a height onto a
//! [`Surface`], with its joint moments from torque generators driven by an
//! activation [`Plan`], through the generated forward dynamics, integrated
//! by an error-controlled Dormand–Prince 5(4) method (`ode_solvers`).
//!
//! The contact points that meet the surface are the spec's load contacts
//! (heel, toe), or its reaction contacts if it has no load contact (the
//! single rod). Each carries a column of the surface ([`Surface::column`]):
//! the normal force and friction become the loads of the equations of
//! motion, so a foot can roll onto its toe or lift its heel off the mat.

use crate::models::Model;
use crate::strength::JointStrength;
use crate::surface::{Column, Surface};
use ode_solvers::{DVector, Dopri5, OutputType, System};
use std::cell::Cell;

/// An activation plan: the touchdown posture and, for every joint, a net
/// activation a(t) ∈ [−1, 1] (extensors > 0, flexors < 0), linear between
/// the nodes and held after the last.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plan {
    /// Segment angles φ at touchdown (rad), in segment order; a segment
    /// with two or more contact points is set level instead (its entry is
    /// ignored).
    pub posture: Vec<f64>,
    /// Node times (s after touchdown), increasing, from 0.
    pub nodes: Vec<f64>,
    /// activation[joint][node], joints in the model's joint order.
    pub activation: Vec<Vec<f64>>,
}

impl Plan {
    /// The activation of joint `j` at time `t`.
    #[inline]
    pub fn activation(&self, j: usize, t: f64) -> f64 {
        let a = &self.activation[j];
        let n = &self.nodes;
        if t <= n[0] {
            return a[0];
        }
        for k in 1..n.len() {
            if t <= n[k] {
                let s = (t - n[k - 1]) / (n[k] - n[k - 1]);
                return a[k - 1] + s * (a[k] - a[k - 1]);
            }
        }
        a[a.len() - 1]
    }
}

/// A landing to simulate.
#[derive(Clone)]
pub struct Landing<'a> {
    pub model: &'static Model,
    pub surface: &'a Surface,
    /// One per joint, in the model's joint order.
    pub strength: &'a [JointStrength],
    /// Strength scale (1: the spec's strength).
    pub strength_scale: f64,
    pub plan: &'a Plan,
    /// Drop height h (m): the touchdown speed is √(2gh).
    pub height: f64,
    /// Simulated time after touchdown (s).
    pub duration: f64,
}

/// One sample of a simulated landing.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Sample {
    pub t_s: f64,
    pub q: Vec<f64>,
    /// Vertical force of each surface contact (N).
    pub grf_y_n: Vec<f64>,
    /// Horizontal (friction) force of each surface contact (N).
    pub grf_x_n: Vec<f64>,
    /// Centre of pressure along x (m), `None` in flight.
    pub cop_m: Option<f64>,
    /// Largest depth of a contact point below the undeformed surface (m).
    pub compression_m: f64,
    /// Joint moments (N·m), in the model's joint order.
    pub moments_nm: Vec<f64>,
    /// |moment| / available strength per joint (the activation's size).
    pub utilization: Vec<f64>,
    /// Flexion angle of each joint (rad).
    pub flexion_rad: Vec<f64>,
}

/// A simulated landing.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Simulation {
    pub samples: Vec<Sample>,
    /// Names of the surface contacts, in the order of the samples' forces.
    pub contacts: Vec<String>,
    pub peak_vertical_grf_n: f64,
    pub time_to_peak_s: f64,
    pub max_compression_m: f64,
    /// Largest excursion of a joint beyond its anatomical range (rad, ≥ 0).
    pub range_violation_rad: f64,
    /// How far the elastic layer bottomed out beyond its thickness (m, ≥ 0).
    pub bottoming_m: f64,
    /// Kinetic energy at the end (J).
    pub final_kinetic_j: f64,
    /// Horizontal distance of the final centre of mass outside the support
    /// (between the surface contacts) (m, ≥ 0).
    pub final_balance_m: f64,
    /// Whether the integration ran to the end.
    pub completed: bool,
    pub steps: usize,
}

/// Why a landing cannot be simulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulateError {
    #[error("model {model}: contact {contact} lacks a force or moment input (a surface contact needs force x, force y and moment)")]
    ContactInputs {
        model: &'static str,
        contact: String,
    },
    #[error("model {model}: {what} has {got} entries, the model needs {want}")]
    PlanShape {
        model: &'static str,
        what: &'static str,
        got: usize,
        want: usize,
    },
    #[error("model {model}: the plan's node times must start at 0 s and increase")]
    PlanNodes { model: &'static str },
    #[error("model {model}: the plan holds a value that is not finite, or an activation outside [-1, 1]")]
    PlanValue { model: &'static str },
    #[error("model {model}: {joints} joints but strength data for {strength}")]
    Strength {
        model: &'static str,
        joints: usize,
        strength: usize,
    },
}

/// The contacts that meet the surface: (index in the model's contacts,
/// offset of its (fx, fy, m) loads).
fn surface_contacts(m: &'static Model) -> Result<Vec<(usize, usize)>, SimulateError> {
    let has_load = m.contact_is_load.iter().any(|&l| l);
    let mut out = Vec::new();
    for (c, name) in m.contacts.iter().enumerate() {
        if has_load && !m.contact_is_load[c] {
            continue;
        }
        let (start, count) = m.contact_load_ranges[c];
        if count != 3 {
            return Err(SimulateError::ContactInputs {
                model: m.name,
                contact: (*name).into(),
            });
        }
        out.push((c, start));
    }
    Ok(out)
}

struct Body<'a> {
    l: &'a Landing<'a>,
    contacts: Vec<(usize, usize)>,
    share: f64,
    /// The bed's resistance per column, once armed.
    resistance: Cell<f64>,
    /// At the last accepted step before the bed was armed: the largest
    /// compression above the bed (m) and the centre-of-mass speed (m/s), to
    /// find the speed at the instant the elastic layer is exhausted.
    before: Cell<(f64, f64)>,
    mass: f64,
}

/// Everything computed from one state.
struct Eval {
    qdd: Vec<f64>,
    set_rate: Vec<f64>,
    sample: Sample,
    bottomed_beyond: f64,
}

impl Body<'_> {
    fn eval(&self, t: f64, y: &[f64]) -> Option<Eval> {
        let m = self.l.model;
        let n = m.n();
        let (q, rest) = y.split_at(n);
        let (qd, set) = rest.split_at(n);
        let nc = m.contacts.len();
        let (mut pos, mut vel) = (vec![0.0; 2 * nc], vec![0.0; 2 * nc]);
        m.contact_positions(q, &mut pos).ok()?;
        m.contact_velocities(q, qd, &mut vel).ok()?;
        let nj = m.joint_moments.len();
        let (mut psi, mut psid) = (vec![0.0; nj], vec![0.0; nj]);
        m.joint_angles_of(q, &mut psi).ok()?;
        m.joint_angles_of(qd, &mut psid).ok()?;
        let mut loads = vec![0.0; m.loads.len()];
        let mut sample = Sample {
            t_s: t,
            q: q.to_vec(),
            grf_y_n: Vec::with_capacity(self.contacts.len()),
            grf_x_n: Vec::with_capacity(self.contacts.len()),
            cop_m: None,
            compression_m: 0.0,
            moments_nm: vec![0.0; nj],
            utilization: vec![0.0; nj],
            flexion_rad: vec![0.0; nj],
        };
        let mut set_rate = vec![0.0; self.contacts.len()];
        let (mut fsum, mut fx_sum) = (0.0, 0.0);
        let mut bottomed_beyond: f64 = 0.0;
        let surf = self.l.surface;
        for (k, &(c, off)) in self.contacts.iter().enumerate() {
            let depth = -pos[2 * c + 1];
            let mut col = Column {
                depth,
                depth_rate: -vel[2 * c + 1],
                set: set[k],
                resistance: self.resistance.get(),
            };
            let mut f = surf.column(self.share, col);
            if f.bottomed && !col.resistance.is_finite() && surf.bed.is_some() {
                // The bed starts to flow: its resistance from eq. (5) with
                // the centre-of-mass speed when the elastic layer ran out
                // (interpolated to the crossing within this step).
                let mut p = [0.0; 3];
                m.momentum(q, qd, &mut p).ok()?;
                let v = p[1] / self.mass;
                let limit = surf.elastic_limit.unwrap_or(0.0);
                let (e0, v0) = self.before.get();
                let e1 = depth - col.set;
                let v = if e0.is_finite() && e1 > e0 {
                    let s = ((limit - e0) / (e1 - e0)).clamp(0.0, 1.0);
                    v0 + s * (v - v0)
                } else {
                    v
                };
                let r = surf.resistance(self.mass, m.gravity, v) * self.share;
                self.resistance.set(r);
                col.resistance = r;
                f = surf.column(self.share, col);
            }
            if let Some(l) = surf.thickness() {
                bottomed_beyond = bottomed_beyond.max(depth - col.set - l);
            }
            let fx = if f.normal > 0.0 {
                surf.friction(self.share, f.normal, vel[2 * c])
            } else {
                0.0
            };
            loads[off] = fx;
            loads[off + 1] = f.normal;
            set_rate[k] = f.set_rate;
            sample.grf_y_n.push(f.normal);
            sample.grf_x_n.push(fx);
            sample.compression_m = sample.compression_m.max(depth.max(0.0));
            fsum += f.normal;
            fx_sum += f.normal * pos[2 * c];
        }
        if fsum > 0.0 {
            sample.cop_m = Some(fx_sum / fsum);
        }
        let mut tau = vec![0.0; nj];
        for j in 0..nj {
            let s = &self.l.strength[j];
            let a = self.l.plan.activation(j, t);
            tau[j] = self.l.strength_scale * s.moment(a, psi[j], psid[j]);
            sample.moments_nm[j] = tau[j];
            sample.utilization[j] = a.abs().min(1.0);
            sample.flexion_rad[j] = s.flexion(psi[j], psid[j]).0;
        }
        let mut qdd = vec![0.0; n];
        m.forward_dynamics(q, qd, &tau, &loads, &mut qdd).ok()?;
        Some(Eval {
            qdd,
            set_rate,
            sample,
            bottomed_beyond,
        })
    }
}

/// What the integration records, kept outside the solver.
struct Record {
    samples: Vec<Sample>,
    failed: Cell<bool>,
    range_violation: f64,
    bottoming: f64,
}

struct Ode<'a, 'r> {
    body: &'a Body<'a>,
    rec: &'r mut Record,
}

impl System<f64, DVector<f64>> for Ode<'_, '_> {
    fn system(&self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) {
        let n = self.body.l.model.n();
        match self.body.eval(t, y.as_slice()) {
            Some(e) => {
                for i in 0..n {
                    dy[i] = y[n + i];
                    dy[n + i] = e.qdd[i];
                }
                for (k, r) in e.set_rate.iter().enumerate() {
                    dy[2 * n + k] = *r;
                }
            }
            None => {
                self.rec.failed.set(true);
                dy.fill(0.0);
            }
        }
    }
    fn solout(&mut self, t: f64, y: &DVector<f64>, _dy: &DVector<f64>) -> bool {
        let Some(e) = self.body.eval(t, y.as_slice()) else {
            self.rec.failed.set(true);
            return true;
        };
        if !self.body.resistance.get().is_finite() {
            let m = self.body.l.model;
            let n = m.n();
            let mut p = [0.0; 3];
            let mut pos = vec![0.0; 2 * m.contacts.len()];
            let (q, qd) = (&y.as_slice()[..n], &y.as_slice()[n..2 * n]);
            if m.momentum(q, qd, &mut p).is_ok() && m.contact_positions(q, &mut pos).is_ok() {
                let e = self
                    .body
                    .contacts
                    .iter()
                    .enumerate()
                    .map(|(k, &(c, _))| -pos[2 * c + 1] - y[2 * n + k])
                    .fold(f64::NEG_INFINITY, f64::max);
                self.body.before.set((e, p[1] / self.body.mass));
            }
        }
        let r = &mut *self.rec;
        for (j, s) in self.body.l.strength.iter().enumerate() {
            let th = e.sample.flexion_rad[j];
            let out = (s.range.0 - th).max(th - s.range.1).max(0.0);
            r.range_violation = r.range_violation.max(out);
        }
        r.bottoming = r.bottoming.max(e.bottomed_beyond);
        r.samples.push(e.sample);
        // A body folded far beyond its range has collapsed: stop there.
        r.failed.get() || r.range_violation > 0.5
    }
}

impl Landing<'_> {
    /// The touchdown state: the plan's posture, the lowest surface contact
    /// on the surface, every point falling at √(2gh).
    pub fn touchdown(&self) -> Result<Vec<f64>, SimulateError> {
        let m = self.model;
        let n = m.n();
        let ns = m.segments.len();
        let model = m.name;
        if self.plan.posture.len() != ns {
            return Err(SimulateError::PlanShape {
                model,
                what: "posture",
                got: self.plan.posture.len(),
                want: ns,
            });
        }
        let contacts = surface_contacts(m)?;
        let mut q = vec![0.0; n];
        q[..ns].copy_from_slice(&self.plan.posture);
        for s in 0..ns {
            if contacts
                .iter()
                .filter(|c| m.contact_segments[c.0] == s)
                .count()
                >= 2
            {
                // Level: cos φ = 0, the root of the segment's range.
                let half = core::f64::consts::FRAC_PI_2;
                q[s] = if m.angle_max[s] >= half && m.angle_min[s] <= half {
                    half
                } else {
                    -half
                };
            }
        }
        let mut pos = vec![0.0; 2 * m.contacts.len()];
        let _ = m.contact_positions(&q, &mut pos);
        let low = contacts
            .iter()
            .map(|c| pos[2 * c.0 + 1])
            .fold(f64::INFINITY, f64::min);
        q[ns + 1] = -low;
        let mut y = vec![0.0; 2 * n + contacts.len()];
        y[..n].copy_from_slice(&q);
        y[n + ns + 1] = -(2.0 * m.gravity * self.height).sqrt();
        Ok(y)
    }

    fn check(&self) -> Result<(), SimulateError> {
        let m = self.model;
        let model = m.name;
        let nj = m.joint_moments.len();
        if self.strength.len() != nj {
            return Err(SimulateError::Strength {
                model,
                joints: nj,
                strength: self.strength.len(),
            });
        }
        let p = self.plan;
        if p.activation.len() != nj {
            return Err(SimulateError::PlanShape {
                model,
                what: "activation",
                got: p.activation.len(),
                want: nj,
            });
        }
        if p.nodes.is_empty() || p.nodes[0] != 0.0 || p.nodes.windows(2).any(|w| !(w[1] > w[0])) {
            return Err(SimulateError::PlanNodes { model });
        }
        for a in &p.activation {
            if a.len() != p.nodes.len() {
                return Err(SimulateError::PlanShape {
                    model,
                    what: "activation row",
                    got: a.len(),
                    want: p.nodes.len(),
                });
            }
        }
        let ok = p.posture.iter().chain(&p.nodes).all(|x| x.is_finite())
            && p.activation
                .iter()
                .flatten()
                .all(|a| a.is_finite() && a.abs() <= 1.0);
        if !ok {
            return Err(SimulateError::PlanValue { model });
        }
        Ok(())
    }

    /// Simulates the landing.
    pub fn simulate(&self) -> Result<Simulation, SimulateError> {
        self.check()?;
        let m = self.model;
        let y0 = self.touchdown()?;
        let contacts = surface_contacts(m)?;
        let names = contacts
            .iter()
            .map(|c| m.contacts[c.0].to_string())
            .collect();
        let share = 1.0 / contacts.len() as f64;
        let body = Body {
            l: self,
            contacts,
            share,
            resistance: Cell::new(f64::INFINITY),
            before: Cell::new((f64::NAN, 0.0)),
            mass: m.total_mass,
        };
        let mut rec = Record {
            samples: Vec::new(),
            failed: Cell::new(false),
            range_violation: 0.0,
            bottoming: 0.0,
        };
        if let Some(e) = body.eval(0.0, &y0) {
            rec.samples.push(e.sample);
        }
        let ode = Ode {
            body: &body,
            rec: &mut rec,
        };
        let h_max = 2e-3;
        let mut solver = Dopri5::from_param(
            ode,
            0.0,
            self.duration,
            0.0,
            DVector::from_vec(y0),
            1e-7,
            1e-9,
            0.9,
            0.04,
            0.2,
            10.0,
            h_max,
            1e-5,
            200_000,
            1000,
            OutputType::Sparse,
        );
        let stats = solver.integrate();
        let steps = stats.as_ref().map_or(0, |s| s.accepted_steps as usize);
        let last_t = solver.x_out().last().copied().unwrap_or(0.0);
        let last_y: Vec<f64> = solver
            .y_out()
            .last()
            .map(|v| v.as_slice().to_vec())
            .unwrap_or_default();
        drop(solver);
        let ode = rec;
        let completed = stats.is_ok() && !ode.failed.get() && last_t >= self.duration - 1e-9;
        let (mut peak, mut t_peak, mut comp) = (0.0f64, 0.0, 0.0f64);
        for s in &ode.samples {
            let f: f64 = s.grf_y_n.iter().sum();
            if f > peak {
                peak = f;
                t_peak = s.t_s;
            }
            comp = comp.max(s.compression_m);
        }
        let (kinetic, balance) = final_state(m, &last_y, &ode.samples);
        Ok(Simulation {
            contacts: names,
            peak_vertical_grf_n: peak,
            time_to_peak_s: t_peak,
            max_compression_m: comp,
            range_violation_rad: ode.range_violation,
            bottoming_m: ode.bottoming.max(0.0),
            final_kinetic_j: kinetic,
            final_balance_m: balance,
            completed,
            steps,
            samples: ode.samples,
        })
    }
}

/// Kinetic energy and the centre of mass's distance outside the support at
/// the end of a simulation.
fn final_state(m: &'static Model, y: &[f64], samples: &[Sample]) -> (f64, f64) {
    let n = m.n();
    if y.len() < 2 * n {
        return (f64::INFINITY, f64::INFINITY);
    }
    let (q, qd) = (&y[..n], &y[n..2 * n]);
    let mut e = [0.0; 2];
    let mut c = [0.0; 2];
    if m.energy(q, qd, &mut e).is_err() || m.centre_of_mass(q, &mut c).is_err() {
        return (f64::INFINITY, f64::INFINITY);
    }
    let mut pos = vec![0.0; 2 * m.contacts.len()];
    let _ = m.contact_positions(q, &mut pos);
    let in_contact = samples
        .last()
        .map(|s| s.grf_y_n.iter().any(|&f| f > 0.0))
        .unwrap_or(false);
    let xs: Vec<f64> = (0..m.contacts.len()).map(|c| pos[2 * c]).collect();
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let outside = if in_contact {
        (lo - c[0]).max(c[0] - hi).max(0.0)
    } else {
        f64::INFINITY
    };
    (e[0], outside)
}
