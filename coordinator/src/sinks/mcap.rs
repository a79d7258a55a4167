//! The MCAP run log, written off the solver loop by a writer thread fed
//! through a bounded queue in batches of up to `BATCH` messages (each send
//! may wake the writer, and on a virtual machine a wake costs tens of us of the
//! exchange it happens in). Protobuf-encoded, each schema a FileDescriptorSet
//! (of `cosim.proto`, or of the vendored `foxglove.PointCloud` for the view
//! topic), so any MCAP reader decodes it; the exchange topics are packed
//! (`crate::log::packed`), which the writer does on its own thread. Chunks
//! are compressed (lz4 unless the case's `run.log_compression` says zstd or
//! none) and closed every `FLUSH_EVERY` messages or `FLUSH_INTERVAL`, so a
//! crash loses only those; `finish` (also on drop, so on a blow-up or an
//! error) sends the batch and writes the summary and index.

use crate::log::packed::{self, History};
use bytes::Bytes;
use prost::Message;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;
use std::sync::mpsc::{sync_channel, RecvTimeoutError, SyncSender};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Channels of the log.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Topic {
    Config,
    Step,
    SolidToFluid,
    FluidToSolid,
    FluidStats,
    SolidStats,
    /// The coupling particles with their loads as a `foxglove.PointCloud`,
    /// for the Foxglove viewer, at the probe interval.
    InterfacePoints,
    /// A resumed run's log: the checkpoint it went on from, before its
    /// first step (so that `cosim replay` can restore a solver there).
    ResumedFrom,
    /// The implicit scheme: the solid's own answer to a take, which the
    /// coordinator relaxes into the next take's kinematics.
    SolidAnswer,
}

impl Topic {
    pub const ALL: [Topic; 9] =
        [Topic::Config, Topic::Step, Topic::SolidToFluid, Topic::FluidToSolid, Topic::FluidStats, Topic::SolidStats, Topic::InterfacePoints, Topic::ResumedFrom, Topic::SolidAnswer];
    pub fn name(self) -> &'static str {
        match self {
            Topic::Config => "/config",
            Topic::ResumedFrom => "/coupling/resumed_from",
            Topic::Step => "/coupling/step",
            Topic::SolidToFluid => "/solid_to_fluid/kinematics",
            Topic::FluidToSolid => "/fluid_to_solid/loads",
            Topic::FluidStats => "/fluid/stats",
            Topic::SolidStats => "/solid/stats",
            Topic::InterfacePoints => "/interface/points",
            Topic::SolidAnswer => "/solid/kinematics",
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
            Topic::ResumedFrom => "cosim.v1.Checkpoint",
            Topic::Step => "cosim.v1.StepHeader",
            Topic::SolidToFluid | Topic::FluidToSolid | Topic::SolidAnswer => "cosim.v1.PackedArrays",
            Topic::FluidStats | Topic::SolidStats => "cosim.v1.StepStats",
            Topic::InterfacePoints => "foxglove.PointCloud",
        }
    }
    fn descriptor_set(self) -> &'static [u8] {
        match self {
            Topic::InterfacePoints => cosim_proto::FOXGLOVE_POINTCLOUD_DESCRIPTOR_SET,
            _ => cosim_proto::FILE_DESCRIPTOR_SET,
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

/// The open chunk is closed (written whole, readable after a crash) every
/// `FLUSH_EVERY` messages or `FLUSH_INTERVAL`, and a batch goes to the writer
/// after `FLUSH_INTERVAL` at most: a killed run loses at most the messages
/// of the last two intervals, or `FLUSH_EVERY + BATCH` messages.
const FLUSH_EVERY: u64 = 256;
pub const FLUSH_INTERVAL: Duration = Duration::from_secs(1);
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
    batch_started: Instant,
    thread: Option<JoinHandle<Result<Written, String>>>,
    pub bytes_queued: u64,
}

