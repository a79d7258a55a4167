//! The commit the coordinator is built from, for the run log (`COSIM_COMMIT`).
use std::process::Command;

fn main() {
    let git = |args: &[&str]| Command::new("git").args(args).output().ok().filter(|o| o.status.success()).map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    let commit = git(&["rev-parse", "--short=7", "HEAD"]).unwrap_or_else(|| "commit unknown".into());
    println!("cargo:rustc-env=COSIM_COMMIT={commit}");
    // Rebuilt when HEAD moves (a commit or a checkout).
    if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
        println!("cargo:rerun-if-changed={dir}/HEAD");
        if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"]) {
            println!("cargo:rerun-if-changed={dir}/{r}");
        }
    }
}
