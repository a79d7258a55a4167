//! The solid-server library's tests, one binary (one link instead of one per file).

mod common;
mod cantilever;
mod clamped_plate;
mod elasticity;
mod interface;
mod oscillating_plate;
mod probes;
mod root_step;
mod shapes;
mod state;
mod three_d;
