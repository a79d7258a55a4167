//! `cosim stress`: a grid of four runs of the coarse hydrostatic plate over
//! 0.02 s, the scheme against Eq. 8 with or without the solid's
//! acceleration, gives the outcome each cell must have: the explicit step
//! with the full Eq. 8 blows up (step 14, t = 2.2 ms, the fluid faster than
//! sound), the three others run clean; the CSV and the map are written.
use cosim_tests::*;

#[test]
fn a_stress_grid_classes_each_run() {
    let out = tmp("stress-grid");
    let mut c = cosim();
    c.args(["stress"]).arg(case("hydrostatic_elastic_plate.toml")).arg("--out").arg(&out);
    for s in COARSE_PLATE.iter().chain(&["run.end_time=0.02", "run.vtk=false", "run.log_every=0", "coupling.scheme=explicit,implicit", "coupling.interface_force.solid_acceleration=none,whole"]) {
        c.args(["--set", s]);
    }
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("4 runs: 3 clean, 1 blew up"), "{}", text(&o));
    let csv = std::fs::read_to_string(out.join("stress.csv")).unwrap();
    let cells: Vec<(String, String)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].to_string(), f[1].to_string())
        })
        .collect();
    let expect = [
        ("coupling.scheme=explicit coupling.interface_force.solid_acceleration=none", "clean"),
        ("coupling.scheme=implicit coupling.interface_force.solid_acceleration=none", "clean"),
        ("coupling.scheme=explicit coupling.interface_force.solid_acceleration=whole", "blew up"),
        ("coupling.scheme=implicit coupling.interface_force.solid_acceleration=whole", "clean"),
    ];
    assert_eq!(cells.len(), 4, "{csv}");
    for ((settings, outcome), (want_settings, want)) in cells.iter().zip(expect) {
        assert_eq!((settings.as_str(), outcome.as_str()), (want_settings, want), "{csv}");
    }
    let blown = csv.lines().find(|l| l.contains(",blew up,")).unwrap();
    assert!(blown.contains("fluid-server") && blown.contains("above the sound speed"), "{blown}");
    assert!(std::fs::metadata(out.join("stress_map.png")).unwrap().len() > 1000);
}
