//! Run logs after the fact: their compact encoding (`packed`), reading them
//! step by step (`read`), and the `cosim log` commands over them: `info`,
//! `steps`, `diff`.

pub mod diff;
pub mod info;
pub mod packed;
pub mod read;
pub mod steps;
