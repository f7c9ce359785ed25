#![cfg_attr(not(feature = "std"), no_std)]
//! `touchdown`: the mechanics of a gymnast's touchdown (Kalachnikov,
//! Nyashin, Saratchev): mats, the optimal landing motion, and the ground
//! reaction and joint moments from code generated out of `model-spec/`.
//!
//! Without the `std` feature the crate is `no_std` and holds the generated
//! models, the mats, the landing kinematics and the optimizer; the paper
//! reproduction, the report and the CLI need `std`.

mod math;

pub mod landing;
pub mod mat;
pub mod models;
pub mod optimize;
pub mod paper;

#[cfg(feature = "std")]
pub mod cli;
#[cfg(feature = "std")]
pub mod report;
#[cfg(feature = "std")]
mod svg;
