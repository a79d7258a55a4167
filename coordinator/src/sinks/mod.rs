//! Where a run's results go: the probe CSV (`probe_csv`), VTK files
//! (`vtk`), the MCAP log (`mcap`), plots against references (`plot`,
//! `compare`) and `summary.json` (`summary`). [`Outputs`] holds the open
//! ones and writes what is due at an output time.

pub mod compare;
pub mod errors;
pub mod mcap;
pub mod plot;
pub mod probe_csv;
pub mod summary;
pub mod vtk;

use crate::case::{read_reference, LoadedCase, ProbeSpec, Side, VtkFormat};
use crate::participant::{Participant, Role};
use crate::schedule::Due;
use cosim_proto as pb;
use mcap::{RunLog, Topic};
use probe_csv::ProbeCsv;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use summary::RunSummary;
use vtk::{write_vtu, Pvd, VtkWriter};

/// A solver's state at an output time.
pub enum Snapshot {
    Fluid(pb::FluidSnapshot),
    Solid(pb::SolidSnapshot),
}

impl Snapshot {
    pub async fn take(p: &mut Participant, particles: bool) -> Result<Snapshot, String> {
        let req = pb::SnapshotRequest { particles };
        Ok(match p.role {
            Role::Fluid => Snapshot::Fluid(p.call("Snapshot", req).await?),
            Role::Solid => Snapshot::Solid(p.call("Snapshot", req).await?),
        })
    }

    fn probe_values(&self) -> &[f64] {
        match self {
            Snapshot::Fluid(s) => &s.probe_values,
            Snapshot::Solid(s) => &s.probe_values,
        }
    }

