//! Reading a run log step by step, whole or cut off: the configuration, then
//! each coupled step with what passed in it, the packed exchange topics
//! decoded back to the bytes the solvers sent. Memory holds one step.
//! A log that ends without its summary (a killed run) is read up to its
//! last complete chunk, and the reader says where and why it stopped.

use super::packed::{self, History};
use crate::sinks::mcap::{Topic, PACKED};
use bytes::Bytes;
use cosim_proto as pb;
use prost::Message;
use std::io::BufReader;
use std::path::Path;

/// One coupled step as logged.
#[derive(Default, Clone)]
pub struct Step {
    pub header: pb::StepHeader,
    /// The exchanged messages as the solver that sent them encoded them.
    pub kin: Option<Bytes>,
    pub loads: Option<Bytes>,
    pub fluid_stats: Option<pb::StepStats>,
    pub solid_stats: Option<pb::StepStats>,
    /// The implicit scheme's takes: what the solid answered (the next
    /// take's kinematics are its relaxation).
    pub answer: Option<Bytes>,
}

impl Step {
    pub fn kinematics(&self) -> Option<pb::SolidKinematics> {
        self.kin.as_ref().and_then(|b| pb::SolidKinematics::decode(b.as_ref()).ok())
    }
    pub fn fluid_loads(&self) -> Option<pb::FluidLoads> {
        self.loads.as_ref().and_then(|b| pb::FluidLoads::decode(b.as_ref()).ok())
    }
}

/// How the log ended.
#[derive(Debug, Clone, PartialEq)]
pub enum End {
    /// Not yet at the end.
    Reading,
    /// Closed with its summary and footer.
    Complete,
    /// Cut off (the writer killed): the reader's error past the last
    /// complete chunk.
    Cut(String),
    /// Damaged: a record whose checksum or length is wrong (a flipped bit,
    /// a file overwritten in part), named with the reader's error. No tool
    /// reads past it, so a damaged chunk is never taken for a solver's
    /// divergence.
    Damaged(String),
}

pub struct LogSteps {
    pub path: String,
    msgs: mcap::io::MessageReader<BufReader<std::fs::File>>,
    pub config: Option<pb::RunConfig>,
    /// A resumed run's log: the checkpoint it started from.
    pub resumed_from: Option<pb::Checkpoint>,
    packed: bool,
    /// The file ends with the MCAP closing magic.
    finished: bool,
    history: [History; 3],
    /// The header of the next step, read ahead.
    header: Option<pb::StepHeader>,
    pub end: End,
    /// Messages per topic read so far.
    pub counts: std::collections::BTreeMap<String, u64>,
}

impl LogSteps {
    /// Opens a log and reads its configuration (the messages before the first step).
    pub fn open(log: &Path) -> Result<LogSteps, String> {
        let (f, len) = crate::files::open_regular(log, u64::MAX)?;
        // A log whose last bytes are the closing magic was finished: a record
        // that then ends early was damaged, not cut by a kill.
        let finished = ends_with_magic(&f, len);
        // Every chunk's CRC checked before any of its messages is taken, and
        // no record or chunk taken longer than the file could hold (a
        // flipped length bit would otherwise ask for terabytes).
        let limit = (len.saturating_mul(16)).max(256 << 20).min(usize::MAX as u64) as usize;
        let options = mcap::sans_io::LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(limit);
        let msgs = mcap::io::MessageReader::new_with_options(BufReader::with_capacity(1 << 20, f), options);
        let mut s = LogSteps {
            path: log.display().to_string(),
            msgs,
            config: None,
            resumed_from: None,
            packed: false,
            finished,
            history: Default::default(),
            header: None,
            end: End::Reading,
            counts: Default::default(),
        };
        while s.header.is_none() && s.end == End::Reading {
            let Some((topic, d)) = s.next_message() else { break };
            if topic == Topic::Config.name() {
                let c: pb::RunConfig = s.decode(&topic, &d)?;
                s.packed = c.exchange_encoding == PACKED;
                s.config = Some(c);
            } else if topic == Topic::ResumedFrom.name() {
                s.resumed_from = Some(s.decode(&topic, &d)?);
            } else if topic == Topic::Step.name() {
                s.header = Some(s.decode(&topic, &d)?);
            }
        }
        if let End::Damaged(e) = &s.end {
            return Err(format!("{}: damaged: {e}", s.path));
        }
        if s.config.is_none() {
            return Err(format!("{}: no /config message before the first step{}", s.path, s.end_note()));
        }
        Ok(s)
    }

    /// " (the log is cut off: ...)" when it is.
    pub fn end_note(&self) -> String {
        match &self.end {
            End::Cut(e) => format!(" (the log is cut off: {e})"),
            End::Damaged(e) => format!(" (the log is damaged: {e})"),
            _ => String::new(),
        }
    }

    pub fn config(&self) -> &pb::RunConfig {
        self.config.as_ref().expect("read at open")
    }

