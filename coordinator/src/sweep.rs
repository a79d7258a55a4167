//! `cosim sweep`: a case over values of any keys; per run the cost (particles,
//! steps, wall time, particle-steps/s) and the error of every probe against
//! its references, as a table, a CSV and a log-log PNG of error against time.
//! With `--repeat N` every setting runs N times, in N rounds over the whole
//! grid (so a drift of the machine's speed spreads over all settings): the
//! table gives the median wall time with its range, and checks that the
//! repeats are bit-for-bit the same run (steps and every probe value).

use crate::case::{self, LoadedCase};
use crate::run::run_case;
use crate::sinks::summary::RunSummary;
use std::fmt::Write as _;
use std::path::Path;

/// Splits "K=V1,V2,[a, b]" into K and its values (commas inside brackets kept).
pub fn parse_axis(spec: &str) -> Result<(String, Vec<String>), String> {
    let (k, v) = spec.split_once('=').ok_or_else(|| format!("--set {spec}: needs KEY=V1,V2,..."))?;
    let mut vals = Vec::new();
    let (mut depth, mut cur) = (0i32, String::new());
    for ch in v.chars() {
        match ch {
            '[' | '{' => depth += 1,
            ']' | '}' => depth -= 1,
            _ => {}
        }
        if ch == ',' && depth == 0 {
            vals.push(std::mem::take(&mut cur).trim().to_string());
        } else {
            cur.push(ch);
        }
    }
    if !cur.trim().is_empty() {
        vals.push(cur.trim().to_string());
    }
    if vals.is_empty() {
        return Err(format!("--set {spec}: no values"));
    }
    Ok((k.trim().to_string(), vals))
}

/// One row of the sweep: a setting and its runs.
pub struct SweepRow {
    pub settings: Vec<String>,
    /// The first run's summary, or the first failure among the repeats.
    pub summary: Result<RunSummary, String>,
    /// Wall time of each repeat that ran to its end, s, in the order run.
    pub walls: Vec<f64>,
    /// Machine time stolen by the hypervisor over each of those repeats, share.
    pub steals: Vec<Option<f64>>,
    /// With two or more repeats: whether all are the same run to the bit.
    pub repeatable: Option<bool>,
}

impl SweepRow {
    /// Median of the repeats' wall times (the mean of the middle two for an
    /// even count), s.
    pub fn median_wall(&self) -> Option<f64> {
        median(&self.walls)
    }
}

/// Median of a list (the mean of the middle two for an even count).
pub fn median(v: &[f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    Some(if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) })
}

/// Two runs of one setting are the same run: the same step counts and every
/// probe sample equal to the bit.
fn same_run(a: &RunSummary, b: &RunSummary) -> bool {
    let bits = |s: &RunSummary| -> Vec<u64> { s.probes.times.iter().chain(s.probes.series.iter().flatten()).map(|v| v.to_bits()).collect() };
    a.steps.coupled == b.steps.coupled && a.fluid.substeps == b.fluid.substeps && a.solid.substeps == b.solid.substeps && a.blow_up == b.blow_up && bits(a) == bits(b)
}

/// Every combination of the axes' values, as `KEY=V` lists.
fn grid(axes: &[(String, Vec<String>)]) -> Vec<Vec<String>> {
    let mut combos: Vec<Vec<String>> = vec![Vec::new()];
    for (k, vals) in axes {
        combos = combos.iter().flat_map(|c| vals.iter().map(move |v| c.iter().cloned().chain([format!("{k}={v}")]).collect())).collect();
    }
    combos
}

/// Each row ran and repeated the same run.
pub fn all_ok(rows: &[SweepRow]) -> bool {
    for r in rows.iter().filter(|r| r.repeatable == Some(false)) {
        eprintln!("error: {}: the {} repeats are not the same run (steps or probe values differ)", r.settings.join(" "), r.walls.len());
    }
    rows.iter().all(|r| r.summary.is_ok() && r.repeatable != Some(false))
}

