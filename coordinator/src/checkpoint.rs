//! Checkpoints (`run.checkpoint_interval`) and `cosim run --resume OUT`.
//!
//! A checkpoint is taken at a probe time, after its row is written: both
//! solvers' states (SaveState, opaque here), the step and time, the output
//! schedule, the solvers' last stable steps, the solid's last kinematics,
//! the probe table so far and the CSV's length, and the summary's counters.
//! It replaces OUT/NAME.checkpoint whole (written beside it, synced, then
//! renamed), so a kill at any moment leaves the last complete one. A resumed
//! run configures fresh solvers as the first run did, restores their states
//! and goes on: every exchange and probe row from there is the one the
//! uninterrupted run gives, bit for bit. Its log is a new file,
//! NAME.from_step_K.mcap, as the first run's log may be cut anywhere after K.

use crate::case::{self, LoadedCase, Run};
use cosim_proto as pb;
use prost::Message;
use std::io::Write;
use std::path::{Path, PathBuf};

/// `Checkpoint.version` this coordinator writes and reads.
pub const VERSION: u32 = 2;

/// Times within this of a checkpoint time count as at it (the schedule's).
const EPS: f64 = 1e-12;

pub fn file(out: &Path, stem: &str) -> PathBuf {
    out.join(format!("{stem}.checkpoint"))
}

/// When the next checkpoint is due.
pub struct Checkpoints {
    interval: Option<f64>,
    pub next: f64,
}

impl Checkpoints {
    pub fn new(run: &Run) -> Self {
        Checkpoints { interval: run.checkpoint_interval, next: run.checkpoint_interval.unwrap_or(f64::INFINITY) }
    }

    /// A checkpoint is due at the probe time t (never at t = 0 or the end).
    pub fn due(&self, t: f64, end: f64) -> bool {
        t >= self.next - EPS * t.max(1.0) && t < end - EPS * end.max(1.0)
    }

    /// The next one after t.
    pub fn done(&mut self, t: f64) {
        if let Some(dt) = self.interval {
            while self.next <= t + EPS * t.max(1.0) {
                self.next += dt;
            }
        }
    }
}

/// Writes `ck` to `path` so that a kill leaves either the old file or the
/// new one whole; its size.
pub fn write(path: &Path, ck: &pb::Checkpoint) -> Result<u64, String> {
    let tmp = path.with_extension("checkpoint.partial");
    let err = |p: &Path, e: std::io::Error| format!("{}: writing the checkpoint: {e}", p.display());
    let bytes = sealed(ck);
    let mut f = crate::files::create(&tmp)?;
    f.write_all(&bytes).and_then(|_| f.sync_all()).map_err(|e| err(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| err(path, e))?;
    Ok(bytes.len() as u64)
}

/// `Checkpoint.digest` as the last 10 bytes of the encoding: its key
/// (field 22, fixed64) and the FNV-1a of every byte before it, which are
/// the message encoded with the digest 0 (prost writes fields in order).
const DIGEST_KEY: [u8; 2] = [22 << 3 | 1, 1];

/// The encoding of `ck` with its digest.
fn sealed(ck: &pb::Checkpoint) -> Vec<u8> {
    let mut bytes = ck.encode_to_vec();
    debug_assert!(ck.digest == 0, "a checkpoint is sealed once");
    let d = pb::digest(&bytes);
    bytes.extend_from_slice(&DIGEST_KEY);
    bytes.extend_from_slice(&d.to_le_bytes());
    bytes
}

/// Whether `bytes` end with the digest of what precedes it.
fn intact(bytes: &[u8]) -> bool {
    let Some(n) = bytes.len().checked_sub(10) else { return false };
    let (body, tail) = bytes.split_at(n);
    tail[..2] == DIGEST_KEY && u64::from_le_bytes(tail[2..].try_into().expect("8 bytes")) == pb::digest(body)
}

/// The checkpoint in a run's output directory, and the case it was made of.
pub fn read(out: &Path) -> Result<(pb::Checkpoint, LoadedCase), String> {
    let shown = out.display();
    let entries = std::fs::read_dir(out).map_err(|e| format!("{shown}: {e}"))?;
    let found: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "checkpoint")).collect();
    let path = match found.as_slice() {
        [p] => p.clone(),
        [] => return Err(format!("{shown}: no checkpoint (NAME.checkpoint) to resume from: the run had no run.checkpoint_interval, or stopped before its first")),
        _ => return Err(format!("{shown}: several checkpoints ({}); resume one run per directory", found.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))),
    };
    let bytes = crate::files::read_regular(&path, crate::files::CHECKPOINT_MAX_BYTES)?;
    if !intact(&bytes) {
        return Err(format!("{}: damaged (or not a checkpoint of this cosim): its bytes do not match the digest it was written with; refused, as a resumed run would not be the same run", path.display()));
    }
    let ck = pb::Checkpoint::decode(bytes.as_slice()).map_err(|e| format!("{}: not a checkpoint: {e}", path.display()))?;
    if ck.version != VERSION {
        return Err(format!("{}: checkpoint version {}, this cosim reads {VERSION}", path.display(), ck.version));
    }
    let lc = case::parse(Path::new(&ck.case_path), ck.case_toml.clone(), &ck.overrides).map_err(|e| format!("{}: the checkpoint's case: {e}", path.display()))?;
    Ok((ck, lc))
}

/// The first configurations sent and the ones a resumed run would send
/// differ (a changed solver binary or coordinator): name the side.
pub fn same_configuration(saved: &pb::RunConfig, now: &pb::RunConfig) -> Result<(), String> {
    let differs = |what: &str| Err(format!("the {what} configuration differs from the checkpoint's (another cosim or solver version?): resuming would not continue the same run"));
    if saved.fluid != now.fluid {
        return differs("fluid");
    }
    if saved.solid != now.solid {
        return differs("solid");
    }
    if saved.solid_configured != now.solid_configured {
        return differs("solid's answered");
    }
    Ok(())
}
