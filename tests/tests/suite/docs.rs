//! What the documents promise a new user: the README's run command works as
//! written, and every shipped case's probe CSV reads right with a stock CSV
//! reader.

use cosim_tests::*;

/// The README's run command, pasted from the README (only the case's end
/// time shortened and the output directory moved), runs to its end.
#[test]
fn the_readme_run_command_works_as_written() {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let line = readme.lines().find(|l| l.contains("./target/release/cosim run ")).expect("the README shows a `./target/release/cosim run` command");
    let args: Vec<&str> = line.split("./target/release/cosim ").nth(1).unwrap().split_whitespace().collect();
    let out = tmp("readme");
    let mut cmd = cosim();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if *a == "--out" {
            it.next();
            cmd.arg("--out").arg(&out);
        } else {
            cmd.arg(a);
        }
    }
    let o = cmd.current_dir(repo()).args(["--set", "run.end_time=0.03", "--quiet"]).output().unwrap();
    assert!(o.status.success(), "`{line}` failed: {}", text(&o));
    assert_eq!(summary(&out).exit, cosim::Exit::Completed);
}

/// Every shipped case, run for a few probe rows: its CSV has as many header
/// fields as data fields in every row, time first, then each probe under the
/// name the case gives it, by the `csv` crate's RFC 4180 reader.
#[test]
fn every_shipped_case_writes_a_probe_csv_a_stock_reader_reads() {
    let cases: Vec<std::path::PathBuf> = std::fs::read_dir(repo().join("cases")).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "toml")).collect();
    // Two at a time: a run this short is mostly its processes' start and set-up.
    let next = std::sync::atomic::AtomicUsize::new(0);
    let checked = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(path) = cases.get(k) else { break };
                check_probe_csv(path);
                checked.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            });
        }
    });
    let checked = checked.into_inner();
    assert!(checked >= 11 && checked == cases.len(), "{checked} cases");
}

/// One case of `every_shipped_case_writes_a_probe_csv_a_stock_reader_reads`.
fn check_probe_csv(path: &std::path::Path) {
    let lc = cosim::load(path, &[]).unwrap_or_else(|e| panic!("{e}"));
    // Three rows at most 1 ms apart: the header is the point, not the physics.
    let r = &lc.case.run;
    let every = r.probe_interval.unwrap_or(r.output_interval).min(1e-3);
    let sets = [format!("run.probe_interval={every}"), format!("run.end_time={}", 2.5 * every), "run.vtk=false".into(), "run.log_every=0".into()];
    let out = tmp(&format!("csv-{}", path.file_stem().unwrap().to_string_lossy()));
    let o = cosim().arg("run").arg(path).arg("--out").arg(&out).arg("--quiet").args(sets.iter().flat_map(|s| ["--set", s.as_str()])).output().unwrap();
    assert!(o.status.success(), "{}: {}", path.display(), text(&o));
    let csv_path = summary(&out).probes.csv.expect("every shipped case has probes");
    let mut reader = csv::Reader::from_path(&csv_path).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header.len(), lc.case.probes.len() + 1, "{}: header {header:?}", csv_path.display());
    assert_eq!(header[0], "t [s]");
    for (h, p) in header[1..].iter().zip(&lc.case.probes) {
        assert!(h.starts_with(&format!("{}: ", p.name)), "{}: column {h:?} is not probe {}", csv_path.display(), p.name);
    }
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap_or_else(|e| panic!("{}: {e}", csv_path.display()))).collect();
    assert!(rows.len() >= 3, "{}: {} rows", csv_path.display(), rows.len());
    for row in &rows {
        assert_eq!(row.len(), header.len());
        assert!(row.iter().all(|v| v.parse::<f64>().is_ok_and(f64::is_finite)), "{}: {row:?}", csv_path.display());
    }
}
