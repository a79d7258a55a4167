//! Helpers for the end-to-end tests: where the built binaries are, and how to
//! run the coordinator on a case.

use cosim_proto::{FluidConfig, CONTRACT_VERSION};
use std::path::PathBuf;
use std::process::{Command, Output};

/// The directory holding `cosim`, `fluid-server` and `solid-server`
/// (target/<profile>), found from this test binary's own path.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap(); // target/<profile>/deps
    let dir = if dir.ends_with("deps") { dir.parent().unwrap() } else { dir };
    for b in ["cosim", "fluid-server", "solid-server"] {
        assert!(dir.join(b).exists(), "{} missing: build the workspace first (cargo build --release --workspace)", dir.join(b).display());
    }
    dir.to_path_buf()
}

pub fn cosim() -> Command {
    Command::new(bin_dir().join("cosim"))
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

pub fn case(name: &str) -> PathBuf {
    repo().join("cases").join(name)
}

pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cosim-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Column k (0: time) of a probe CSV's text, header skipped.
pub fn csv_column(csv: &str, k: usize) -> Vec<f64> {
    csv.lines().skip(1).map(|l| l.split(',').nth(k).unwrap().parse().unwrap()).collect()
}

/// The paper's fluid scheme at spacing dp for water `depth` deep (Gaussian,
/// h = 1.33 dp, c_f = 10 sqrt(g H), alpha = 0.1, gamma = 7, dt = 0.25 h / c_f);
/// the caller adds blocks, walls and the domain.
pub fn paper_fluid(dp: f64, depth: f64) -> FluidConfig {
    FluidConfig { contract_version: CONTRACT_VERSION, dp, h_factor: 1.33, rho0: 1000.0, gravity_y: -9.8, depth, sound_speed_factor: 10.0, alpha: 0.1, gamma: 7.0, cfl: 0.25, ..Default::default() }
}
