//! The run log (MCAP): every exchange decodable with the schema it carries,
//! finished on every path, and re-driven by `cosim replay` bit for bit.

use cosim::replay::{Replayed, Which};
use cosim_tests::*;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// `cosim replay LOG --solver WHICH` through the library.
fn replay(log: &std::path::Path, which: Which) -> Result<Replayed, String> {
    cosim::runtime().block_on(cosim::replay::replay(log, which, &Default::default()))
}

#[test]
fn coupled_run_logs_every_exchange_decodable_with_the_stored_schema() {
    let out = tmp("coupled");
    let o = small_coupled(&out, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let log = std::fs::read(out.join("hydrostatic_elastic_plate.mcap")).unwrap();
    let summary = mcap::Summary::read(&log).unwrap().expect("finished file has a summary");
    let topics: BTreeMap<u16, String> = summary.channels.iter().map(|(id, c)| (*id, c.topic.clone())).collect();
    for t in ["/config", "/coupling/step", "/solid_to_fluid/kinematics", "/fluid_to_solid/loads", "/fluid/stats", "/solid/stats", "/interface/points"] {
        assert!(topics.values().any(|v| v == t), "channel {t} missing: {topics:?}");
    }
    let mut count: BTreeMap<String, usize> = BTreeMap::new();
    let (mut decoded, mut history) = (0, cosim::log::packed::History::default());
    for m in mcap::MessageStream::new(&log).unwrap() {
        let m = m.unwrap();
        *count.entry(m.channel.topic.clone()).or_default() += 1;
        // Decode with the schema in the file, not with our generated types.
        let schema = m.channel.schema.as_ref().expect("schema");
        assert_eq!(schema.encoding, "protobuf");
        let pool = prost_reflect::DescriptorPool::decode(schema.data.as_ref()).unwrap();
        let desc = pool.get_message_by_name(&schema.name).unwrap();
        let msg = prost_reflect::DynamicMessage::decode(desc, m.data.as_ref()).unwrap();
        if m.channel.topic == "/solid_to_fluid/kinematics" {
            // Packed: unpacked, then decoded with the schema in the file.
            assert_eq!(schema.name, "cosim.v1.PackedArrays");
            assert!(!msg.get_field_by_name("fields").unwrap().as_list().unwrap().is_empty());
            let bytes = cosim::log::packed::unpack(&prost::Message::decode(m.data.as_ref()).unwrap(), &cosim::log::packed::KINEMATICS, &mut history).unwrap();
            let kin = prost_reflect::DynamicMessage::decode(pool.get_message_by_name("cosim.v1.SolidKinematics").unwrap(), bytes.as_slice()).unwrap();
            assert!(!kin.get_field_by_name("x").unwrap().as_list().unwrap().is_empty());
            decoded += 1;
        }
    }
    let steps = count["/coupling/step"];
    assert!(steps >= 2, "{count:?}");
    for t in ["/solid_to_fluid/kinematics", "/fluid_to_solid/loads", "/fluid/stats", "/solid/stats"] {
        assert_eq!(count[t], steps, "one {t} per step: {count:?}");
    }
    // The view topic at every probe time (0, 5 and 10 ms).
    assert_eq!(count["/interface/points"], 3, "{count:?}");
    assert_eq!(count["/config"], 1);
    assert_eq!(decoded, steps);
    // The case file is stored in the log.
    let meta = summary.metadata_indexes.iter().any(|m| m.name == "case");
    assert!(meta, "case metadata missing");
}

#[test]
fn killed_server_is_named_and_the_log_stays_readable() {
    let out = tmp("kill");
    // Once the solid server runs and the log has data, kill the server.
    let child = spawn_long_plate(&out, 20);
    let log = out.join("hydrostatic_elastic_plate.mcap");
    // Only this run's solid server (other tests run servers in parallel).
    let st = std::process::Command::new("pkill").args(["-9", "-P", &child.id().to_string(), "-f", "solid-server"]).status().unwrap();
    assert!(st.success());
    let killed = Instant::now();
    let o = child.wait_with_output().unwrap();
    assert!(killed.elapsed() < Duration::from_secs(10), "cosim took {:?} to notice", killed.elapsed());
    assert!(!o.status.success());
    let sum = summary(&out);
    assert_eq!(sum.exit, cosim::Exit::Error);
    let error = sum.error.unwrap_or_default();
    assert!(error.starts_with("solid-server"), "the error should name the server: {error}");
    // The file was finished on the error path: it has its summary.
    let bytes = std::fs::read(&log).unwrap();
    let n = mcap::MessageStream::new(&bytes).unwrap().filter(|m| m.is_ok()).count();
    assert!(n > 10, "{n} messages readable");
    assert!(mcap::Summary::read(&bytes).unwrap().is_some());
}

/// Each of the log's chunk compressions (`run.log_compression`, lz4 by
/// default) is written as asked, and the file is finished with its index.
#[test]
fn the_log_is_compressed_as_asked() {
    for (setting, chunk_compression) in [(None, "lz4"), (Some("zstd"), "zstd"), (Some("none"), "")] {
        let out = tmp(&format!("log-{chunk_compression}"));
        let set = setting.map(|c| format!("run.log_compression={c}"));
        let o = small_coupled(&out, set.as_deref().as_slice());
        assert!(o.status.success(), "{}", text(&o));
        let bytes = std::fs::read(out.join("hydrostatic_elastic_plate.mcap")).unwrap();
        let index = mcap::Summary::read(&bytes).unwrap().expect("finished file has a summary");
        let compressions: Vec<&String> = index.chunk_indexes.iter().map(|c| &c.compression).collect();
        assert!(!compressions.is_empty() && compressions.iter().all(|c| *c == chunk_compression), "{setting:?}: {compressions:?}");
    }
}

/// Each solver re-driven alone from the log answers every step as it did in
/// the run, to the bit. The run's Advance calls go over the lockstep
/// streams, the replay's are unary: this also checks that the two give the
/// same steps.
#[test]
fn replay_reproduces_each_solver_bit_for_bit() {
    let out = tmp("replay");
    let o = small_coupled(&out, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let (log, steps) = (out.join("hydrostatic_elastic_plate.mcap"), summary(&out).steps.coupled);
    for which in [Which::Solid, Which::Fluid] {
        let r = replay(&log, which).unwrap_or_else(|e| panic!("{which:?}: {e}"));
        // The solid's last answer is checked by its statistics alone (no step after it).
        assert_eq!(r.steps, steps, "{which:?}");
    }
}

/// A run that blows up stops with its log closed, and the replay of that log
/// drives the solver that blew up to the same blow-up, bit for bit: the plate
/// with Eq. 8's solid acceleration in the fluid's wall condition, the
/// added-mass instability the shipped case turns off.
#[test]
fn replay_of_a_blown_up_run_reaches_the_same_blow_up() {
    let out = tmp("replay-blow-up");
    let o = small_coupled(&out, &["coupling.interface_force.solid_acceleration=whole", "run.end_time=0.5"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let sum = summary(&out);
    assert_eq!(sum.exit, cosim::Exit::BlowUp);
    let stopped = sum.blow_up.expect("the blow-up in the summary");
    let log = out.join("hydrostatic_elastic_plate.mcap");
    let which = if stopped.solver == "fluid-server" { Which::Fluid } else { Which::Solid };
    let r = replay(&log, which).unwrap_or_else(|e| panic!("{e}"));
    println!("run: {stopped}\nreplay: {:?}", r.blow_up);
    assert_eq!(r.blow_up.as_ref(), Some(&stopped));
    // The other solver replays to the end of the log, bit for bit, and reports no blow-up.
    let other = if which == Which::Fluid { Which::Solid } else { Which::Fluid };
    assert_eq!(replay(&log, other).unwrap_or_else(|e| panic!("{e}")).blow_up, None);
}
