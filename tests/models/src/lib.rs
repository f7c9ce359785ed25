//! The test specs of `tests/data/specs/` (a seven-segment tree, two
//! segments at the base point, contacts in the middle of segments, load
//! contacts only), generated at build time: the compiled side of
//! `tests/it/spec_model.rs`'s comparison with the run-time derivation.
#![allow(clippy::all)]

include!(concat!(env!("OUT_DIR"), "/touchdown_models.rs"));
