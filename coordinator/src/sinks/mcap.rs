//! The MCAP run log, written off the solver loop by a writer thread fed
//! through a bounded queue in batches of up to `BATCH` messages (each send
//! may wake the writer, and on a virtual machine a wake costs tens of us of the
//! exchange it happens in). Protobuf-encoded, with the FileDescriptorSet of
//! `cosim.proto` as every schema, so any MCAP reader decodes it. Chunks are
//! compressed (lz4 unless the case's `run.log_compression` says zstd or
//! none) and closed every `FLUSH_EVERY` messages, so a crash loses
//! at most those and the batch not yet sent; `finish` (also on drop, so on
//! a blow-up or an error) sends the batch and writes the index.

use crate::log::packed::{self, History};
use bytes::Bytes;
use prost::Message;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::mpsc::{sync_channel, SyncSender};
use std::thread::JoinHandle;

/// Channels of the log.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Topic {
    Config,
    Step,
    SolidToFluid,
    FluidToSolid,
    FluidStats,
    SolidStats,
}

impl Topic {
    pub const ALL: [Topic; 6] = [Topic::Config, Topic::Step, Topic::SolidToFluid, Topic::FluidToSolid, Topic::FluidStats, Topic::SolidStats];
    pub fn name(self) -> &'static str {
        match self {
            Topic::Config => "/config",
            Topic::Step => "/coupling/step",
            Topic::SolidToFluid => "/solid_to_fluid/kinematics",
            Topic::FluidToSolid => "/fluid_to_solid/loads",
            Topic::FluidStats => "/fluid/stats",
            Topic::SolidStats => "/solid/stats",
        }
    }
    /// The statistics topic of a solver.
    pub fn stats(role: crate::participant::Role) -> Topic {
        match role {
            crate::participant::Role::Fluid => Topic::FluidStats,
            crate::participant::Role::Solid => Topic::SolidStats,
        }
    }
    pub fn schema(self) -> &'static str {
        match self {
            Topic::Config => "cosim.v1.RunConfig",
            Topic::Step => "cosim.v1.StepHeader",
            Topic::SolidToFluid | Topic::FluidToSolid => "cosim.v1.PackedArrays",
            Topic::FluidStats | Topic::SolidStats => "cosim.v1.StepStats",
        }
    }
}

/// `RunConfig.exchange_encoding` of the logs this writes: the exchange
/// topics as `cosim.v1.PackedArrays` (`crate::log::packed`).
pub const PACKED: &str = "packed";

enum Cmd {
    Msg { topic: Topic, time_ns: u64, data: Bytes },
    Metadata(String, BTreeMap<String, String>),
    Attachment(String, String, Vec<u8>),
    Finish,
}

const FLUSH_EVERY: u64 = 256;
/// Messages (or bytes, `BATCH_BYTES`) queued before the batch goes to the writer.
const BATCH: usize = 64;
const BATCH_BYTES: usize = 1 << 20;

/// What the writer thread did, returned by `finish`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Written {
    pub messages: u64,
    /// The writer thread's CPU time (encoding, compression, writes), s; the
    /// log's cost to the machine, whose cores the solvers share with it.
    pub writer_cpu_seconds: Option<f64>,
}

pub struct RunLog {
    tx: Option<SyncSender<Vec<Cmd>>>,
    batch: Vec<Cmd>,
    batch_bytes: usize,
    thread: Option<JoinHandle<Result<Written, String>>>,
    pub bytes_queued: u64,
}

