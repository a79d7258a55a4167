//! `cosim sweep`: a case over values of any keys; per run the cost (particles,
//! steps, wall time, particle-steps/s) and the error of every probe against
//! its references, as a table, a CSV and a log-log PNG of error against time.
//! With `--repeat N` every setting runs N times, in N rounds over the whole
//! grid (so a drift of the machine's speed spreads over all settings): the
//! table gives the median wall time with its range, and checks that the
//! repeats are bit-for-bit the same run (steps and every probe value).

use crate::case::{self, LoadedCase};
use crate::run::{run_case, RunSummary};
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
    let bits = |s: &RunSummary| -> Vec<u64> { s.probe_times.iter().chain(s.probe_series.iter().flatten()).map(|v| v.to_bits()).collect() };
    a.coupled_steps == b.coupled_steps && a.fluid_substeps == b.fluid_substeps && a.solid_substeps == b.solid_substeps && a.blow_up == b.blow_up && bits(a) == bits(b)
}

/// Error measures of a run: per probe with references, the RMS difference over
/// the reference peak; then the probes' own targets ([`target_errors`]).
pub fn errors(lc: &LoadedCase, s: &RunSummary) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for c in &s.comparisons {
        out.push((format!("{} rms/peak vs {}", c.probe, c.reference), c.rms / c.peak_ref.abs().max(1e-300)));
        out.push((format!("{} peak err vs {}", c.probe, c.reference), (c.peak - c.peak_ref).abs() / c.peak_ref.abs().max(1e-300)));
    }
    for b in &s.bands {
        out.push((format!("{} out of band", b.probe), (b.of - b.inside) as f64 / b.of.max(1) as f64));
    }
    out.extend(target_errors(lc, s));
    out
}

/// Per probe with `expect_period`, `expect_amplitude` or `expect`: the
/// relative error of the period (from upward zero crossings), of the largest
/// |value|, and of the mean over the last quarter of the run.
pub fn target_errors(lc: &LoadedCase, s: &RunSummary) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for (k, p) in lc.case.probes.iter().enumerate() {
        let Some(series) = s.probe_series.get(k) else { continue };
        let ts: Vec<f64> = s.probe_times.iter().map(|t| t * p.time_scale).collect();
        if let Some(e) = p.expect_period {
            let mut ups = Vec::new();
            for m in 1..series.len() {
                if series[m - 1] < 0.0 && series[m] >= 0.0 {
                    ups.push(ts[m - 1] + (ts[m] - ts[m - 1]) * (-series[m - 1]) / (series[m] - series[m - 1]));
                }
            }
            let mut downs = Vec::new();
            for m in 1..series.len() {
                if series[m - 1] > 0.0 && series[m] <= 0.0 {
                    downs.push(ts[m - 1] + (ts[m] - ts[m - 1]) * series[m - 1] / (series[m - 1] - series[m]));
                }
            }
            let cross = if ups.len() >= 2 { ups } else { downs };
            if cross.len() >= 2 {
                let period = (cross[cross.len() - 1] - cross[0]) / (cross.len() - 1) as f64;
                out.push((format!("{} period err vs {e}", p.name), (period - e).abs() / e));
            }
        }
        if let Some(e) = p.expect_amplitude {
            let a = series.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            out.push((format!("{} amplitude err vs {e}", p.name), (a - e).abs() / e.abs()));
        }
        if let Some(e) = p.expect {
            let n = series.len();
            let late = &series[n - n.div_ceil(4)..];
            let mean = late.iter().sum::<f64>() / late.len().max(1) as f64;
            out.push((format!("{} vs expected {e}", p.name), (mean - e).abs() / e.abs().max(1e-300)));
        }
    }
    out
}

pub async fn sweep(path: &Path, fixed: &[String], axes: &[String], out: &Path, repeat: usize) -> Result<Vec<SweepRow>, String> {
    if repeat == 0 {
        return Err("--repeat: must be at least 1".into());
    }
    let axes: Vec<(String, Vec<String>)> = axes.iter().map(|a| parse_axis(a)).collect::<Result<_, _>>()?;
    // Cartesian product.
    let mut combos: Vec<Vec<String>> = vec![Vec::new()];
    for (k, vals) in &axes {
        let mut next = Vec::new();
        for c in &combos {
            for v in vals {
                let mut c2 = c.clone();
                c2.push(format!("{k}={v}"));
                next.push(c2);
            }
        }
        combos = next;
    }
    // Validate every combination before running any.
    let mut loaded = Vec::new();
    for c in &combos {
        let mut sets = fixed.to_vec();
        sets.extend(c.iter().cloned());
        loaded.push(case::load(path, &sets).map_err(|e| e.to_string())?);
    }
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
            let summary = run_case(lc, &dir, true).await;
            let row = &mut rows[k];
            let set = row.settings.join(" ");
            match summary {
                Ok(s) => {
                    let steal = s.host.map(|h| 100.0 * h.steal);
                    let _ = writeln!(
                        runs_csv,
                        "\"{set}\",{},{:.3},{:.3},{:.3},{:.3},{:.3},{},{}",
                        r + 1,
                        s.wall_seconds,
                        s.loop_seconds,
                        s.fluid_compute,
                        s.solid_compute,
                        100.0 * s.coordination_seconds() / s.loop_seconds.max(1e-9),
                        steal.map(|v| format!("{v:.1}")).unwrap_or_default(),
                        if s.blow_up.is_some() { "blow-up" } else { "ok" }
                    );
                    row.walls.push(s.wall_seconds);
                    row.steals.push(s.host.map(|h| h.steal));
                    match &row.summary {
                        Ok(first) => {
                            let same = same_run(first, &s);
                            row.repeatable = Some(row.repeatable.unwrap_or(true) && same);
                        }
                        Err(_) if r == 0 => row.summary = Ok(s),
                        Err(_) => {}
                    }
                }
                Err(msg) => {
                    let _ = writeln!(runs_csv, "\"{set}\",{},,,,,,,error: {}", r + 1, msg.replace(',', ";"));
                    if row.summary.is_ok() || r == 0 {
                        row.summary = Err(msg);
                    }
                }
            }
            // Written after every run, so a sweep stopped part-way keeps what ran.
            if repeat > 1 {
                std::fs::write(out.join("sweep_runs.csv"), &runs_csv).map_err(|e| e.to_string())?;
            }
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    report(&loaded, &rows, out)?;
    Ok(rows)
}

