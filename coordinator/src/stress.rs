//! `cosim stress`: a case over a grid of one or two keys, each run classed
//! by how it ended, as a table, a CSV and a stability map (PNG): a cell per
//! setting, coloured by its outcome, with the blow-up time in a failed cell.
//!
//! Outcomes, the first that applies:
//! - blew up: a solver reported NaN, a particle out of the domain or faster
//!   than its sound speed (with its step, time, particle and solver);
//! - penetrated: a fluid particle entered the solid (stopped, or counted
//!   under `coupling.penetration_warn_only`);
//! - drifted: a bound of the method broken by a run that went on: the fluid
//!   faster than `--drift-mach` (default `DRIFT_MACH`) of its sound speed
//!   (the weakly-compressible premise, Ma <= 0.1, broken twice over), or more
//!   than `DRIFT_MASS` of its mass removed as escaped. A case whose flow is
//!   fast by its physics (the obstacle's splash at impact reaches 0.34 c_f in
//!   its shipped run) is mapped with a higher bound;
//! - failed: the run stopped on an error that is not the method's (a solver
//!   refused the case, a server died);
//! - clean.

use crate::case::{self, LoadedCase};
use crate::run::run_case;
use crate::sinks::summary::{Exit, RunSummary};
use crate::sweep::parse_axis;
use std::fmt::Write as _;
use std::path::Path;

/// The fluid's peak speed over its sound speed beyond which a run drifted
/// (`cosim stress --drift-mach`'s default).
pub const DRIFT_MACH: f64 = 0.2;
/// The share of the fluid's mass removed as escaped beyond which a run drifted.
pub const DRIFT_MASS: f64 = 1e-3;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Clean,
    BlewUp,
    Penetrated,
    Drifted,
    Failed,
}

impl Outcome {
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Clean => "clean",
            Outcome::BlewUp => "blew up",
            Outcome::Penetrated => "penetrated",
            Outcome::Drifted => "drifted",
            Outcome::Failed => "failed",
        }
    }
    fn colour(self) -> (u8, u8, u8) {
        match self {
            Outcome::Clean => (120, 200, 120),
            Outcome::BlewUp => (230, 90, 80),
            Outcome::Penetrated => (240, 160, 60),
            Outcome::Drifted => (240, 220, 90),
            Outcome::Failed => (160, 160, 160),
        }
    }
}

/// One run of the grid and how it ended.
pub struct Cell {
    pub settings: Vec<String>,
    pub outcome: Outcome,
    /// When and where it stopped or drifted, and why.
    pub at: Option<(u64, f64)>,
    pub detail: String,
    pub summary: Option<RunSummary>,
}

/// The outcome of a run from its summary (None: no summary, it failed).
pub fn classify(s: &RunSummary, drift_mach: f64) -> (Outcome, Option<(u64, f64)>, String) {
    if let Some(b) = &s.blow_up {
        let where_ = format!("{}: {} (step {}, t = {:.6} s)", b.solver, b.reason, b.step, b.time);
        let kind = if b.reason.contains("entered the solid") { Outcome::Penetrated } else { Outcome::BlewUp };
        return (kind, Some((b.step, b.time)), where_);
    }
    if s.exit != Exit::Completed {
        return (Outcome::Failed, None, s.error.clone().or_else(|| s.signal.clone()).unwrap_or_else(|| format!("{:?}", s.exit)));
    }
    if s.steps.penetrations > 0 {
        return (Outcome::Penetrated, None, format!("{} steps ended with a fluid particle inside the solid", s.steps.penetrations));
    }
    let (v, c) = (s.fluid.peak_speed, s.fluid.sound_speed);
    if c > 0.0 && v > drift_mach * c {
        return (Outcome::Drifted, None, format!("fluid speed {v:.3} m/s, {:.2} of its sound speed {c:.3} m/s (bound {drift_mach})", v / c));
    }
    let mass = s.fluid.particles as f64;
    if s.steps.escaped as f64 > DRIFT_MASS * mass && mass > 0.0 {
        return (Outcome::Drifted, None, format!("{} of {} fluid particles removed as escaped", s.steps.escaped, s.fluid.particles));
    }
    let takes = s.steps.implicit.as_ref().map(|i| format!("; {:.2} takes per step", i.mean)).unwrap_or_default();
    // A solid-only scene has no fluid (its sound speed is 0) and no Mach number.
    let mach = if c > 0.0 { format!("; peak fluid Mach {:.3}", v / c) } else { String::new() };
    (Outcome::Clean, None, format!("to {} coupled steps{mach}{takes}", s.steps.coupled))
}

