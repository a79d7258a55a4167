//! `cosim replay LOG.mcap --solver fluid|solid`: re-drive one solver alone from
//! a run log (its configuration, each step's t and dt and the partner's data it
//! received) and check that it reproduces the logged exchanges bit for bit:
//! the same bytes, as both are encoded by the solver from the same values.
//! With `--until STEP` (or `--at-time T`) it stops at the start of that step
//! and, with `--dump DIR`, writes the solver's full state there (VTK of
//! every particle and field) and the interface data exchanged at that step
//! (CSV); `--dump-every N` also writes every N-th step before it.

use crate::log::read::LogSteps;
use crate::participant::{Participant, Role};
use crate::sinks::summary::BlowUp;
use crate::wire::AdvanceRequest;
use cosim_proto as pb;
use std::path::Path;
use std::time::Duration;

/// The logged statistics a replay must reproduce: energy, momentum, substeps
/// and the blow-up, penetration and escape reports (not the timings).
fn stats_equal(a: &pb::StepStats, b: &pb::StepStats) -> bool {
    a.kinetic_energy.to_bits() == b.kinetic_energy.to_bits()
        && a.momentum_x.to_bits() == b.momentum_x.to_bits()
        && a.momentum_y.to_bits() == b.momentum_y.to_bits()
        && a.substeps == b.substeps
        && a.blow_up == b.blow_up
        && a.first_penetration == b.first_penetration
        && a.first_escape == b.first_escape
}

/// What a replay found: the steps it re-drove and checked, and the blow-up
/// the log ends in (the replayed solver reported the same), if the run
/// stopped on one.
pub struct Replayed {
    pub steps: u64,
    pub blow_up: Option<BlowUp>,
    /// The step it stopped at (`until`), with its time.
    pub stopped: Option<(u64, f64)>,
    /// The files it dumped.
    pub dumped: Vec<std::path::PathBuf>,
}

/// Where a replay stops and what it writes on the way.
#[derive(Default, Clone)]
pub struct Stop {
    /// Stop at the start of this coupled step (the state after the step before).
    pub until: Option<u64>,
    /// Stop at the start of the first step at or after this time, s.
    pub at_time: Option<f64>,
    /// Write the state where it stops (and at every `dump_every`-th step) here.
    pub dump: Option<std::path::PathBuf>,
    pub dump_every: Option<u64>,
}

impl Stop {
    fn reached(&self, h: &pb::StepHeader) -> bool {
        self.until.is_some_and(|u| h.step >= u) || self.at_time.is_some_and(|t| h.t >= t - 1e-12 * t.abs().max(1.0))
    }
}