    /// The next message as (topic, data); None at the end, which `end` tells.
    fn next_message(&mut self) -> Option<(String, Vec<u8>)> {
        match self.msgs.next() {
            None => {
                if self.end == End::Reading {
                    self.end = End::Complete;
                }
                None
            }
            Some(Err(e)) => {
                // A killed writer leaves its last chunk short: the file ends
                // inside a record (or inside the chunk's records).
                let short = match &e {
                    mcap::McapError::UnexpectedEof | mcap::McapError::UnexpectedEoc => true,
                    mcap::McapError::Io(io) => io.kind() == std::io::ErrorKind::UnexpectedEof,
                    _ => false,
                };
                let cut = short && !self.finished;
                self.end = if cut { End::Cut(e.to_string()) } else { End::Damaged(damage(&e)) };
                None
            }
            Some(Ok(m)) => {
                *self.counts.entry(m.channel.topic.clone()).or_default() += 1;
                Some((m.channel.topic.clone(), m.data.into_owned()))
            }
        }
    }

    fn decode<M: Message + Default>(&self, topic: &str, d: &[u8]) -> Result<M, String> {
        M::decode(d).map_err(|e| format!("{}: {topic}: {e}", self.path))
    }

    fn exchanged(&mut self, topic: Topic, d: Vec<u8>) -> Result<Bytes, String> {
        if !self.packed {
            return Ok(Bytes::from(d));
        }
        let (k, layout) = match topic {
            Topic::FluidToSolid => (1, &packed::LOADS),
            Topic::SolidAnswer => (2, &packed::KINEMATICS),
            _ => (0, &packed::KINEMATICS),
        };
        let p = pb::PackedArrays::decode(d.as_slice()).map_err(|e| format!("{}: {}: {e}", self.path, topic.name()))?;
        packed::unpack(&p, layout, &mut self.history[k]).map(Bytes::from).map_err(|e| format!("{}: {}: {e}", self.path, topic.name()))
    }

    /// The next step with the data logged for it, or None after the last
    /// complete one (a step the cut left without its solid's answer is not
    /// returned); Err at a damaged record.
    pub fn next_step(&mut self) -> Result<Option<Step>, String> {
        let step = self.read_step();
        if let End::Damaged(e) = &self.end {
            let at = self.counts.values().sum::<u64>();
            return Err(format!("{}: damaged after its {at}th message: {e}", self.path));
        }
        step
    }

    fn read_step(&mut self) -> Result<Option<Step>, String> {
        let Some(header) = self.header.take() else { return Ok(None) };
        let mut s = Step { header, ..Default::default() };
        while let Some((topic, d)) = self.next_message() {
            match topic.as_str() {
                t if t == Topic::Step.name() => {
                    self.header = Some(self.decode(t, &d)?);
                    return Ok(Some(s));
                }
                t if t == Topic::SolidToFluid.name() => s.kin = Some(self.exchanged(Topic::SolidToFluid, d)?),
                t if t == Topic::FluidToSolid.name() => s.loads = Some(self.exchanged(Topic::FluidToSolid, d)?),
                t if t == Topic::SolidAnswer.name() => s.answer = Some(self.exchanged(Topic::SolidAnswer, d)?),
                t if t == Topic::FluidStats.name() => s.fluid_stats = Some(self.decode(t, &d)?),
                t if t == Topic::SolidStats.name() => s.solid_stats = Some(self.decode(t, &d)?),
                _ => {}
            }
        }
        // The last step: whole if the log is, else only if every solver's answer is in.
        let whole = self.end == End::Complete
            || [(self.config().fluid.is_some(), s.fluid_stats.is_some()), (self.config().solid.is_some(), s.solid_stats.is_some())].iter().all(|&(needed, got)| !needed || got);
        Ok(whole.then_some(s))
    }
}

/// Whether the file's last 8 bytes are MCAP's magic.
fn ends_with_magic(f: &std::fs::File, len: u64) -> bool {
    use std::os::unix::fs::FileExt;
    let mut tail = [0u8; 8];
    len >= 8 && f.read_exact_at(&mut tail, len - 8).is_ok() && tail == mcap::MAGIC
}

/// What a reader's error says of the damage, in words.
fn damage(e: &mcap::McapError) -> String {
    use mcap::McapError as E;
    match e {
        E::BadChunkCrc { .. } => format!("a chunk's contents do not match its CRC ({e})"),
        E::BadDataCrc { .. } | E::BadSummaryCrc { .. } => format!("a section does not match its CRC ({e})"),
        E::RecordTooLarge { .. } | E::ChunkTooLarge(_) | E::BadChunkLength { .. } => format!("a record states a length the file cannot hold ({e})"),
        E::UnexpectedEof => "a record runs past the end of a finished file (its length is wrong)".into(),
        _ => format!("a record does not parse ({e})"),
    }
}
