#![cfg_attr(not(feature = "std"), no_std)]
//! `touchdown`: the mechanics of a gymnast's touchdown (Kalachnikov,
//! Nyashin, Saratchev): mats, the optimal landing motion, and the ground
//! reaction and joint moments from code generated out of `model-spec/`.
//!
//! Without the `std` feature the crate is `no_std` and holds the generated
//! models, the mats, the landing kinematics and the optimizer; the paper
//! reproduction, the report and the CLI need `std`.
//!
//! The generated inverse dynamics of a model is a plain function of
//! (q, q̇, q̈); standing still, the ground carries the weight:
//!
//! ```
//! use touchdown::models::gymnast;
//! // φ1..φ5 (upright, foot flat), X_H, Y_H.
//! let q = [0.0, 0.0, 0.0, 0.0, core::f64::consts::FRAC_PI_2, 0.0, 0.86];
//! let u = gymnast::inverse_dynamics(&q, &[0.0; 7], &[0.0; 7]);
//! assert_eq!(gymnast::UNKNOWNS[1], "R_y");
//! assert!((u[1] - gymnast::TOTAL_MASS * gymnast::GRAVITY).abs() < 1e-9);
//! ```

mod math;

pub mod landing;
pub mod mat;
pub mod models;
pub mod optimize;
pub mod paper;

#[cfg(feature = "std")]
pub mod analysis;
#[cfg(feature = "std")]
pub mod cli;
#[cfg(feature = "std")]
pub mod collocation;
#[cfg(feature = "std")]
pub mod filter;
#[cfg(feature = "std")]
pub mod finite;
#[cfg(feature = "std")]
pub mod id;
#[cfg(feature = "std")]
pub mod input;
#[cfg(feature = "std")]
pub mod interchange;
#[cfg(feature = "ipopt")]
pub mod ipopt;
#[cfg(feature = "std")]
pub mod motion;
#[cfg(feature = "std")]
pub mod out_dir;
#[cfg(feature = "std")]
pub mod out_file;
#[cfg(feature = "std")]
mod out_path;
#[cfg(feature = "std")]
pub mod predict;
#[cfg(feature = "std")]
pub mod progress;
#[cfg(feature = "std")]
pub mod report;
#[cfg(feature = "std")]
pub mod simulate;
#[cfg(feature = "std")]
pub mod spec_model;
#[cfg(feature = "std")]
#[path = "../derive/src/spec/names.rs"]
mod spec_names;
pub mod strength;
#[cfg(feature = "std")]
pub mod surface;
#[cfg(feature = "std")]
mod svg;
#[cfg(feature = "std")]
pub mod sweep;
#[cfg(feature = "std")]
pub mod xml;
