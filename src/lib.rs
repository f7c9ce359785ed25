#![cfg_attr(not(feature = "std"), no_std)]
//! placeholder
pub mod models;
