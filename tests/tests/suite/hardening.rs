//! Careless or hostile input that once aborted, pinned or silently
//! corrupted a run, each reproduced as it was found: a wall shape past the
//! particle limit, a damaged checkpoint, a damaged log, a cancelled stream
//! with a huge step, an output name that is a symbolic link or a FIFO.

use cosim_proto::fluid_solver_client::FluidSolverClient;
use cosim_proto::*;
use cosim_tests::*;
use std::path::Path;
use std::time::{Duration, Instant};

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Option<Rect> {
    Some(Rect { x0, y0, x1, y1, ..Default::default() })
}

fn circle(cx: f64, cy: f64, r: f64) -> Shape {
    Shape { kind: Some(shape::Kind::Circle(Circle { cx, cy, r })), ..Default::default() }
}

/// A circle wall of 1.6e8 lattice sites: `cosim check` refuses it with the
/// count in well under a second (it once passed, and the run drove the
/// fluid past 3 GB); the fluid's Configure refuses a huge circle, and one
/// far outside the domain, before allocating anything (they once aborted
/// the server on a 256 TB allocation).
#[test]
fn a_wall_shape_is_counted_before_anything_is_laid() {
    let dir = tmp("hardening-circle");
    let case = dir.join("circle.toml");
    std::fs::write(
        &case,
        "domain = [0.0, 0.0, 4.0, 4.0]\n[run]\nend_time = 0.1\noutput_interval = 0.1\n[fluid]\ndp = 0.00031\ndepth = 0.1\nblocks = [[0.1, 0.1, 0.2, 0.2]]\nwalls = [{ circle = [2.0, 2.0, 1.95] }]\n",
    )
    .unwrap();
    let t0 = Instant::now();
    let o = cosim().arg("check").arg(&case).output().unwrap();
    let took = t0.elapsed();
    println!("cosim check: {took:?}: {}", text(&o));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("fluid.dp") && text(&o).contains("1.584e8 particles"), "{}", text(&o));
    assert!(took < Duration::from_millis(500), "{took:?}");

    let base = FluidConfig { fluid_blocks: vec![Rect { x0: 0.0, y0: 0.0, x1: 0.1, y1: 0.1, ..Default::default() }], domain: rect(-0.1, -0.1, 0.3, 0.3), ..paper_fluid(0.01, 0.1) };
    for (what, c) in [("a circle of radius 1e4", circle(0.1, 0.1, 1e4)), ("a small circle at x = 1e15", circle(1e15, 0.1, 0.05))] {
        let cfg = FluidConfig { wall_shapes: vec![c], ..base.clone() };
        let e = wcsph::FluidSolver::new(cfg).err().unwrap_or_else(|| panic!("{what} configured"));
        println!("{what}: {e}");
        assert!(e.to_string().contains("wall_shapes[0]"), "{what}: {e}");
    }
}

fn plate(out: &Path, end: f64) -> std::process::Command {
    let mut c = cosim();
    c.arg("run").arg(case("hydrostatic_elastic_plate.toml")).arg("--out").arg(out).arg("--quiet");
    c.args(COARSE_PLATE.iter().flat_map(|s| ["--set", *s]));
    c.args(["--set", &format!("run.end_time={end}"), "--set", "run.checkpoint_interval=0.01", "--set", "run.output_interval=0.01", "--set", "run.vtk=false"]);
    c
}

/// Single bytes of a checkpoint XORed with 0x10 all through the file (the
/// solvers' states among them): every one is refused at resume, exit 2,
/// naming the damage. (5 of 30 such flips once resumed "completed" with
/// other numbers.)
#[test]
fn every_flipped_byte_of_a_checkpoint_is_refused_at_resume() {
    let out = tmp("hardening-checkpoint");
    let o = plate(&out, 0.03).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let path = out.join("hydrostatic_elastic_plate.checkpoint");
    let good = std::fs::read(&path).unwrap();
    let n = good.len();
    let mut refused = 0;
    let positions: Vec<usize> = (0..40).map(|k| k * (n - 1) / 39).collect();
    for &at in &positions {
        let mut bad = good.clone();
        bad[at] ^= 0x10;
        std::fs::write(&path, &bad).unwrap();
        let o = cosim().arg("run").arg("--resume").arg(&out).arg("--quiet").output().unwrap();
        assert_eq!(o.status.code(), Some(2), "byte {at} of {n} flipped: {}", text(&o));
        assert!(text(&o).contains("damaged") || text(&o).contains("not a checkpoint"), "byte {at}: {}", text(&o));
        refused += 1;
    }
    println!("{refused} of {} flipped checkpoints refused", positions.len());
    // The intact one still resumes.
    std::fs::write(&path, &good).unwrap();
    let o = cosim().arg("run").arg("--resume").arg(&out).arg("--quiet").output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
}

