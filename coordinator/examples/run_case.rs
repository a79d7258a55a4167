//! A case run through the coordinator library, as a program of one's own
//! would: load a case with overrides, run it, read its summary.
//!
//!   cargo build --release --workspace
//!   cargo run --release -p cosim --example run_case -- cases/hydrostatic_elastic_plate.toml run.end_time=0.1
//!
//! (the solver servers are found beside the example, in target/release).

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(path) = args.next() else {
        eprintln!("usage: run_case CASE.toml [KEY=VALUE ...]");
        std::process::exit(2);
    };
    let sets: Vec<String> = args.collect();
    let lc = cosim::load(std::path::Path::new(&path), &sets).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2);
    });
    let out = std::env::temp_dir().join(format!("cosim-example-{}", lc.stem()));
    match cosim::runtime().block_on(cosim::run_case(&lc, &out, true, None)) {
        Ok(s) => {
            println!("{}: {:?} after {} steps in {:.2} s ({:.3e} particle-steps/s)", lc.stem(), s.exit, s.steps.coupled, s.timing.wall_seconds, s.particle_steps_per_second());
            for e in &s.probes.errors {
                println!("  {}: {:.2} %", e.measure, 100.0 * e.value);
            }
            println!("outputs and summary.json in {}", out.display());
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
