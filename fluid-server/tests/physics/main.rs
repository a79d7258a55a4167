//! The fluid-server library's tests, one binary (one link instead of one per file).

mod common;
mod conservation;
mod hydrostatic;
mod moving_wall;
mod penetration;
mod periodic;
mod probes;
mod state;
mod three_d;
