//! `cosim log info`: what made a log (the case, the configuration, the code
//! and command line, the solvers), what it holds (steps, time span, topics)
//! and whether it is complete or cut off, and where.

use super::read::{End, LogSteps};
use super::steps::Row;
use std::fmt::Write;
use std::path::Path;

/// What `log info` found in a log.
pub struct Info {
    pub text: String,
    /// Steps read whole.
    pub steps: u64,
    pub complete: bool,
}

pub fn info(path: &Path) -> Result<Info, String> {
    let size = std::fs::metadata(path).map_err(|e| format!("{}: {e}", path.display()))?.len();
    let mut steps = LogSteps::open(path)?;
    let c = steps.config().clone();
    let mut o = String::new();
    let w = &mut o;
    let _ = writeln!(w, "log: {} ({size} bytes)", path.display());
    let _ = writeln!(w, "written by: cosim {}", if c.coordinator_version.is_empty() { "(version not recorded)" } else { &c.coordinator_version });
    if !c.command_line.is_empty() {
        let _ = writeln!(w, "command line: {}", c.command_line.join(" "));
    }
    let first = c.case_toml.lines().find(|l| l.trim_start().starts_with("name")).unwrap_or("").trim();
    let _ = writeln!(w, "case: {first}; {} lines of TOML{}", c.case_toml.lines().count(), if c.overrides.is_empty() { String::new() } else { format!(", overrides {}", c.overrides.join(" ")) });
    for (side, id) in [("fluid", &c.fluid_solver), ("solid", &c.solid_solver)] {
        if let Some(id) = id {
            let how = if id.address.is_empty() { format!("launched as {}", id.command.join(" ")) } else { format!("attached at {}", id.address) };
            let version = if id.version.is_empty() { String::new() } else { format!(" {}", id.version) };
            let _ = writeln!(w, "{side} solver: {}{version} ({how})", id.name);
        }
    }
    if let Some(f) = &c.fluid {
        let fc = c.fluid_configured.unwrap_or_default();
        let mut dim = if f.dimension == 3 { "3-D".to_string() } else { "2-D".to_string() };
        if !f.periodic_axes.is_empty() {
            let axes: Vec<&str> = f.periodic_axes.iter().map(|&a| ["x", "y", "z"].get(a as usize).copied().unwrap_or("?")).collect();
            dim = format!("{dim} periodic along {}", axes.join(" and "));
        }
        let _ = writeln!(w, "fluid: {dim}, dp {} m, {} fluid + {} wall particles, c_f {} m/s", f.dp, fc.fluid_particles, fc.wall_particles, fc.sound_speed);
    }
    if let Some(s) = &c.solid {
        let sc = c.solid_configured.clone().unwrap_or_default();
        let _ = writeln!(w, "solid: dp {} m, {} particles, {} coupling", s.dp, sc.solid_particles, sc.coupling.map_or(0, |k| k.x.len()));
    }
    if let Some(ck) = &steps.resumed_from {
        let _ = writeln!(w, "resumed: from the checkpoint at step {}, t = {} s (`cosim replay` restores the solver there)", ck.step, ck.t);
    }
    let _ = writeln!(w, "exchange encoding: {}", if c.exchange_encoding.is_empty() { "protobuf" } else { &c.exchange_encoding });
    let (mut n, mut first_step, mut last) = (0u64, None, None);
    let (mut dt_min, mut dt_max) = (f64::INFINITY, 0.0f64);
    let mut blow_up = None;
    let (mut last_row, mut retakes) = (None, 0u64);
    while let Some(s) = steps.next_step()? {
        n += 1;
        retakes += u64::from(s.header.iteration > 0);
        first_step.get_or_insert(s.header);
        dt_min = dt_min.min(s.header.dt);
        dt_max = dt_max.max(s.header.dt);
        let r = Row::of(&s);
        if blow_up.is_none() {
            blow_up = r.blow_up.clone().map(|b| format!("step {} (t = {} s): {b}", s.header.step, s.header.t));
        }
        last = Some(s.header);
        last_row = Some(r);
    }
    match (&first_step, &last) {
        (Some(a), Some(b)) => {
            let takes = if retakes > 0 { format!(" (the implicit scheme's takes: {} of them retakes)", retakes) } else { String::new() };
            let _ = writeln!(w, "steps: {n} logged{takes}, {} to {}, t {} to {} s, dt {dt_min:.4e} to {dt_max:.4e} s", a.step, b.step, a.t, b.t + b.dt);
        }
        _ => {
            let _ = writeln!(w, "steps: none logged");
        }
    }
    let _ = writeln!(w, "topics:");
    for (t, k) in &steps.counts {
        let _ = writeln!(w, "  {t:<28} {k:>9} messages{}", if n > 0 { format!(" ({:.3} per step)", *k as f64 / n as f64) } else { String::new() });
    }
    if let Some(b) = blow_up {
        let _ = writeln!(w, "blow-up: {b}");
    }
    if let Some(r) = last_row.filter(|_| n > 0) {
        let _ = writeln!(w, "last step: fluid KE {:.6e} J, solid KE {:.6e} J, p_max {:.6e} Pa", r.values[5], r.values[6], r.values[11]);
    }
    let complete = steps.end == End::Complete;
    match &steps.end {
        End::Complete => {
            let _ = writeln!(w, "complete: closed with its summary and footer");
        }
        End::Cut(e) => {
            let _ = writeln!(w, "cut off: {n} whole steps recovered{}; the rest is lost ({e})", last.map(|l| format!(", up to step {} (t = {} s)", l.step, l.t + l.dt)).unwrap_or_default());
        }
        // (next_step stops a damaged log with its error.)
        End::Reading | End::Damaged(_) => {}
    }
    Ok(Info { text: o, steps: n, complete })
}
