//! Integration tests: one binary, one module per concern.

mod cli;
mod dynamics;
mod eom;
mod fresh;
mod hostile_cli;
mod mats;
mod motion_cli;
mod motion_id;
mod motion_units;
mod ne;
mod optimum;
mod spec_errors;
