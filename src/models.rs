//! The models generated from `model-spec/` at build time, and a registry
//! that finds them by name.
//!
//! Each `models::NAME` module is the generated file `generated/NAME.rs`
//! (compiled from `OUT_DIR`, where `build.rs` writes the same text). The
//! registry's [`Model`] gives the runtime name-based access to every
//! model's constants and evaluators.

/// A slice-based evaluator: (q, q̇, q̈, out) → whether the lengths fit.
type Evaluator = fn(&[f64], &[f64], &[f64], &mut [f64]) -> bool;

/// A generated model, for the runtime: constants and evaluators.
#[derive(Clone, Copy)]
pub struct Model {
    pub name: &'static str,
    pub spec: &'static str,
    pub coordinates: &'static [&'static str],
    pub coordinate_units: &'static [&'static str],
    pub unknowns: &'static [&'static str],
    pub unknown_units: &'static [&'static str],
    pub segments: &'static [&'static str],
    pub joints: &'static [&'static str],
    pub parent: &'static [Option<usize>],
    pub attach: &'static [f64],
    pub length: &'static [f64],
    pub com: &'static [f64],
    pub mass: &'static [f64],
    pub direction: &'static [f64],
    pub angle_min: &'static [f64],
    pub angle_max: &'static [f64],
    pub contact_segment: usize,
    pub contact_at: f64,
    pub total_mass: f64,
    pub gravity: f64,
    pub mass_coefficients: &'static [f64],
    pub operations: usize,
    inverse: Evaluator,
    residuals: Evaluator,
}

/// A state or output slice whose length is not the model's `N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LengthMismatch {
    pub expected: usize,
}

impl Model {
    /// Number of coordinates (= number of unknowns).
    #[inline]
    pub fn n(&self) -> usize {
        self.coordinates.len()
    }
    /// The unknowns (see [`Model::unknowns`]) from q, q̇, q̈ into `out`.
    #[inline]
    pub fn inverse_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        out: &mut [f64],
    ) -> Result<(), LengthMismatch> {
        self.call(self.inverse, q, qd, qdd, out)
    }
    /// The Lagrange left sides E_q (free motion: all zero) into `out`.
    #[inline]
    pub fn residuals(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        out: &mut [f64],
    ) -> Result<(), LengthMismatch> {
        self.call(self.residuals, q, qd, qdd, out)
    }
    #[inline]
    fn call(
        &self,
        f: Evaluator,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        out: &mut [f64],
    ) -> Result<(), LengthMismatch> {
        if f(q, qd, qdd, out) {
            Ok(())
        } else {
            Err(LengthMismatch { expected: self.n() })
        }
    }
    /// Index of a coordinate by name.
    pub fn coordinate(&self, name: &str) -> Option<usize> {
        self.coordinates.iter().position(|c| *c == name)
    }
    /// Index of an unknown by name.
    pub fn unknown(&self, name: &str) -> Option<usize> {
        self.unknowns.iter().position(|c| *c == name)
    }
    /// Index of a segment by name.
    pub fn segment(&self, name: &str) -> Option<usize> {
        self.segments.iter().position(|c| *c == name)
    }
}

/// A generated `fn(&[f64; N], …) -> [f64; N]` as an [`Evaluator`].
macro_rules! slice_fn {
    ($f:path, $n:expr) => {
        |q, qd, qdd, out| {
            let (Ok(q), Ok(qd), Ok(qdd)) = (q.try_into(), qd.try_into(), qdd.try_into()) else {
                return false;
            };
            let Some(out) = out.get_mut(..$n) else {
                return false;
            };
            out.copy_from_slice(&$f(q, qd, qdd));
            true
        }
    };
}

macro_rules! registry {
    ($($m:ident,)*) => {
        /// Every generated model, sorted by spec file name.
        pub static MODELS: &[Model] = &[$(Model {
            name: $m::NAME,
            spec: $m::SPEC,
            coordinates: &$m::COORDINATES,
            coordinate_units: &$m::COORDINATE_UNITS,
            unknowns: &$m::UNKNOWNS,
            unknown_units: &$m::UNKNOWN_UNITS,
            segments: &$m::SEGMENTS,
            joints: &$m::JOINTS,
            parent: &$m::PARENT,
            attach: &$m::ATTACH,
            length: &$m::LENGTH,
            com: &$m::COM,
            mass: &$m::MASS,
            direction: &$m::DIRECTION,
            angle_min: &$m::ANGLE_MIN,
            angle_max: &$m::ANGLE_MAX,
            contact_segment: $m::CONTACT_SEGMENT,
            contact_at: $m::CONTACT_AT,
            total_mass: $m::TOTAL_MASS,
            gravity: $m::GRAVITY,
            mass_coefficients: &$m::MASS_COEFFICIENTS,
            operations: $m::OPERATIONS,
            inverse: slice_fn!($m::inverse_dynamics, $m::N),
            residuals: slice_fn!($m::residuals, $m::N),
        },)*];
    };
}

include!(concat!(env!("OUT_DIR"), "/models.rs"));

/// The model with this name, if the build generated one.
pub fn find(name: &str) -> Option<&'static Model> {
    MODELS.iter().find(|m| m.name == name)
}