impl RunLog {
    /// A log at `path`; the interface's point cloud every `view_interval`
    /// of simulated time (at the step that reaches it).
    pub fn create(path: &Path, compression: Option<mcap::Compression>, view_interval: f64) -> Result<RunLog, String> {
        let file = crate::files::create(path)?;
        let (tx, rx) = sync_channel::<Vec<Cmd>>(16);
        let path_s = path.display().to_string();
        let thread = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || -> Result<Written, String> {
                // mcap's I/O error hides its cause (a full disk is "I/O error
                // from writing"): name the system's.
                let e = |x: mcap::McapError| match x {
                    mcap::McapError::Io(io) => format!("{path_s}: writing the log: {io}"),
                    x => format!("{path_s}: {x}"),
                };
                // Compression on this thread (mcap's zstd would otherwise start a
                // worker per physical core, which then takes every core from
                // the solvers' pools at each chunk), so its cost is this
                // thread's CPU time.
                let mut w = mcap::WriteOptions::new().compression(compression).compression_threads(0).chunk_size(Some(4 << 20)).profile("cosim").create(BufWriter::new(file)).map_err(e)?;
                let mut ids = BTreeMap::new();
                for t in Topic::ALL {
                    let sid = w.add_schema(t.schema(), "protobuf", t.descriptor_set()).map_err(e)?;
                    let cid = w.add_channel(sid, t.name(), "protobuf", &BTreeMap::new()).map_err(e)?;
                    ids.insert(t, cid);
                }
                let mut seq = 0u32;
                let mut count = 0u64;
                let (mut kin, mut loads, mut answer) = (History::default(), History::default(), History::default());
                let mut packed = Vec::new();
                let mut view = View { every: view_interval, next: 0.0, kinematics: Bytes::new() };
                let (mut unflushed, mut flushed_at) = (0u64, Instant::now());
                'batches: loop {
                    // A quiet second (a long step, a stalled solver) closes the open chunk too.
                    let batch = match rx.recv_timeout(FLUSH_INTERVAL) {
                        Ok(b) => b,
                        Err(RecvTimeoutError::Timeout) => Vec::new(),
                        Err(RecvTimeoutError::Disconnected) => break 'batches,
                    };
                    if unflushed > 0 && (unflushed >= FLUSH_EVERY || flushed_at.elapsed() >= FLUSH_INTERVAL) {
                        w.flush().map_err(e)?;
                        (unflushed, flushed_at) = (0, Instant::now());
                    }
                    for cmd in batch {
                        match cmd {
                            Cmd::Msg { topic, time_ns, data } => {
                                seq += 1;
                                let cloud = match topic {
                                    Topic::SolidToFluid => {
                                        view.kinematics = data.clone();
                                        None
                                    }
                                    Topic::FluidToSolid => view.due(time_ns, &data),
                                    _ => None,
                                };
                                let data = match topic {
                                    Topic::SolidToFluid => pack_into(&mut packed, packed::pack(&data, time_ns, &packed::KINEMATICS, &mut kin)),
                                    Topic::FluidToSolid => pack_into(&mut packed, packed::pack(&data, time_ns, &packed::LOADS, &mut loads)),
                                    Topic::SolidAnswer => pack_into(&mut packed, packed::pack(&data, time_ns, &packed::KINEMATICS, &mut answer)),
                                    _ => &data[..],
                                };
                                w.write_to_known_channel(&mcap::records::MessageHeader { channel_id: ids[&topic], sequence: seq, log_time: time_ns, publish_time: time_ns }, data).map_err(e)?;
                                (count, unflushed) = (count + 1, unflushed + 1);
                                if let Some((t_ns, cloud)) = cloud {
                                    seq += 1;
                                    let h = mcap::records::MessageHeader { channel_id: ids[&Topic::InterfacePoints], sequence: seq, log_time: t_ns, publish_time: t_ns };
                                    w.write_to_known_channel(&h, &cloud).map_err(e)?;
                                    (count, unflushed) = (count + 1, unflushed + 1);
                                }
                                if unflushed >= FLUSH_EVERY {
                                    w.flush().map_err(e)?;
                                    (unflushed, flushed_at) = (0, Instant::now());
                                }
                            }
                            Cmd::Metadata(name, metadata) => w.write_metadata(&mcap::records::Metadata { name, metadata }).map_err(e)?,
                            Cmd::Attachment(name, media_type, data) => w.attach(&mcap::Attachment { log_time: 0, create_time: 0, name, media_type, data: std::borrow::Cow::Owned(data) }).map_err(e)?,
                            Cmd::Finish => break 'batches,
                        }
                    }
                }
                w.finish().map_err(e)?;
                Ok(Written { messages: count, writer_cpu_seconds: crate::hostcpu::thread_cpu_seconds() })
            })
            .map_err(|e| e.to_string())?;
        Ok(RunLog { tx: Some(tx), batch: Vec::with_capacity(BATCH), batch_bytes: 0, batch_started: Instant::now(), thread: Some(thread), bytes_queued: 0 })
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
        if self.batch.is_empty() {
            self.batch_started = Instant::now();
        }
        self.batch.push(cmd);
        if self.batch.len() >= BATCH || self.batch_bytes >= BATCH_BYTES || self.batch_started.elapsed() >= FLUSH_INTERVAL {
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

/// When the interface's point cloud is next due, and the kinematics of the
/// step its loads come from.
struct View {
    every: f64,
    next: f64,
    kinematics: Bytes,
}

impl View {
    /// The point cloud of the step whose loads these are (logged at the
    /// step's end, `t_ns`), if one is due.
    fn due(&mut self, t_ns: u64, loads: &[u8]) -> Option<(u64, Vec<u8>)> {
        let t = t_ns as f64 * 1e-9;
        if !(self.every > 0.0) || t < self.next - 1e-12 {
            return None;
        }
        self.next = (t / self.every + 1e-9).floor() * self.every + self.every;
        let k = cosim_proto::SolidKinematics::decode(self.kinematics.as_ref()).ok()?;
        let l = cosim_proto::FluidLoads::decode(loads).ok()?;
        Some((t_ns, point_cloud(t_ns, &k, &l).encode_to_vec()))
    }
}

/// The coupling particles at the start of a step, with the loads the fluid
/// answered for them, as a `foxglove.PointCloud` (float64 fields): x, y, z
/// (0 in 2-D), the velocity, the pressure and the force, with vz and
/// force_z after them in 3-D.
pub fn point_cloud(t_ns: u64, k: &cosim_proto::SolidKinematics, l: &cosim_proto::FluidLoads) -> cosim_proto::foxglove::PointCloud {
    use cosim_proto::foxglove::{packed_element_field::NumericType, PackedElementField, PointCloud, Pose, Quaternion, Vector3};
    let three_d = !k.z.is_empty();
    let names: &[&str] = if three_d { &["x", "y", "z", "vx", "vy", "pressure", "force_x", "force_y", "vz", "force_z"] } else { &["x", "y", "z", "vx", "vy", "pressure", "force_x", "force_y"] };
    let stride = 8 * names.len();
    let n = k.x.len();
    let mut data = Vec::with_capacity(n * stride);
    let g = |a: &[f64], i: usize| a.get(i).copied().unwrap_or(f64::NAN);
    for i in 0..n {
        let z = if three_d { g(&k.z, i) } else { 0.0 };
        for v in [k.x[i], g(&k.y, i), z, g(&k.vx, i), g(&k.vy, i), g(&l.pressure, i), g(&l.force_x, i), g(&l.force_y, i)] {
            data.extend_from_slice(&v.to_le_bytes());
        }
        if three_d {
            for v in [g(&k.vz, i), g(&l.force_z, i)] {
                data.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    PointCloud {
        timestamp: Some(prost_types::Timestamp { seconds: (t_ns / 1_000_000_000) as i64, nanos: (t_ns % 1_000_000_000) as i32 }),
        frame_id: "world".into(),
        pose: Some(Pose { position: Some(Vector3::default()), orientation: Some(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }) }),
        point_stride: stride as u32,
        fields: names.iter().enumerate().map(|(j, name)| PackedElementField { name: name.to_string(), offset: (8 * j) as u32, r#type: NumericType::Float64 as i32 }).collect(),
        data,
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

#[cfg(test)]
mod tests {
    use super::point_cloud;
    use cosim_proto::{FluidLoads, SolidKinematics};

    /// The interface view: x, y, z first, each field 8 bytes at its offset;
    /// z = 0 in 2-D, and in 3-D the z of the kinematics with vz and force_z.
    #[test]
    fn the_interface_cloud_carries_z_in_3d() {
        let field = |c: &cosim_proto::foxglove::PointCloud, i: usize, name: &str| {
            let j = c.fields.iter().position(|f| f.name == name).unwrap_or_else(|| panic!("no field {name}"));
            let at = i * c.point_stride as usize + c.fields[j].offset as usize;
            f64::from_le_bytes(c.data[at..at + 8].try_into().unwrap())
        };
        let (x, y) = (vec![0.1, 0.2], vec![0.3, 0.4]);
        let l = FluidLoads { pressure: vec![5.0, 6.0], force_x: vec![1.0, 2.0], force_y: vec![3.0, 4.0], force_z: vec![7.0, 8.0] };
        let flat = point_cloud(0, &SolidKinematics { x: x.clone(), y: y.clone(), ..Default::default() }, &FluidLoads { force_z: vec![], ..l.clone() });
        assert_eq!(flat.fields.len(), 8);
        assert_eq!((field(&flat, 1, "y"), field(&flat, 1, "z"), field(&flat, 1, "pressure")), (0.4, 0.0, 6.0));
        let k = SolidKinematics { x, y, z: vec![0.5, 0.6], vz: vec![-1.0, -2.0], ..Default::default() };
        let c = point_cloud(0, &k, &l);
        assert_eq!(c.point_stride as usize, 8 * c.fields.len());
        assert_eq!(c.data.len(), 2 * c.point_stride as usize);
        assert_eq!((field(&c, 1, "z"), field(&c, 1, "vz"), field(&c, 1, "force_z"), field(&c, 0, "force_x")), (0.6, -2.0, 8.0, 1.0));
    }
}