/// Every combination of the axes' values, the first axis varying fastest
/// (the map's rows are the second axis).
fn grid(axes: &[(String, Vec<String>)]) -> Vec<Vec<String>> {
    let set = |(k, vals): &(String, Vec<String>)| -> Vec<String> { vals.iter().map(|v| format!("{k}={v}")).collect() };
    match axes {
        [a] => set(a).into_iter().map(|s| vec![s]).collect(),
        [a, b] => set(b).iter().flat_map(|sb| set(a).into_iter().map(move |sa| vec![sa, sb.clone()])).collect(),
        _ => Vec::new(),
    }
}

/// Runs the grid; writes OUT/stress.csv and OUT/stress_map.png.
pub async fn stress(path: &Path, fixed: &[String], axes: &[String], out: &Path, drift_mach: f64) -> Result<Vec<Cell>, String> {
    if !(drift_mach > 0.0 && drift_mach.is_finite()) {
        return Err(format!("--drift-mach {drift_mach}: must be a positive number"));
    }
    let axes: Vec<(String, Vec<String>)> = axes.iter().map(|a| parse_axis(a)).collect::<Result<_, _>>()?;
    if axes.is_empty() || axes.len() > 2 {
        return Err(format!("--set: one or two axes (KEY=V1,V2,...), got {}", axes.len()));
    }
    let combos = grid(&axes);
    let loaded: Vec<LoadedCase> = combos.iter().map(|c| case::load(path, &[fixed, c].concat()).map_err(|e| e.to_string())).collect::<Result<_, _>>()?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let bar = indicatif::ProgressBar::new(combos.len() as u64);
    bar.set_style(indicatif::ProgressStyle::with_template("stress [{bar:30}] {pos}/{len} runs, elapsed {elapsed_precise} eta {eta} {msg}").unwrap().progress_chars("=> "));
    let mut cells = Vec::new();
    for (k, (c, lc)) in combos.iter().zip(&loaded).enumerate() {
        bar.set_message(c.join(" "));
        let dir = out.join(format!("run_{k:03}"));
        let ran = run_case(lc, &dir, true, None).await;
        // summary.json is written however the run ended.
        let cell = match RunSummary::read(&dir) {
            Ok(s) => {
                let (outcome, at, detail) = classify(&s, drift_mach);
                Cell { settings: c.clone(), outcome, at, detail, summary: Some(s) }
            }
            Err(e) => Cell { settings: c.clone(), outcome: Outcome::Failed, at: None, detail: ran.err().unwrap_or(e), summary: None },
        };
        cells.push(cell);
        write_csv(&out.join("stress.csv"), &cells)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    map(&out.join("stress_map.png"), path, fixed, &axes, &cells)?;
    Ok(cells)
}

fn write_csv(path: &Path, cells: &[Cell]) -> Result<(), String> {
    let mut s = String::from("settings,outcome,step,t_s,wall_s,coupled_steps,takes_per_step,fluid_peak_mach,detail\n");
    for c in cells {
        let sum = c.summary.as_ref();
        let (step, t) = c.at.map_or((String::new(), String::new()), |(k, t)| (k.to_string(), t.to_string()));
        let mach = sum.filter(|s| s.fluid.sound_speed > 0.0).map_or(String::new(), |s| (s.fluid.peak_speed / s.fluid.sound_speed).to_string());
        let takes = sum.and_then(|s| s.steps.implicit.as_ref()).map_or(String::new(), |i| i.mean.to_string());
        let _ = writeln!(
            s,
            "{},{},{step},{t},{},{},{takes},{mach},{}",
            c.settings.join(" "),
            c.outcome.name(),
            sum.map_or(0.0, |s| s.timing.wall_seconds),
            sum.map_or(0, |s| s.steps.coupled),
            c.detail.replace(',', ";")
        );
    }
    crate::files::write(path, s)
}

/// The table `cosim stress` prints.
pub fn table(cells: &[Cell]) -> String {
    let w = cells.iter().map(|c| c.settings.join(" ").len()).max().unwrap_or(8).max(8);
    let mut s = format!("{:<w$}  {:<10}  {:>9}  {:>8}  detail\n", "settings", "outcome", "t [s]", "wall [s]");
    for c in cells {
        let t = c.at.map_or("-".to_string(), |(_, t)| format!("{t:.5}"));
        let wall = c.summary.as_ref().map_or("-".to_string(), |s| format!("{:.1}", s.timing.wall_seconds));
        let _ = writeln!(s, "{:<w$}  {:<10}  {t:>9}  {wall:>8}  {}", c.settings.join(" "), c.outcome.name(), c.detail);
    }
    let count = |o: Outcome| cells.iter().filter(|c| c.outcome == o).count();
    let _ = write!(
        s,
        "{} runs: {} clean, {} blew up, {} penetrated, {} drifted, {} failed",
        cells.len(),
        count(Outcome::Clean),
        count(Outcome::BlewUp),
        count(Outcome::Penetrated),
        count(Outcome::Drifted),
        count(Outcome::Failed)
    );
    s
}

/// The map: the first axis across, the second (if any) up; each cell in its
/// outcome's colour with the outcome and, for a run that stopped, its time.
fn map(path: &Path, case: &Path, fixed: &[String], axes: &[(String, Vec<String>)], cells: &[Cell]) -> Result<(), String> {
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    crate::sinks::plot::ensure_font()?;
    let (nx, ny) = (axes[0].1.len(), axes.get(1).map_or(1, |a| a.1.len()));
    let (cw, ch) = (150i32, 80i32);
    // The fixed settings under the title, wrapped.
    let mut lines = vec![String::new()];
    for f in fixed {
        if lines.last().is_some_and(|l| l.len() + f.len() > 90) {
            lines.push(String::new());
        }
        let l = lines.last_mut().expect("one line at least");
        l.push_str(if l.is_empty() { "" } else { "  " });
        l.push_str(f);
    }
    let (left, top, bottom) = (200i32, 70 + 16 * lines.len() as i32, 90i32);
    let size = ((left + cw * nx as i32 + 30).max(720) as u32, (top + ch * ny as i32 + bottom) as u32);
    crate::files::check_output(path)?;
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let e = |x: DrawingAreaErrorKind<_>| x.to_string();
    let stem = case.file_stem().unwrap_or_default().to_string_lossy();
    root.draw(&Text::new(format!("stability of {stem}"), (10, 8), ("sans-serif", 20))).map_err(e)?;
    for (k, l) in lines.iter().enumerate() {
        root.draw(&Text::new(l.clone(), (10, 32 + 16 * k as i32), ("sans-serif", 12))).map_err(e)?;
    }
    let centre = |s: &str, x: i32, y: i32, size: u32| Text::new(s.to_string(), (x, y), ("sans-serif", size).into_font().into_text_style(&root).pos(Pos::new(HPos::Center, VPos::Center)));
    for (k, c) in cells.iter().enumerate() {
        let (i, j) = (k % nx, k / nx);
        let (x0, y0) = (left + cw * i as i32, top + ch * (ny - 1 - j) as i32);
        let (r, g, b) = c.outcome.colour();
        root.draw(&Rectangle::new([(x0, y0), (x0 + cw - 2, y0 + ch - 2)], RGBColor(r, g, b).filled())).map_err(e)?;
        root.draw(&centre(c.outcome.name(), x0 + cw / 2, y0 + ch / 2 - 10, 16)).map_err(e)?;
        let note = match (c.outcome, c.at) {
            // A blow-up in the first steps is a few microseconds in: in ms with its step.
            (_, Some((step, t))) if t < 0.01 => format!("t = {:.3} ms, step {step}", 1e3 * t),
            (_, Some((_, t))) => format!("t = {t:.4} s"),
            (Outcome::Clean, _) => c.summary.as_ref().and_then(|s| s.steps.implicit.as_ref()).map(|i| format!("{:.2} takes/step", i.mean)).unwrap_or_default(),
            _ => String::new(),
        };
        root.draw(&centre(&note, x0 + cw / 2, y0 + ch / 2 + 12, 13)).map_err(e)?;
    }
    for (i, v) in axes[0].1.iter().enumerate() {
        root.draw(&centre(v, left + cw * i as i32 + cw / 2, top + ch * ny as i32 + 14, 14)).map_err(e)?;
    }
    root.draw(&centre(&axes[0].0, left + cw * nx as i32 / 2, top + ch * ny as i32 + 40, 16)).map_err(e)?;
    if let Some((key, vals)) = axes.get(1) {
        for (j, v) in vals.iter().enumerate() {
            let y = top + ch * (ny - 1 - j) as i32 + ch / 2;
            root.draw(&Text::new(v.clone(), (left - 10, y), ("sans-serif", 14).into_font().into_text_style(&root).pos(Pos::new(HPos::Right, VPos::Center)))).map_err(e)?;
        }
        root.draw(&Text::new(key.clone(), (10, top - 25), ("sans-serif", 16))).map_err(e)?;
    }
    root.present().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sinks::summary::BlowUp;

    #[test]
    fn runs_are_classed_by_how_they_ended() {
        let mut s = RunSummary::default();
        s.fluid.sound_speed = 10.0;
        s.fluid.peak_speed = 1.0;
        s.fluid.particles = 1000;
        assert_eq!(classify(&s, DRIFT_MACH).0, Outcome::Clean);
        s.fluid.peak_speed = 3.0;
        assert_eq!(classify(&s, DRIFT_MACH).0, Outcome::Drifted);
        assert_eq!(classify(&s, 0.5).0, Outcome::Clean);
        s.fluid.peak_speed = 1.0;
        s.steps.escaped = 2;
        assert_eq!(classify(&s, DRIFT_MACH).0, Outcome::Drifted);
        s.steps.penetrations = 1;
        assert_eq!(classify(&s, DRIFT_MACH).0, Outcome::Penetrated);
        s.exit = Exit::BlowUp;
        s.blow_up = Some(BlowUp { solver: "fluid-server".into(), step: 9, time: 1e-3, particle: 4, reason: "fluid particle 4: speed 10.1 m/s above the sound speed 9.9 m/s".into() });
        let (o, at, detail) = classify(&s, DRIFT_MACH);
        assert_eq!((o, at), (Outcome::BlewUp, Some((9, 1e-3))));
        assert!(detail.contains("fluid-server") && detail.contains("particle 4"));
        s.blow_up.as_mut().unwrap().reason = "fluid particle 33 entered the solid at (0.08, -0.006)".into();
        assert_eq!(classify(&s, DRIFT_MACH).0, Outcome::Penetrated);
        s.blow_up = None;
        s.exit = Exit::Error;
        assert_eq!(classify(&s, DRIFT_MACH).0, Outcome::Failed);
    }

    #[test]
    fn the_first_axis_varies_fastest() {
        let axes = vec![("a".to_string(), vec!["1".into(), "2".into(), "3".into()]), ("b".to_string(), vec!["x".into(), "y".into()])];
        let g = grid(&axes);
        assert_eq!(g[0], vec!["a=1", "b=x"]);
        assert_eq!(g[1], vec!["a=2", "b=x"]);
        assert_eq!(g[3], vec!["a=1", "b=y"]);
        assert_eq!(g.len(), 6);
    }
}
