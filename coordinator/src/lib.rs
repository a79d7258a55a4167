//! The coordinator of the partitioned WCSPH/TLSPH co-simulation, as a
//! library: the `cosim` binary is a thin command line over it, and the
//! tests and examples drive it directly.
//!
//! - `case`: the case file (schema, validation, geometry, the Configure messages)
//! - `participant`: a connected solver, fluid or solid alike
//! - `scheme`: coupling schemes (the paper's staggered step, multi-rate)
//! - `schedule`: probe and VTK output times
//! - `sinks`: probe CSV, VTK, MCAP log, plots, summary.json
//! - `run`: the loop; `replay`, `sweep`, `conformance`: the other commands

pub mod case;
pub mod checkpoint;
pub mod conformance;
pub mod files;
pub mod hostcpu;
pub mod interrupt;
pub mod launch;
pub mod lockstep;
pub mod log;
pub mod participant;
pub mod replay;
pub mod report;
pub mod run;
pub mod schedule;
pub mod scheme;
pub mod sinks;
pub mod stress;
pub mod sweep;
pub mod wire;

pub use case::{load, LoadedCase};

/// This coordinator's version and the commit it was built from, as the run
/// log records it.
pub const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), " (", env!("COSIM_COMMIT"), ")");
pub use run::run_case;
pub use sinks::summary::{Exit, RunSummary};

/// The coordinator's runtime: one thread. Its loop is sequential (one RPC at a
/// time, then the log), so a reply wakes the thread that waits for it directly
/// instead of a runtime worker handing it over.
pub fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread().enable_all().build().expect("tokio runtime")
}