fn report(loaded: &[LoadedCase], rows: &[SweepRow], out: &Path) -> Result<(), String> {
    let mut err_names: Vec<String> = Vec::new();
    let errs: Vec<Vec<(String, f64)>> = rows.iter().zip(loaded).map(|(r, lc)| r.summary.as_ref().map(|s| errors(lc, s)).unwrap_or_default()).collect();
    for e in &errs {
        for (n, _) in e {
            if !err_names.contains(n) {
                err_names.push(n.clone());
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
    for (k, (r, e)) in rows.iter().zip(&errs).enumerate() {
        let set = r.settings.join(" ");
        match &r.summary {
            Ok(s) => {
                let steps = s.fluid_substeps.max(s.solid_substeps);
                let wall = r.median_wall().unwrap_or(s.wall_seconds);
                let (wmin, wmax) = r.walls.iter().fold((f64::MAX, f64::MIN), |(a, b), &w| (a.min(w), b.max(w)));
                let ps = (s.fluid_particles as f64 * s.fluid_substeps as f64 + s.solid_particles as f64 * s.solid_substeps as f64) / wall.max(1e-9);
                let mut status = s.blow_up.clone().map(|b| format!("blow-up: {}", b.replace(',', ";"))).unwrap_or_else(|| "ok".into());
                if r.repeatable == Some(false) {
                    status = if status == "ok" { "not repeatable".into() } else { format!("{status}; not repeatable") };
                }
                // The largest steal over the repeats: the worst hour the median includes.
                let steal = r.steals.iter().flatten().copied().reduce(f64::max).map(|h| format!("{:.1}", 100.0 * h)).unwrap_or_default();
                let repeatable = match r.repeatable {
                    Some(true) => "yes",
                    Some(false) => "no",
                    None => "",
                };
                let _ = write!(csv, "\"{set}\",{},{},{steps},{wall:.3},{wmin:.3},{wmax:.3},{},{ps:.4e},{steal},{repeatable},{status}", s.fluid_particles, s.solid_particles, r.walls.len());
                let mut line = String::new();
                for n in &err_names {
                    let v = e.iter().find(|(m, _)| m == n).map(|x| x.1);
                    let _ = write!(csv, ",{}", v.map(|v| format!("{v:.5}")).unwrap_or_default());
                    if let Some(v) = v {
                        let _ = write!(line, " {n} = {:.2} %;", v * 100.0);
                    }
                }
                csv.push('\n');
                let wall_text = if repeats > 1 { format!("{wall:.2} ({wmin:.2}-{wmax:.2})") } else { format!("{wall:.2}") };
                println!(
                    "{set:<sw$} {:>9} {:>9} {steps:>9} {wall_text:>wall_width$} {ps:>12.3e} {steal:>7} {line}{}",
                    s.fluid_particles,
                    s.solid_particles,
                    if status == "ok" { String::new() } else { format!(" [{status}]") }
                );
                if let Some((_, v)) = e.first() {
                    points.push((k, wall, *v, set.clone()));
                }
            }
            Err(msg) => {
                let _ = writeln!(csv, "\"{set}\",,,,,,,,,,,error: {}", msg.replace(',', ";"));
                println!("{set:<sw$} error: {msg}");
            }
        }
    }
    std::fs::write(out.join("sweep.csv"), csv).map_err(|e| e.to_string())?;
    if !points.is_empty() {
        let label = err_names.first().cloned().unwrap_or_default();
        if let Err(e) = plot_error_vs_time(&out.join("sweep.png"), &label, &points) {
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
    crate::output::ensure_font()?;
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
        let a = RunSummary { coupled_steps: 10, fluid_substeps: 10, probe_times: vec![0.0, 0.1], probe_series: vec![vec![1.0, 2.0]], ..Default::default() };
        let mut b = a.clone();
        b.wall_seconds = 7.0; // the time may differ
        assert!(same_run(&a, &b));
        b.probe_series[0][1] = f64::from_bits(2.0f64.to_bits() + 1);
        assert!(!same_run(&a, &b));
        let mut c = a.clone();
        c.fluid_substeps = 11;
        assert!(!same_run(&a, &c));
    }
}