pub async fn sweep(path: &Path, fixed: &[String], axes: &[String], out: &Path, repeat: usize) -> Result<Vec<SweepRow>, String> {
    if repeat == 0 {
        return Err("--repeat: must be at least 1".into());
    }
    let axes: Vec<(String, Vec<String>)> = axes.iter().map(|a| parse_axis(a)).collect::<Result<_, _>>()?;
    let combos = grid(&axes);
    // Validate every combination before running any.
    let loaded: Vec<LoadedCase> = combos.iter().map(|c| case::load(path, &[fixed, c].concat()).map_err(|e| e.to_string())).collect::<Result<_, _>>()?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let bar = indicatif::ProgressBar::new((combos.len() * repeat) as u64);
    bar.set_style(indicatif::ProgressStyle::with_template("sweep [{bar:30}] {pos}/{len} runs, elapsed {elapsed_precise} eta {eta} {msg}").unwrap().progress_chars("=> "));
    // With no axis (one setting), the row names the fixed settings instead.
    let mut rows: Vec<SweepRow> = combos
        .iter()
        .map(|c| SweepRow { settings: if c.is_empty() { fixed.to_vec() } else { c.clone() }, summary: Err("not run".into()), walls: Vec::new(), steals: Vec::new(), repeatable: None })
        .collect();
    let mut runs_csv = String::from("settings,repeat,wall_s,loop_s,fluid_compute_s,solid_compute_s,coordination_percent,host_steal_percent,status\n");
    for r in 0..repeat {
        for (k, (c, lc)) in combos.iter().zip(&loaded).enumerate() {
            bar.set_message(if repeat > 1 { format!("{} (repeat {}/{repeat})", c.join(" "), r + 1) } else { c.join(" ") });
            let dir = if repeat == 1 { out.join(format!("run_{k:03}")) } else { out.join(format!("run_{k:03}_{}", r + 1)) };
            let summary = run_case(lc, &dir, true, None).await;
            rows[k].add(r, summary, &mut runs_csv);
            // Written after every run, so a sweep stopped part-way keeps what ran.
            if repeat > 1 {
                crate::files::write(&out.join("sweep_runs.csv"), &runs_csv)?;
            }
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    report(&rows, out)?;
    Ok(rows)
}

impl SweepRow {
    /// Adds repeat `r`'s run (its line to `runs_csv`).
    fn add(&mut self, r: usize, summary: Result<RunSummary, String>, runs_csv: &mut String) {
        let set = self.settings.join(" ");
        match summary {
            Ok(s) => {
                let steal = s.timing.host.map(|h| 100.0 * h.steal);
                let _ = writeln!(
                    runs_csv,
                    "\"{set}\",{},{:.3},{:.3},{:.3},{:.3},{:.3},{},{}",
                    r + 1,
                    s.timing.wall_seconds,
                    s.timing.loop_seconds,
                    s.fluid.compute_seconds,
                    s.solid.compute_seconds,
                    100.0 * s.timing.coordination_share,
                    steal.map(|v| format!("{v:.1}")).unwrap_or_default(),
                    if s.blow_up.is_some() { "blow-up" } else { "ok" }
                );
                self.walls.push(s.timing.wall_seconds);
                self.steals.push(s.timing.host.map(|h| h.steal));
                match &self.summary {
                    Ok(first) => self.repeatable = Some(self.repeatable.unwrap_or(true) && same_run(first, &s)),
                    Err(_) if r == 0 => self.summary = Ok(s),
                    Err(_) => {}
                }
            }
            Err(msg) => {
                let _ = writeln!(runs_csv, "\"{set}\",{},,,,,,,error: {}", r + 1, msg.replace(',', ";"));
                if self.summary.is_ok() || r == 0 {
                    self.summary = Err(msg);
                }
            }
        }
    }

    /// The row's status: ok, or its blow-up, or not repeatable.
    fn status(&self, s: &RunSummary) -> String {
        let mut status = s.blow_up.as_ref().map(|b| format!("blow-up: {}", b.to_string().replace(',', ";"))).unwrap_or_else(|| "ok".into());
        if self.repeatable == Some(false) {
            status = if status == "ok" { "not repeatable".into() } else { format!("{status}; not repeatable") };
        }
        status
    }
}

fn report(rows: &[SweepRow], out: &Path) -> Result<(), String> {
    let mut err_names: Vec<String> = Vec::new();
    for s in rows.iter().filter_map(|r| r.summary.as_ref().ok()) {
        for e in &s.probes.errors {
            if !err_names.contains(&e.measure) {
                err_names.push(e.measure.clone());
            }
        }
    }
    let repeats = rows.iter().map(|r| r.walls.len()).max().unwrap_or(0);
    let mut csv = String::from("settings,fluid_particles,solid_particles,steps,wall_s,wall_min_s,wall_max_s,runs,particle_steps_per_s,host_steal_percent,repeatable,status");
    for n in &err_names {
        let _ = write!(csv, ",{n}");
    }
    csv.push('\n');
    let wall_head = if repeats > 1 { format!("wall [s], median of {repeats} (range)") } else { "wall [s]".into() };
    let wall_width = if repeats > 1 { 28 } else { 10 };
    // The settings column as wide as its longest entry, so the numbers line up.
    let sw = rows.iter().map(|r| r.settings.join(" ").len()).max().unwrap_or(0).max(8);
    println!("{:<sw$} {:>9} {:>9} {:>9} {:>wall_width$} {:>12} {:>7}  errors", "settings", "fluid", "solid", "steps", wall_head, "p-steps/s", "steal %");
    let mut points = Vec::new();
    for (k, r) in rows.iter().enumerate() {
        let set = r.settings.join(" ");
        let s = match &r.summary {
            Ok(s) => s,
            Err(msg) => {
                let _ = writeln!(csv, "\"{set}\",,,,,,,,,,,error: {}", msg.replace(',', ";"));
                println!("{set:<sw$} error: {msg}");
                continue;
            }
        };
        let steps = s.fluid.substeps.max(s.solid.substeps);
        let wall = r.median_wall().unwrap_or(s.timing.wall_seconds);
        let (wmin, wmax) = r.walls.iter().fold((f64::MAX, f64::MIN), |(a, b), &w| (a.min(w), b.max(w)));
        let ps = (s.fluid.particles as f64 * s.fluid.substeps as f64 + s.solid.particles as f64 * s.solid.substeps as f64) / wall.max(1e-9);
        let status = r.status(s);
        // The largest steal over the repeats: the worst hour the median includes.
        let steal = r.steals.iter().flatten().copied().reduce(f64::max).map(|h| format!("{:.1}", 100.0 * h)).unwrap_or_default();
        let repeatable = r.repeatable.map_or("", |y| if y { "yes" } else { "no" });
        let _ = write!(csv, "\"{set}\",{},{},{steps},{wall:.3},{wmin:.3},{wmax:.3},{},{ps:.4e},{steal},{repeatable},{status}", s.fluid.particles, s.solid.particles, r.walls.len());
        let mut line = String::new();
        for n in &err_names {
            let v = s.probe_error(n);
            let _ = write!(csv, ",{}", v.map(|v| format!("{v:.5}")).unwrap_or_default());
            if let Some(v) = v {
                let _ = write!(line, " {n} = {:.2} %;", v * 100.0);
            }
        }
        csv.push('\n');
        let wall_text = if repeats > 1 { format!("{wall:.2} ({wmin:.2}-{wmax:.2})") } else { format!("{wall:.2}") };
        let flag = if status == "ok" { String::new() } else { format!(" [{status}]") };
        println!("{set:<sw$} {:>9} {:>9} {steps:>9} {wall_text:>wall_width$} {ps:>12.3e} {steal:>7} {line}{flag}", s.fluid.particles, s.solid.particles);
        if let Some(e) = s.probes.errors.first() {
            points.push((k, wall, e.value, set.clone()));
        }
    }
    write_outputs(out, &csv, err_names.first(), &points, repeats)
}

fn write_outputs(out: &Path, csv: &str, first_error: Option<&String>, points: &[(usize, f64, f64, String)], repeats: usize) -> Result<(), String> {
    crate::files::write(&out.join("sweep.csv"), csv)?;
    if !points.is_empty() {
        let label = first_error.cloned().unwrap_or_default();
        if let Err(e) = plot_error_vs_time(&out.join("sweep.png"), &label, points) {
            eprintln!("warning: sweep plot skipped: {e}");
        }
    }
    println!("sweep table: {}", out.join("sweep.csv").display());
    if repeats > 1 {
        println!("every run: {}", out.join("sweep_runs.csv").display());
    }
    Ok(())
}

fn plot_error_vs_time(path: &Path, label: &str, pts: &[(usize, f64, f64, String)]) -> Result<(), String> {
    use plotters::prelude::*;
    crate::sinks::plot::ensure_font()?;
    crate::files::check_output(path)?;
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (tmin, tmax) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let (emin, emax) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.2.max(1e-6)), b.max(p.2.max(1e-6))));
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("error against wall time: {label}"), ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((tmin * 0.7..tmax * 1.4).log_scale(), (emin * 0.7..emax * 1.4).log_scale())
        .map_err(|e| e.to_string())?;
    chart.configure_mesh().x_desc("wall time [s]").y_desc("relative error").draw().map_err(|e| e.to_string())?;
    chart.draw_series(pts.iter().map(|p| Circle::new((p.1, p.2.max(1e-6)), 5, BLUE.filled()))).map_err(|e| e.to_string())?;
    chart.draw_series(pts.iter().map(|p| Text::new(p.3.clone(), (p.1, p.2.max(1e-6)), ("sans-serif", 12)))).map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::sinks::summary::{ProbeReport, SolverReport, Steps};

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), Some(2.5));
    }

    /// The repeat check sees a step count or a probe sample that moved by one
    /// unit in the last place, and nothing else.
    #[test]
    fn same_run_is_equality_to_the_bit() {
        let a = RunSummary {
            steps: Steps { coupled: 10, ..Default::default() },
            fluid: SolverReport { substeps: 10, ..Default::default() },
            probes: ProbeReport { times: vec![0.0, 0.1], series: vec![vec![1.0, 2.0]], ..Default::default() },
            ..Default::default()
        };
        let mut b = a.clone();
        b.timing.wall_seconds = 7.0; // the time may differ
        assert!(same_run(&a, &b));
        b.probes.series[0][1] = f64::from_bits(2.0f64.to_bits() + 1);
        assert!(!same_run(&a, &b));
        let mut c = a.clone();
        c.fluid.substeps = 11;
        assert!(!same_run(&a, &c));
    }
}