impl RunLog {
    pub fn create(path: &Path, compression: Option<mcap::Compression>) -> Result<RunLog, String> {
        let file = File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let (tx, rx) = sync_channel::<Vec<Cmd>>(16);
        let path_s = path.display().to_string();
        let thread = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || -> Result<Written, String> {
                let e = |x: mcap::McapError| format!("{path_s}: {x}");
                // Compression on this thread (mcap's zstd would otherwise start a
                // worker per physical core, which then takes every core from
                // the solvers' pools at each chunk), so its cost is this
                // thread's CPU time.
                let mut w = mcap::WriteOptions::new().compression(compression).compression_threads(0).chunk_size(Some(4 << 20)).profile("cosim").create(BufWriter::new(file)).map_err(e)?;
                let mut ids = BTreeMap::new();
                for t in Topic::ALL {
                    let sid = w.add_schema(t.schema(), "protobuf", cosim_proto::FILE_DESCRIPTOR_SET).map_err(e)?;
                    let cid = w.add_channel(sid, t.name(), "protobuf", &BTreeMap::new()).map_err(e)?;
                    ids.insert(t, cid);
                }
                let mut seq = 0u32;
                let mut count = 0u64;
                let (mut kin, mut loads) = (History::default(), History::default());
                let mut packed = Vec::new();
                'batches: for cmd in rx.iter().flatten() {
                    match cmd {
                        Cmd::Msg { topic, time_ns, data } => {
                            seq += 1;
                            let data = match topic {
                                Topic::SolidToFluid => pack_into(&mut packed, packed::pack(&data, packed::kinematics_double, &mut kin)),
                                Topic::FluidToSolid => pack_into(&mut packed, packed::pack(&data, packed::loads_double, &mut loads)),
                                _ => &data[..],
                            };
                            w.write_to_known_channel(&mcap::records::MessageHeader { channel_id: ids[&topic], sequence: seq, log_time: time_ns, publish_time: time_ns }, data).map_err(e)?;
                            count += 1;
                            if count.is_multiple_of(FLUSH_EVERY) {
                                w.flush().map_err(e)?;
                            }
                        }
                        Cmd::Metadata(name, metadata) => w.write_metadata(&mcap::records::Metadata { name, metadata }).map_err(e)?,
                        Cmd::Attachment(name, media_type, data) => w.attach(&mcap::Attachment { log_time: 0, create_time: 0, name, media_type, data: std::borrow::Cow::Owned(data) }).map_err(e)?,
                        Cmd::Finish => break 'batches,
                    }
                }
                w.finish().map_err(e)?;
                Ok(Written { messages: count, writer_cpu_seconds: crate::hostcpu::thread_cpu_seconds() })
            })
            .map_err(|e| e.to_string())?;
        Ok(RunLog { tx: Some(tx), batch: Vec::with_capacity(BATCH), batch_bytes: 0, thread: Some(thread), bytes_queued: 0 })
    }

    /// Queues a message; `t` is simulated time (log_time in ns).
    pub fn write<M: Message>(&mut self, topic: Topic, t: f64, msg: &M) {
        self.write_encoded(topic, t, Bytes::from(msg.encode_to_vec()));
    }

    /// Queues a message already encoded (as a solver sent it).
    pub fn write_encoded(&mut self, topic: Topic, t: f64, data: Bytes) {
        self.bytes_queued += data.len() as u64;
        self.batch_bytes += data.len();
        self.queue(Cmd::Msg { topic, time_ns: (t * 1e9).round().max(0.0) as u64, data });
    }

    pub fn metadata(&mut self, name: &str, kv: BTreeMap<String, String>) {
        self.queue(Cmd::Metadata(name.into(), kv));
    }

    pub fn attach(&mut self, name: &str, media_type: &str, data: Vec<u8>) {
        self.queue(Cmd::Attachment(name.into(), media_type.into(), data));
    }

    fn queue(&mut self, cmd: Cmd) {
        self.batch.push(cmd);
        if self.batch.len() >= BATCH || self.batch_bytes >= BATCH_BYTES {
            self.send_batch();
        }
    }

    fn send_batch(&mut self) {
        let batch = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH));
        self.batch_bytes = 0;
        if let Some(tx) = &self.tx {
            // A writer that stopped on an error reports it at `finish`.
            let _ = tx.send(batch);
        }
    }

    /// Writes the summary and index and closes the file; returns what was written.
    pub fn finish(&mut self) -> Result<Written, String> {
        if self.tx.is_some() {
            self.batch.push(Cmd::Finish);
            self.send_batch();
            self.tx = None;
        }
        match self.thread.take() {
            Some(t) => t.join().map_err(|_| "MCAP writer panicked".to_string())?,
            None => Ok(Written::default()),
        }
    }
}

fn pack_into(buf: &mut Vec<u8>, p: cosim_proto::PackedArrays) -> &[u8] {
    buf.clear();
    p.encode(buf).expect("a Vec grows");
    buf
}

impl Drop for RunLog {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
