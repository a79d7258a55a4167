//! `cosim sweep`: a case over values of any keys; per run the cost (particles,
//! steps, wall time, particle-steps/s) and the error of every probe against
//! its references, as a table, a CSV and a log-log PNG of error against time.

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

/// One row of the sweep.
pub struct SweepRow {
    pub settings: Vec<String>,
    pub summary: Result<RunSummary, String>,
}

/// Error measures of a run: per probe with references, the RMS difference over
/// the reference peak; then the probes' own targets ([`target_errors`]).
pub fn errors(lc: &LoadedCase, s: &RunSummary) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for c in &s.comparisons {
        out.push((format!("{} rms/peak vs {}", c.probe, c.reference), c.rms / c.peak_ref.abs().max(1e-300)));
        out.push((format!("{} peak err vs {}", c.probe, c.reference), (c.peak - c.peak_ref).abs() / c.peak_ref.abs().max(1e-300)));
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

pub async fn sweep(path: &Path, fixed: &[String], axes: &[String], out: &Path) -> Result<Vec<SweepRow>, String> {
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
    let bar = indicatif::ProgressBar::new(combos.len() as u64);
    bar.set_style(indicatif::ProgressStyle::with_template("sweep [{bar:30}] {pos}/{len} runs, elapsed {elapsed_precise} eta {eta} {msg}").unwrap().progress_chars("=> "));
    let mut rows = Vec::new();
    for (k, (c, lc)) in combos.iter().zip(&loaded).enumerate() {
        bar.set_message(c.join(" "));
        let summary = run_case(lc, &out.join(format!("run_{k:03}")), true).await;
        // With no axis (one run), the row names the fixed settings instead.
        let settings = if c.is_empty() { fixed.to_vec() } else { c.clone() };
        rows.push(SweepRow { settings, summary });
        bar.inc(1);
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
    let mut csv = String::from("settings,fluid_particles,solid_particles,steps,wall_s,particle_steps_per_s,host_steal_percent,status");
    for n in &err_names {
        let _ = write!(csv, ",{n}");
    }
    csv.push('\n');
    println!("{:<50} {:>9} {:>9} {:>9} {:>10} {:>12} {:>7}  errors", "settings", "fluid", "solid", "steps", "wall [s]", "p-steps/s", "steal %");
    let mut points = Vec::new();
    for (k, (r, e)) in rows.iter().zip(&errs).enumerate() {
        let set = r.settings.join(" ");
        match &r.summary {
            Ok(s) => {
                let steps = s.fluid_substeps.max(s.solid_substeps);
                let ps = (s.fluid_particles as f64 * s.fluid_substeps as f64 + s.solid_particles as f64 * s.solid_substeps as f64) / s.wall_seconds.max(1e-9);
                let status = s.blow_up.clone().map(|b| format!("blow-up: {}", b.replace(',', ";"))).unwrap_or_else(|| "ok".into());
                let steal = s.host.map(|h| format!("{:.1}", 100.0 * h.steal)).unwrap_or_default();
                let _ = write!(csv, "\"{set}\",{},{},{steps},{:.3},{ps:.4e},{steal},{status}", s.fluid_particles, s.solid_particles, s.wall_seconds);
                let mut line = String::new();
                for n in &err_names {
                    let v = e.iter().find(|(m, _)| m == n).map(|x| x.1);
                    let _ = write!(csv, ",{}", v.map(|v| format!("{v:.5}")).unwrap_or_default());
                    if let Some(v) = v {
                        let _ = write!(line, " {n} = {:.2} %;", v * 100.0);
                    }
                }
                csv.push('\n');
                println!(
                    "{set:<50} {:>9} {:>9} {steps:>9} {:>10.2} {ps:>12.3e} {steal:>7} {line}{}",
                    s.fluid_particles,
                    s.solid_particles,
                    s.wall_seconds,
                    if status == "ok" { String::new() } else { format!(" [{status}]") }
                );
                if let Some((_, v)) = e.first() {
                    points.push((k, s.wall_seconds, *v, set.clone()));
                }
            }
            Err(msg) => {
                let _ = writeln!(csv, "\"{set}\",,,,,,,error: {}", msg.replace(',', ";"));
                println!("{set:<50} error: {msg}");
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
