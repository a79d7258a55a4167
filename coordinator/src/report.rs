//! What `cosim run` prints at the end of a run, from its summary.

use crate::hostcpu::HostShare;
use crate::sinks::summary::{Exit, RunSummary};
use std::path::Path;

/// The `host:` line of `cosim run` and of the `time` example.
pub fn host_line(h: &HostShare) -> String {
    format!(
        "host: {:.1} % of the machine's CPU time busy, {:.1} % stolen by the hypervisor over the run (/proc/stat){}",
        100.0 * h.busy,
        100.0 * h.steal,
        if h.steal > 0.02 { ": the wall time overstates the run's cost" } else { "" }
    )
}

pub fn run(s: &RunSummary, out: &Path) {
    cost(s);
    probes(s);
    if s.steps.escaped > 0 {
        println!("fluid particles removed for leaving the domain: {} ({:.6e} kg/m)", s.steps.escaped, s.steps.escaped_mass);
    }
    if s.steps.penetrations > 0 {
        println!("fluid inside the solid at the end of {} of {} coupled steps", s.steps.penetrations, s.steps.coupled);
    }
    let c = &s.checkpoints;
    if c.written > 0 {
        println!("checkpoints: {} written, {:.3} s in all, the last {} bytes", c.written, c.seconds, c.bytes);
    }
    if let Some(r) = &s.resumed_from {
        println!("resumed from the checkpoint at step {}, t = {} s", r.step, r.t);
    }
    println!("outputs in {}", out.display());
    match (&s.exit, &s.blow_up) {
        (Exit::BlowUp, Some(b)) => eprintln!("error: run stopped: {b}"),
        (Exit::Interrupted, _) => eprintln!("error: run stopped by {}; the log and outputs so far are closed", s.signal.as_deref().unwrap_or("a signal")),
        (Exit::Refused, _) => eprintln!("error: {}", s.error.as_deref().unwrap_or("a solver refused the case")),
        _ => {}
    }
}

/// Particles, steps, times and their shares.
fn cost(s: &RunSummary) {
    let steps = s.fluid.substeps.max(s.solid.substeps);
    let ps = s.particle_steps_per_second();
    println!("particles: fluid {} + wall {} + solid {}", s.fluid.particles, s.fluid.walls, s.solid.particles);
    if s.fluid.particles > 0 && s.solid.particles > 0 {
        println!("coupling set: {} of the {} solid particles exchanged each step (those within the fluid kernel's reach of the surface)", s.steps.coupling_particles, s.solid.particles);
    }
    println!("steps: {} coupled, {} fluid substeps, {} solid substeps", s.steps.coupled, s.fluid.substeps, s.solid.substeps);
    if let Some(i) = &s.steps.implicit {
        println!("implicit scheme: {} takes, {:.2} per step (at most {}), {} steps accepted unconverged at the cap", i.takes, i.mean, i.max, i.not_converged);
    }
    println!("wall time: {:.3} s ({:.0} steps/s, {:.3e} particle-steps/s)", s.timing.wall_seconds, steps as f64 / s.timing.wall_seconds.max(1e-9), ps);
    println!(
        "solver compute: fluid {:.3} s, solid {:.3} s; coordination {:.3} s ({:.2} % of the {:.3} s stepping loop, {:.0} us per step)",
        s.fluid.compute_seconds,
        s.solid.compute_seconds,
        s.timing.coordination_seconds,
        100.0 * s.timing.coordination_seconds / s.timing.loop_seconds.max(1e-9),
        s.timing.loop_seconds,
        1e6 * s.timing.coordination_seconds / s.steps.coupled.max(1) as f64
    );
    if s.fluid.advance_rpc_seconds > 0.0 && s.solid.advance_rpc_seconds > 0.0 {
        let n = s.steps.coupled as f64;
        println!(
            "advance round trips beyond compute: fluid {:.0} us ({}), solid {:.0} us ({}) per step; the rest of the loop (kinematics copies, logging, probes, outputs) {:.0} us",
            1e6 * (s.fluid.advance_rpc_seconds - s.fluid.compute_seconds).max(0.0) / n,
            if s.fluid.streamed { "stream" } else { "unary" },
            1e6 * (s.solid.advance_rpc_seconds - s.solid.compute_seconds).max(0.0) / n,
            if s.solid.streamed { "stream" } else { "unary" },
            1e6 * (s.timing.loop_seconds - s.fluid.advance_rpc_seconds - s.solid.advance_rpc_seconds).max(0.0) / n
        );
    }
    if s.probes.times.len() > 1 {
        println!("probe rows: {}; Snapshot calls: fluid {}, solid {} (the other probe rows came with the Advance answers)", s.probes.times.len(), s.fluid.snapshots, s.solid.snapshots);
    }
    if let Some(h) = s.timing.host {
        println!("{}", host_line(&h));
    }
    if let Some(c) = s.timing.coordinator_cpu {
        println!("cosim's own CPU over the loop: {c:.2} s ({:.1} % of its wall time; the loop, the log's and the VTK files' threads)", 100.0 * c / s.timing.loop_seconds.max(1e-9));
    }
    if s.steps.coupled > 0 && s.log.bytes > 0 {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
        let cpu = s
            .log
            .writer_cpu_seconds
            .map(|c| format!("; writer thread CPU {c:.3} s, {:.2} % of the machine's {cores} cores over the loop", 100.0 * c / (cores * s.timing.loop_seconds.max(1e-9))))
            .unwrap_or_default();
        println!("log: {} messages, {} bytes queued ({:.1} bytes/step){cpu}", s.log.messages, s.log.bytes, s.log.bytes as f64 / s.steps.coupled as f64);
    }
}

/// Each probe against its references, its band and its targets.
fn probes(s: &RunSummary) {
    for c in &s.probes.comparisons {
        println!(
            "probe {} vs {}: peak {:.5} at t = {:.4} (reference {:.5} at {:.4}, {:+.2} %; ours the extremum of the same sign in the reference's lobe {:.3}-{:.3} s), RMS difference {:.5} ({:.1} % of reference peak)",
            c.probe,
            c.reference,
            c.peak,
            c.t_peak,
            c.peak_ref,
            c.t_peak_ref,
            100.0 * (c.peak - c.peak_ref) / c.peak_ref.abs().max(1e-300),
            c.window.0,
            c.window.1,
            c.rms,
            100.0 * c.rms / c.peak_ref.abs().max(1e-300)
        );
    }
    for b in &s.probes.bands {
        let misses: Vec<String> = b
            .misses
            .iter()
            .map(|(t, lag)| match lag {
                Some(d) => format!("{t:.4} (ours {:.1} ms {})", 1e3 * d.abs(), if *d > 0.0 { "later" } else { "earlier" }),
                None => format!("{t:.4} (ours not within 20 ms)"),
            })
            .collect();
        let mut misses = if misses.is_empty() { String::new() } else { format!("; misses at {}", misses.join(", ")) };
        if b.unreached > 0 {
            misses += &format!("; {} of the times lie after the run's last probe time, not reached", b.unreached);
        }
        println!(
            "probe {} in the band of its {} references (+-{}) at {} of {} reference times to t = {:.4} (the peak of their mean, {:.5}){misses}",
            b.probe, b.references, b.tolerance, b.inside, b.of, b.t_peak_ref, b.peak_ref
        );
    }
    for e in &s.probes.errors {
        println!("probe {}: error {:.2} %", e.measure, 100.0 * e.value);
    }
}
