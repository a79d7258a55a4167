//! `cosim replay LOG.mcap --solver fluid|solid`: re-drive one solver alone from
//! a run log (its configuration, each step's t and dt and the partner's data it
//! received) and check that it reproduces the logged exchanges bit for bit.

use crate::launch::{builtin_command, launch};
use crate::log::Topic;
use cosim_proto as pb;
use prost::Message;
use std::path::Path;
use std::time::Duration;

#[derive(Default)]
struct Step {
    header: pb::StepHeader,
    kin: Option<pb::SolidKinematics>,
    loads: Option<pb::FluidLoads>,
    fluid_stats: Option<pb::StepStats>,
    solid_stats: Option<pb::StepStats>,
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn kin_equal(a: &pb::SolidKinematics, b: &pb::SolidKinematics) -> bool {
    same_bits(&a.x, &b.x)
        && same_bits(&a.y, &b.y)
        && same_bits(&a.vx, &b.vx)
        && same_bits(&a.vy, &b.vy)
        && same_bits(&a.ax, &b.ax)
        && same_bits(&a.ay, &b.ay)
        && same_bits(&a.volume, &b.volume)
        && same_bits(&a.segment_length, &b.segment_length)
}

fn loads_equal(a: &pb::FluidLoads, b: &pb::FluidLoads) -> bool {
    same_bits(&a.pressure, &b.pressure) && same_bits(&a.force_x, &b.force_x) && same_bits(&a.force_y, &b.force_y)
}

fn stats_equal(a: &pb::StepStats, b: &pb::StepStats) -> bool {
    a.kinetic_energy.to_bits() == b.kinetic_energy.to_bits() && a.momentum_x.to_bits() == b.momentum_x.to_bits() && a.momentum_y.to_bits() == b.momentum_y.to_bits() && a.substeps == b.substeps
}

/// Returns the number of steps replayed and checked.
pub async fn replay(log: &Path, solver: &str) -> Result<u64, String> {
    let bytes = std::fs::read(log).map_err(|e| format!("{}: {e}", log.display()))?;
    let mut config: Option<pb::RunConfig> = None;
    let mut steps: Vec<Step> = Vec::new();
    for m in mcap::MessageStream::new(&bytes).map_err(|e| format!("{}: {e}", log.display()))? {
        let m = m.map_err(|e| format!("{}: {e}", log.display()))?;
        let d = m.data.as_ref();
        let topic = m.channel.topic.as_str();
        let dec = |e: prost::DecodeError| format!("{}: {topic}: {e}", log.display());
        if topic == Topic::Config.name() {
            config = Some(pb::RunConfig::decode(d).map_err(dec)?);
        } else if topic == Topic::Step.name() {
            steps.push(Step { header: pb::StepHeader::decode(d).map_err(dec)?, ..Default::default() });
        } else if let Some(s) = steps.last_mut() {
            match topic {
                t if t == Topic::SolidToFluid.name() => s.kin = Some(pb::SolidKinematics::decode(d).map_err(dec)?),
                t if t == Topic::FluidToSolid.name() => s.loads = Some(pb::FluidLoads::decode(d).map_err(dec)?),
                t if t == Topic::FluidStats.name() => s.fluid_stats = Some(pb::StepStats::decode(d).map_err(dec)?),
                t if t == Topic::SolidStats.name() => s.solid_stats = Some(pb::StepStats::decode(d).map_err(dec)?),
                _ => {}
            }
        }
    }
    let config = config.ok_or_else(|| format!("{}: no /config message", log.display()))?;
    for w in steps.windows(2) {
        if w[1].header.step != w[0].header.step + 1 {
            return Err(format!("{}: steps {} -> {}: the run logged every N-th step; replay needs run.log_every = 1", log.display(), w[0].header.step, w[1].header.step));
        }
    }
    let deadline = Duration::from_secs(600);
    let mut checked = 0;
    match solver {
        "fluid" => {
            let cfg = config.fluid.ok_or("the log has no fluid configuration")?;
            let mut p = launch("fluid-server", &builtin_command("fluid-server"), "cosim.v1.FluidSolver").await.map_err(|e| e.to_string())?;
            let mut c = pb::fluid_solver_client::FluidSolverClient::new(p.channel.clone()).max_decoding_message_size(pb::MAX_MESSAGE_BYTES).max_encoding_message_size(pb::MAX_MESSAGE_BYTES);
            c.configure(cfg).await.map_err(|e| p.explain("Configure", &e))?;
            for s in &steps {
                let req = pb::FluidAdvanceRequest { t: s.header.t, dt: s.header.dt, solid: s.kin.clone(), probes: false };
                let r = tokio::time::timeout(deadline, c.advance(req)).await.map_err(|_| "Advance deadline".to_string())?.map_err(|e| p.explain("Advance", &e))?.into_inner();
                if let Some(l) = &s.loads {
                    if !loads_equal(l, &r.loads.clone().unwrap_or_default()) {
                        return Err(format!("step {} (t = {}): replayed fluid loads differ from the log", s.header.step, s.header.t));
                    }
                }
                if let Some(st) = &s.fluid_stats {
                    if !stats_equal(st, &r.stats.clone().unwrap_or_default()) {
                        return Err(format!("step {} (t = {}): replayed fluid statistics differ from the log", s.header.step, s.header.t));
                    }
                }
                checked += 1;
            }
            let _ = c.shutdown(pb::ShutdownRequest {}).await;
            p.stop().await;
        }
        "solid" => {
            let cfg = config.solid.ok_or("the log has no solid configuration")?;
            let mut p = launch("solid-server", &builtin_command("solid-server"), "cosim.v1.SolidSolver").await.map_err(|e| e.to_string())?;
            let mut c = pb::solid_solver_client::SolidSolverClient::new(p.channel.clone()).max_decoding_message_size(pb::MAX_MESSAGE_BYTES).max_encoding_message_size(pb::MAX_MESSAGE_BYTES);
            c.configure(cfg).await.map_err(|e| p.explain("Configure", &e))?;
            for (k, s) in steps.iter().enumerate() {
                let req = pb::SolidAdvanceRequest { t: s.header.t, dt: s.header.dt, loads: s.loads.clone(), probes: false };
                let r = tokio::time::timeout(deadline, c.advance(req)).await.map_err(|_| "Advance deadline".to_string())?.map_err(|e| p.explain("Advance", &e))?.into_inner();
                // What the solid returns at step n is what the fluid received at n + 1.
                if let Some(next) = steps.get(k + 1).and_then(|n| n.kin.as_ref()) {
                    if !kin_equal(next, &r.kinematics.clone().unwrap_or_default()) {
                        return Err(format!("step {} (t = {}): replayed solid kinematics differ from the log", s.header.step, s.header.t));
                    }
                }
                if let Some(st) = &s.solid_stats {
                    if !stats_equal(st, &r.stats.clone().unwrap_or_default()) {
                        return Err(format!("step {} (t = {}): replayed solid statistics differ from the log", s.header.step, s.header.t));
                    }
                }
                checked += 1;
            }
            let _ = c.shutdown(pb::ShutdownRequest {}).await;
            p.stop().await;
        }
        other => return Err(format!("--solver must be fluid or solid, not {other:?}")),
    }
    Ok(checked)
}