/// The particles as dots coloured by `value` (blue to red over its range),
/// the fastest one ringed: a look at a dumped state without ParaView.
fn picture(path: &Path, title: &str, x: &[f64], y: &[f64], value: &[f64]) -> Result<(), String> {
    use plotters::prelude::*;
    crate::sinks::plot::ensure_font()?;
    let finite = |v: &&f64| v.is_finite();
    let range = |a: &[f64]| a.iter().filter(finite).fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
    let ((x0, x1), (y0, y1), (v0, v1)) = (range(x), range(y), range(value));
    if x0 > x1 || y0 > y1 {
        return Ok(());
    }
    let span = (x1 - x0).max(y1 - y0).max(1e-9) * 0.05;
    crate::files::check_output(path)?;
    let root = BitMapBackend::new(path, (1000, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{title} {v0:.3e} (blue) to {v1:.3e} (red) m/s"), ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(x0 - span..x1 + span, y0 - span..y1 + span)
        .map_err(|e| e.to_string())?;
    chart.configure_mesh().x_desc("x [m]").y_desc("y [m]").draw().map_err(|e| e.to_string())?;
    let colour = |v: f64| {
        let u = if v1 > v0 && v.is_finite() { ((v - v0) / (v1 - v0)).clamp(0.0, 1.0) } else { 0.0 };
        RGBColor((255.0 * u) as u8, 40, (255.0 * (1.0 - u)) as u8)
    };
    chart.draw_series(x.iter().zip(y).zip(value).map(|((&a, &b), &v)| Circle::new((a, b), 2, colour(v).filled()))).map_err(|e| e.to_string())?;
    if let Some(k) = (0..value.len()).filter(|&k| value[k].is_finite()).max_by(|&a, &b| value[a].total_cmp(&value[b])) {
        chart.draw_series(std::iter::once(Circle::new((x[k], y[k]), 9, BLACK.stroke_width(2)))).map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Writes the replayed solver's state at the start of step `h` (VTK) and the
/// interface data the step begins with (CSV): the coupling particles the
/// fluid receives in it and the loads the fluid answered in the step before.
async fn dump(p: &mut Participant, dir: &Path, h: &pb::StepHeader, kin: Option<&bytes::Bytes>, loads: Option<&bytes::Bytes>) -> Result<Vec<std::path::PathBuf>, String> {
    use prost::Message;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let side = p.role.side();
    let vtu = dir.join(format!("{side}_step{:07}.vtu", h.step));
    let snap = crate::sinks::Snapshot::take(p, true).await?;
    let png = dir.join(format!("{side}_step{:07}.png", h.step));
    let (x, y, vx, vy) = match &snap {
        crate::sinks::Snapshot::Fluid(s) => (&s.x, &s.y, &s.vx, &s.vy),
        crate::sinks::Snapshot::Solid(s) => (&s.x, &s.y, &s.vx, &s.vy),
    };
    let speed: Vec<f64> = vx.iter().zip(vy.iter()).map(|(a, b)| a.hypot(*b)).collect();
    picture(&png, &format!("{side} at the start of step {} (t = {:.6} s): speed", h.step, h.t), x, y, &speed)?;
    snap.write_vtu(&vtu, crate::case::VtkFormat::Ascii)?;
    let mut files = vec![vtu, png];
    if kin.is_some() || loads.is_some() {
        let k = kin.and_then(|b| pb::SolidKinematics::decode(b.as_ref()).ok()).unwrap_or_default();
        let l = loads.and_then(|b| pb::FluidLoads::decode(b.as_ref()).ok()).unwrap_or_default();
        let n = k.x.len().max(l.pressure.len());
        let mut normal = vec![[f64::NAN; 3]; n];
        for (j, &i) in k.interface_index.iter().enumerate() {
            if let Some(slot) = normal.get_mut(i as usize) {
                *slot = [k.normal_x[j], k.normal_y[j], k.segment_length[j]];
            }
        }
        let g = |a: &[f64], i: usize| a.get(i).copied().unwrap_or(f64::NAN);
        let mut text = String::from("t [s],coupling particle,x [m],y [m],vx [m/s],vy [m/s],volume [m^2],normal_x,normal_y,segment_length [m],pressure of the step before [Pa],force_x of the step before [N],force_y of the step before [N]\n");
        for i in 0..n {
            let [nx, ny, ds] = normal[i];
            text += &format!(
                "{},{i},{},{},{},{},{},{nx},{ny},{ds},{},{},{}\n",
                h.t,
                g(&k.x, i),
                g(&k.y, i),
                g(&k.vx, i),
                g(&k.vy, i),
                g(&k.volume, i),
                g(&l.pressure, i),
                g(&l.force_x, i),
                g(&l.force_y, i)
            );
        }
        let csv = dir.join(format!("interface_step{:07}.csv", h.step));
        crate::files::write(&csv, text)?;
        files.push(csv);
    }
    Ok(files)
}

/// Which solver `cosim replay` re-drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    Fluid,
    Solid,
}

impl Which {
    pub fn role(self) -> Role {
        match self {
            Which::Fluid => Role::Fluid,
            Which::Solid => Role::Solid,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Which::Fluid => "fluid",
            Which::Solid => "solid",
        }
    }
}

/// Configures the replayed solver as the log says the run did.
async fn configure(p: &mut Participant, config: pb::RunConfig) -> Result<(), String> {
    let missing = |what: &str| format!("the log has no {what} configuration");
    match p.role {
        Role::Fluid => p.call::<_, pb::FluidConfigureResponse>("Configure", config.fluid.ok_or_else(|| missing("fluid"))?).await.map(|_| ()),
        Role::Solid => p.call::<_, pb::SolidConfigureResponse>("Configure", config.solid.ok_or_else(|| missing("solid"))?).await.map(|_| ()),
    }
}

/// Re-drives `which` from the log and checks every answer against it: what
/// it sent its partner (the fluid's loads at step n; the solid's kinematics,
/// which the fluid received at n + 1) and its statistics.
pub async fn replay(log: &Path, which: Which, stop: &Stop) -> Result<Replayed, String> {
    let role = which.role();
    let mut steps = LogSteps::open(log)?;
    let config = steps.config().clone();
    let logged_by = match role {
        Role::Fluid => config.fluid_solver.clone(),
        Role::Solid => config.solid_solver.clone(),
    };
    // The built-in server that made the log (the solid has two), else the
    // role's own, with a note that the log came from another solver.
    let builtins: &[&'static str] = if role == Role::Solid { &["solid-server", "fe-solid-server"] } else { &["fluid-server"] };
    let program = logged_by.as_ref().filter(|id| id.address.is_empty()).and_then(|id| id.command.first().cloned()).unwrap_or_default();
    let same = builtins.iter().copied().find(|b| Path::new(&program).file_name().is_some_and(|f| f == *b));
    let builtin = same.unwrap_or(role.builtin());
    let other_solver = match (&logged_by, same) {
        (Some(id), None) => format!(
            "; note: the log was made by {} ({}), which is not a built-in solver: the replay drives the built-in {builtin}",
            id.name,
            if id.address.is_empty() { id.command.join(" ") } else { id.address.clone() }
        ),
        _ => String::new(),
    };
    let mut p = Participant::start(role, None, builtin, Duration::from_secs(600), Path::new(".")).await?;
    let resumed_from = steps.resumed_from.take();
    let result = async {
        configure(&mut p, config).await?;
        // A resumed run's log starts at its checkpoint: the solver is restored there.
        if let Some(ck) = resumed_from {
            let state = if role == Role::Fluid { ck.fluid } else { ck.solid };
            let state = state.ok_or_else(|| format!("{}: the checkpoint it resumed from holds no {} state", log.display(), which.name()))?;
            let _: pb::RestoreStateResponse = p.call("RestoreState", state).await?;
        }
        let (mut checked, mut blow_up, mut last) = (0, None, None);
        let (mut stopped, mut dumped, mut prev_loads) = (None, Vec::new(), None);
        let mut next = steps.next_step()?;
        while let Some(s) = next {
            let at_stop = stop.reached(&s.header);
            if let Some(dir) = &stop.dump {
                if at_stop || stop.dump_every.is_some_and(|k| s.header.step.is_multiple_of(k.max(1))) {
                    dumped.extend(dump(&mut p, dir, &s.header, s.kin.as_ref(), prev_loads.as_ref()).await?);
                }
            }
            if at_stop {
                stopped = Some((s.header.step, s.header.t));
                break;
            }
            next = steps.next_step()?;
            // (The implicit scheme's further takes of a step repeat its number.)
            let retake = s.header.iteration > 0 && last == Some(s.header.step);
            if last.is_some_and(|l: u64| s.header.step != l + 1) && !retake {
                return Err(format!("{}: steps {} -> {}: the run logged every N-th step; replay needs run.log_every = 1", log.display(), last.unwrap_or(0), s.header.step));
            }
            last = Some(s.header.step);
            prev_loads = s.loads.clone();
            let (input, expected, logged) = match role {
                Role::Fluid => (s.kin, s.loads, s.fluid_stats),
                // Under the implicit scheme the solid's answer is logged as
                // it came; the next take's kinematics are its relaxation.
                Role::Solid => (s.loads, s.answer.clone().or_else(|| next.as_ref().and_then(|n| n.kin.clone())), s.solid_stats),
            };
            // No statistics: the run did not drive this solver in this step (the fluid blew up).
            let Some(logged) = logged else { continue };
            let r = p.advance(AdvanceRequest { t: s.header.t, dt: s.header.dt, partner: input, probes: false, take: s.header.take }).await?;
            let differs = |what: &str| format!("step {} (t = {}): replayed {} {what} differ from the log", s.header.step, s.header.t, which.name());
            if let Some(e) = expected.filter(|e| Some(e) != r.partner.as_ref()) {
                let what = if role == Role::Fluid { "loads" } else { "kinematics" };
                let first = crate::log::diff::first_value_difference(role == Role::Solid, &e, r.partner.as_deref().unwrap_or_default());
                return Err(format!("{}: first at {}{}", differs(what), first.unwrap_or_else(|| "a field's length or encoding".into()), other_solver));
            }
            if !stats_equal(&logged, &r.stats.unwrap_or_default()) {
                return Err(format!("{}{other_solver}", differs("statistics")));
            }
            blow_up = blow_up.or(logged.blow_up.as_ref().map(|b| BlowUp::new(p.name(), b)));
            checked += 1;
        }
        if stopped.is_none() && (stop.until.is_some() || stop.at_time.is_some()) {
            return Err(format!("{}: the log ends after {checked} steps, before the step to stop at{}", log.display(), steps.end_note()));
        }
        Ok(Replayed { steps: checked, blow_up, stopped, dumped })
    }
    .await;
    p.shutdown(false).await;
    result
}