    /// Writes the particles with every field the solver sent, and each
    /// particle's number as blow-up reports give it (`particle`; -1 for walls).
    pub fn write_vtu(self, path: &Path, format: VtkFormat) -> Result<(), String> {
        let r = match self {
            Snapshot::Fluid(s) => {
                let nf = s.fluid_count as usize;
                let wall: Vec<f64> = (0..s.x.len()).map(|i| if i < nf { 0.0 } else { 1.0 }).collect();
                let id: Vec<f64> = (0..s.x.len()).map(|i| if i < nf { s.particle_id.get(i).map_or(i as f64, |&k| k as f64) } else { -1.0 }).collect();
                write_vtu(path, format, [&s.x, &s.y, &s.z], &[("pressure", &s.pressure), ("density", &s.density), ("wall", &wall), ("particle", &id)], &[("velocity", [&s.vx, &s.vy, &s.vz])])
            }
            Snapshot::Solid(s) => {
                let clamped: Vec<f64> = s.clamped.iter().map(|&c| c as f64).collect();
                let id: Vec<f64> = (0..s.x.len()).map(|i| i as f64).collect();
                let scalars: [(&str, &[f64]); 4] = [("sigma_yy", &s.sigma_yy), ("von_mises", &s.von_mises), ("clamped", &clamped), ("particle", &id)];
                write_vtu(path, format, [&s.x, &s.y, &s.z], &scalars, &[("displacement", [&s.ux, &s.uy, &s.uz]), ("velocity", [&s.vx, &s.vy, &s.vz])])
            }
        };
        r.map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// Probe values a solver answered with its last Advance (asked for when the
/// step ends at a probe time), with the time they hold at. An output time
/// uses them instead of a Snapshot call, unless it writes VTK or the solver
/// did not answer them (a solver may ignore the request's `probes`).
#[derive(Default)]
pub struct AnsweredProbes {
    by_role: [Option<(f64, Vec<f64>)>; 2],
}

impl AnsweredProbes {
    pub fn set(&mut self, role: Role, t: f64, values: Option<Vec<f64>>) {
        self.by_role[role as usize] = values.map(|v| (t, v));
    }

    fn take(&mut self, role: Role, t: f64, n: usize) -> Option<Vec<f64>> {
        self.by_role[role as usize].take().filter(|(pt, v)| (pt - t).abs() < 1e-12 * t.abs().max(1.0) && v.len() == n).map(|(_, v)| v)
    }
}

/// The probe table as it grows: each row written to the CSV as it comes.
struct ProbeTable {
    specs: Vec<ProbeSpec>,
    /// For each role, the case's index of each probe it answers, in its order.
    columns: [Vec<usize>; 2],
    csv: Option<ProbeCsv>,
    series: Vec<Vec<f64>>,
    times: Vec<f64>,
}

pub struct Outputs {
    out: PathBuf,
    stem: String,
    probes: ProbeTable,
    vtk: Option<VtkWriter>,
    vtk_format: VtkFormat,
    pvd: [Pvd; 2],
    vtk_count: usize,
    pub log: Option<RunLog>,
}

impl Outputs {
    /// Opens the probe CSV, the VTK writer and the log (with the case and the
    /// configurations the solvers got as its first messages). Resuming from
    /// a checkpoint: the CSV is cut where the checkpoint left it and goes on,
    /// the probe table and the VTK series are the checkpoint's, and the log
    /// is a new file, NAME.from_step_K.mcap.
    pub fn open(lc: &LoadedCase, out: &Path, config: &pb::RunConfig, resume: Option<&pb::Checkpoint>) -> Result<Outputs, String> {
        let (case, stem) = (&lc.case, lc.stem());
        let specs = case.probes.clone();
        let columns = [Side::Fluid, Side::Solid].map(|side| (0..specs.len()).filter(|&k| specs[k].kind.side() == side).collect());
        let headers: Vec<String> = specs.iter().map(ProbeSpec::header).collect();
        let csv_path = out.join(format!("{stem}_probes.csv"));
        let csv = match (specs.is_empty(), resume) {
            (true, _) => None,
            (false, None) => Some(ProbeCsv::create(&csv_path, &headers).map_err(|e| format!("{}: {e}", csv_path.display()))?),
            (false, Some(ck)) => Some(ProbeCsv::append(&csv_path, ck.csv_bytes).map_err(|e| format!("{}: {e}", csv_path.display()))?),
        };
        let n = specs.len();
        let mut probes = ProbeTable { specs, columns, csv, series: vec![Vec::new(); n], times: Vec::new() };
        let (mut pvd, mut vtk_count) = (<[Pvd; 2]>::default(), 0);
        let mut log_name = format!("{stem}.mcap");
        if let Some(ck) = resume {
            if ck.probe_series.len() != n || ck.probe_series.iter().any(|s| s.values.len() != ck.probe_times.len()) {
                return Err(format!("the checkpoint's probe table does not fit the case's {n} probes"));
            }
            probes.times = ck.probe_times.clone();
            probes.series = ck.probe_series.iter().map(|s| s.values.clone()).collect();
            for e in &ck.pvd {
                if let [role, t] = e.values[..] {
                    pvd[(role as usize).min(1)].push(t, &e.name);
                }
            }
            vtk_count = ck.vtk_count as usize;
            log_name = format!("{stem}.from_step_{}.mcap", ck.step);
        }
        let log = if case.run.log_every > 0 { Some(open_log(lc, &out.join(log_name), config, resume)?) } else { None };
        let vtk = if case.run.vtk { Some(VtkWriter::new()?) } else { None };
        Ok(Outputs { out: out.to_path_buf(), stem, probes, vtk, vtk_format: case.run.vtk_format, pvd, vtk_count, log })
    }

    /// The outputs' part of a checkpoint: the CSV's length on disk, the
    /// probe table, the VTK series.
    pub fn save_into(&mut self, ck: &mut pb::Checkpoint) -> Result<(), String> {
        let t = &mut self.probes;
        if let Some(c) = t.csv.as_mut() {
            ck.csv_bytes = c.synced_len().map_err(|e| format!("{}: {e}", c.path.display()))?;
        }
        ck.probe_times = t.times.clone();
        ck.probe_series = t.specs.iter().zip(&t.series).map(|(p, s)| pb::NamedArray { name: p.name.clone(), values: s.clone(), integers: Vec::new() }).collect();
        ck.vtk_count = self.vtk_count as u64;
        ck.pvd = (0..2).flat_map(|r| self.pvd[r].entries().iter().map(move |(t, f)| pb::NamedArray { name: f.clone(), values: vec![r as f64, *t], integers: Vec::new() })).collect();
        Ok(())
    }

    /// The outputs due at t: a probe row (from the Advance answers or a
    /// Snapshot), and VTK files when due.
    pub async fn write(&mut self, t: f64, due: Due, solvers: &mut [&mut Participant], answered: &mut AnsweredProbes, sum: &mut RunSummary) -> Result<(), String> {
        let mut row = vec![f64::NAN; self.probes.specs.len()];
        for p in solvers.iter_mut() {
            let columns = &self.probes.columns[p.role as usize];
            if let Some(v) = answered.take(p.role, t, columns.len()).filter(|_| !due.vtk) {
                columns.iter().zip(&v).for_each(|(&i, &x)| row[i] = x);
                continue;
            }
            let snap = Snapshot::take(p, due.vtk).await?;
            sum.solver_mut(p.role).snapshots += 1;
            for (k, &i) in columns.iter().enumerate() {
                row[i] = snap.probe_values().get(k).copied().unwrap_or(f64::NAN);
            }
            if let Some(vtk) = self.vtk.as_mut().filter(|_| due.vtk) {
                let side = p.role.side();
                let file = format!("{}_{side}_{:05}.vtu", self.stem, self.vtk_count);
                let (path, format) = (self.out.join(&file), self.vtk_format);
                vtk.write(move || snap.write_vtu(&path, format))?;
                self.pvd[p.role as usize].push(t, &file);
            }
        }
        if due.vtk {
            self.vtk_count += 1;
        }
        let table = &mut self.probes;
        for (k, p) in table.specs.iter().enumerate() {
            row[k] = (row[k] - p.offset) * p.scale;
            table.series[k].push(row[k]);
        }
        table.times.push(t);
        if let Some(c) = table.csv.as_mut() {
            c.row(t, &row).map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// Closes the log and the VTK series (their `.pvd` per solver).
    pub fn close(&mut self, roles: &[Role], sum: &mut RunSummary) -> Result<(), String> {
        if let Some(mut l) = self.log.take() {
            sum.log.bytes = l.bytes_queued;
            let w = l.finish()?;
            (sum.log.messages, sum.log.writer_cpu_seconds) = (w.messages, w.writer_cpu_seconds);
        }
        if let Some(mut vtk) = self.vtk.take() {
            vtk.finish()?;
            for &r in roles {
                let side = r.side();
                self.pvd[r as usize].write(&self.out.join(format!("{}_{side}.pvd", self.stem))).map_err(|e| e.to_string())?;
            }
        }
        Ok(())
    }

    /// The probes against their references (and analytical values): the
    /// comparisons, bands and errors in the summary, and a plot of each.
    pub fn judge(self, lc: &LoadedCase, sum: &mut RunSummary) -> Result<(), String> {
        let t = self.probes;
        let mut failed = Vec::new();
        for (k, p) in t.specs.iter().enumerate() {
            let ts: Vec<f64> = t.times.iter().map(|t| t * p.time_scale).collect();
            let mut refs = Vec::new();
            for r in &p.reference {
                let pts = read_reference(lc.dir(), r)?;
                let label = r.label.clone().unwrap_or_else(|| r.file.clone());
                sum.probes.comparisons.extend(compare::compare(&p.name, &label, &ts, &t.series[k], &pts));
                refs.push((label, pts));
            }
            let checked = p.band.and_then(|tol| {
                let curves: Vec<&[(f64, f64)]> = refs.iter().map(|(_, pts)| pts.as_slice()).collect();
                compare::band(&p.name, &ts, &t.series[k], &curves, tol)
            });
            if !refs.is_empty() || p.expect.is_some() {
                let path = self.out.join(format!("{}_{}.png", self.stem, p.name));
                let axes = plot::Axes { x: p.time_quantity(), y: p.quantity() };
                if let Err(e) = plot::plot(&path, &format!("{}: {}", self.stem, p.name), &axes, &ts, &t.series[k], &refs, checked.as_ref(), p.expect) {
                    failed.push(format!("{}: {e}", path.display()));
                }
            }
            sum.probes.bands.extend(checked);
        }
        sum.probes.csv = t.csv.map(|c| c.path);
        sum.probes.names = t.specs.iter().map(|p| p.name.clone()).collect();
        sum.probes.series = t.series;
        sum.probes.times = t.times;
        sum.probes.errors = errors::errors(lc, sum);
        // An output that failed fails the run (exit 1), after all the others are written.
        match failed.is_empty() {
            true => Ok(()),
            false => Err(format!("plot not written: {}", failed.join("; "))),
        }
    }
}

fn open_log(lc: &LoadedCase, path: &Path, config: &pb::RunConfig, resume: Option<&pb::Checkpoint>) -> Result<RunLog, String> {
    let mut l = RunLog::create(path, lc.case.run.log_compression.mcap(), lc.case.run.probe_interval.unwrap_or(lc.case.run.output_interval))?;
    let meta = [("path", lc.path.display().to_string()), ("toml", lc.text.clone()), ("overrides", lc.overrides.join(" "))];
    l.metadata("case", meta.into_iter().map(|(k, v)| (k.to_string(), v)).collect::<BTreeMap<_, _>>());
    if let Some(ck) = resume {
        let meta = [("step", ck.step.to_string()), ("t", ck.t.to_string())];
        l.metadata("resumed_from", meta.into_iter().map(|(k, v)| (k.to_string(), v)).collect::<BTreeMap<_, _>>());
    }
    l.attach("case.toml", "application/toml", lc.text.clone().into_bytes());
    l.write(Topic::Config, 0.0, config);
    if let Some(ck) = resume {
        l.write(Topic::ResumedFrom, ck.t, ck);
    }
    Ok(l)
}