/// The offset and length of the first Chunk record (opcode 0x06) of an
/// MCAP file, and where its compressed records start.
fn first_chunk(bytes: &[u8]) -> (usize, usize, usize) {
    let mut at = 8;
    loop {
        let (op, len) = (bytes[at], u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize);
        if op == 0x06 {
            // start and end times, uncompressed size, CRC, then the compression's name.
            let name = u32::from_le_bytes(bytes[at + 9 + 28..at + 9 + 32].try_into().unwrap()) as usize;
            return (at, len, at + 9 + 32 + name + 8);
        }
        at += 9 + len;
    }
}

/// One bit of a log flipped: in a message record's length inside an
/// uncompressed chunk (2^48 bytes more: every log tool once aborted on the
/// allocation), in a chunk's stated uncompressed size, and in a chunk's
/// compressed data (which `log info` once called complete and `replay`
/// blamed on the solver): every log tool exits non-zero, naming the
/// damage; none aborts.
#[test]
fn a_flipped_bit_in_a_log_is_named_as_damage_by_every_log_tool() {
    let out = tmp("hardening-log");
    let o = small_coupled(&out, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let plain = tmp("hardening-log-plain");
    let o = small_coupled(&plain, &["run.log_compression=none"]);
    assert!(o.status.success(), "{}", text(&o));
    let log = out.join("hydrostatic_elastic_plate.mcap");
    let good = std::fs::read(&log).unwrap();
    let (chunk, len, data) = first_chunk(&good);
    let plain_log = std::fs::read(plain.join("hydrostatic_elastic_plate.mcap")).unwrap();
    let (_, _, records) = first_chunk(&plain_log);
    let cases = [
        // Bit 0 of the 7th byte of the first record's length: 2^48 bytes more.
        ("a record's length in an uncompressed chunk", &plain_log, (records + 1 + 6, 0)),
        // Bit 6 of the size's 6th byte: 2^46 bytes more.
        ("the chunk's uncompressed size", &good, (chunk + 9 + 16 + 5, 6)),
        ("the chunk's data", &good, (data + (chunk + 9 + len - data) / 2, 7)),
    ];
    for (what, good, (at, bit)) in cases {
        let mut bad = good.clone();
        bad[at] ^= 1 << bit;
        let (damaged, diff) = (out.join("damaged.mcap"), out.join("diff"));
        std::fs::write(&damaged, &bad).unwrap();
        let tools: [Vec<&std::ffi::OsStr>; 5] = [
            vec!["log".as_ref(), "info".as_ref(), damaged.as_os_str()],
            vec!["log".as_ref(), "steps".as_ref(), damaged.as_os_str()],
            vec!["log".as_ref(), "diff".as_ref(), log.as_os_str(), damaged.as_os_str(), "--out".as_ref(), diff.as_os_str()],
            vec!["replay".as_ref(), damaged.as_os_str(), "--solver".as_ref(), "fluid".as_ref()],
            vec!["replay".as_ref(), damaged.as_os_str(), "--solver".as_ref(), "solid".as_ref()],
        ];
        for args in tools {
            let o = cosim().args(&args).output().unwrap();
            let shown = format!("{what}, byte {at} bit {bit}: cosim {args:?}");
            assert!(o.status.code().is_some_and(|c| c != 0), "{shown}: {:?} {}", o.status, text(&o));
            assert!(text(&o).contains("damaged"), "{shown}: {}", text(&o));
            assert!(!text(&o).contains("differ from the log"), "{shown}: blamed on the solver: {}", text(&o));
        }
    }
}

/// AdvanceStream with dt = 1e300 and no deadline, cancelled after 0.5 s:
/// the server answers health within 1 s of the cancel and takes a new
/// Configure and step (it once burned a core for good, deaf to every call).
#[tokio::test]
async fn a_cancelled_stream_stops_its_step() {
    let (mut child, addr) = start_server("fluid-server", &[], None);
    let addr = format!("http://{addr}");
    let mut c = FluidSolverClient::connect(addr.clone()).await.unwrap();
    // Water at rest in a tank: it never blows up, so the step would go on for ever.
    let walls = vec![
        Rect { x0: -0.04, y0: -0.04, x1: 0.14, y1: 0.0, ..Default::default() },
        Rect { x0: -0.04, y0: 0.0, x1: 0.0, y1: 0.2, ..Default::default() },
        Rect { x0: 0.1, y0: 0.0, x1: 0.14, y1: 0.2, ..Default::default() },
    ];
    let cfg = FluidConfig { fluid_blocks: vec![Rect { x0: 0.0, y0: 0.0, x1: 0.1, y1: 0.1, ..Default::default() }], wall_blocks: walls, domain: rect(-0.1, -0.1, 0.3, 0.3), ..paper_fluid(0.01, 0.1) };
    c.configure(cfg.clone()).await.unwrap();
    let (tx, rx) = tokio::sync::mpsc::channel(1);
    tx.send(FluidAdvanceRequest { t: 0.0, dt: 1e300, ..Default::default() }).await.unwrap();
    let call = tokio::spawn({
        let mut c = c.clone();
        async move {
            let mut answers = c.advance_stream(tokio_stream::wrappers::ReceiverStream::new(rx)).await?.into_inner();
            answers.message().await
        }
    });
    tokio::time::sleep(Duration::from_millis(500)).await;
    call.abort();
    drop(tx);
    let cancelled = Instant::now();
    let ch = tonic::transport::Endpoint::from_shared(addr).unwrap().connect().await.unwrap();
    let mut h = tonic_health::pb::health_client::HealthClient::new(ch);
    let mut req = tonic::Request::new(tonic_health::pb::HealthCheckRequest { service: "cosim.v1.FluidSolver".into() });
    req.set_timeout(Duration::from_secs(1));
    let st = h.check(req).await.expect("health within 1 s of the cancel").into_inner().status;
    let answered = cancelled.elapsed();
    println!("health answered {answered:?} after the cancel");
    assert!(st == 1 && answered < Duration::from_secs(1), "{answered:?}");
    // The abandoned step let go of the solver: a new run configures and steps.
    let mut req = tonic::Request::new(cfg);
    req.set_timeout(Duration::from_secs(2));
    c.configure(req).await.expect("Configure after the cancel");
    c.advance(FluidAdvanceRequest { t: 0.0, dt: 1e-4, ..Default::default() }).await.expect("a step after the cancel");
    c.shutdown(ShutdownRequest {}).await.unwrap();
    assert!(child.wait().unwrap().success());
}

/// An output name that is a symbolic link to another file, or a FIFO: the
/// run refuses it by name (exit 1) and leaves the link's target as it was
/// (it once overwrote it) and does not block on the FIFO.
#[test]
fn outputs_are_never_written_through_a_link_or_into_a_fifo() {
    let out = tmp("hardening-link");
    let target = out.join("precious.txt");
    std::fs::write(&target, "keep me").unwrap();
    std::os::unix::fs::symlink(&target, out.join("hydrostatic_elastic_plate_probes.csv")).unwrap();
    let o = small_coupled(&out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("hydrostatic_elastic_plate_probes.csv") && text(&o).contains("symbolic link"), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me");

    let out = tmp("hardening-fifo");
    let fifo = out.join("summary.json");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let t0 = Instant::now();
    let o = small_coupled(&out, &[]);
    assert_ne!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("summary.json") && text(&o).contains("FIFO"), "{}", text(&o));
    assert!(t0.elapsed() < Duration::from_secs(60), "{:?}", t0.elapsed());
    // A FIFO or a device is not read as a case either.
    for p in [fifo.as_path(), Path::new("/dev/zero")] {
        let o = cosim().arg("check").arg(p).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{}: {}", p.display(), text(&o));
        assert!(text(&o).contains("not a regular file"), "{}", text(&o));
    }
}
