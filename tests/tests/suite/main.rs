//! The end-to-end and in-process tests of the three processes, one binary
//! (one link instead of one per file); `allocation.rs` stays a binary of
//! its own, as its allocator counts every allocation in it.

#[path = "../common/mod.rs"]
mod common;
mod auth;
mod case_geometry;
mod checkpoint;
mod conformance;
mod coupled;
mod docs;
mod end_to_end;
mod external;
mod fuzz_messages;
mod grpc_contract;
mod hardening;
mod implicit;
mod log_and_replay;
mod log_tools;
mod long_runs;
mod other_solids;
mod signals;
mod stress;
mod sweep;
mod three_d;
mod tls;
