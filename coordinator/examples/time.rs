//! Wall time of any command and the machine's CPU shares over it (busy, and
//! stolen by the hypervisor), as `cosim run` reports for a case: a wall
//! time on a virtual machine is the machine's figure only when little was
//! stolen. `cargo run --release -p cosim --example time -- CMD ARGS...`

use cosim::{hostcpu, report};

fn main() {
    let cmd: Vec<String> = std::env::args().skip(1).collect();
    let Some(program) = cmd.first() else {
        eprintln!("usage: time CMD ARGS...");
        std::process::exit(2);
    };
    let (t0, h0) = (std::time::Instant::now(), hostcpu::read());
    match std::process::Command::new(program).args(&cmd[1..]).status() {
        Ok(st) => {
            eprintln!("wall time: {:.3} s", t0.elapsed().as_secs_f64());
            if let Some(h) = h0.zip(hostcpu::read()).and_then(|(a, b)| hostcpu::share(&a, &b)) {
                eprintln!("{}", report::host_line(&h));
            }
            std::process::exit(st.code().unwrap_or(1));
        }
        Err(e) => {
            eprintln!("error: cannot run {program}: {e}");
            std::process::exit(2);
        }
    }
}
