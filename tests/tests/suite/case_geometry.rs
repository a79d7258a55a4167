//! What a case's geometry makes from the fluid's own description of its
//! discretisation (`Describe`): a tank's walls, and the walls too thin for
//! the fluid kernel's reach.

use cosim::case::{contract, geometry};
use cosim_tests::case;

fn described(name: &str, sets: &[&str]) -> (cosim::LoadedCase, cosim_proto::FluidDescription) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let lc = cosim::load(&case(name), &sets).unwrap_or_else(|e| panic!("{e}"));
    let d = wcsph::solver::describe(&contract::fluid_config(&lc.case, None).unwrap()).unwrap();
    (lc, d)
}

/// The gate's walls are 4 mm: 4 layers at its dp 0.001 (within the Gaussian's
/// 3h = 3.99 dp), 2 of the 4 the support reaches at dp 0.002: each of its
/// three wall rectangles is then warned of, by its key.
#[test]
fn a_wall_thinner_than_the_fluid_kernel_support_is_warned_of() {
    let (lc, d) = described("elastic_gate.toml", &[]);
    assert_eq!((d.kernel_support, d.wall_layers), (3.0 * (1.33 * 0.001), 4));
    assert!(geometry::warnings(&lc, &d).is_empty());
    let (lc, d) = described("elastic_gate.toml", &["fluid.dp=0.002"]);
    let w = geometry::warnings(&lc, &d);
    assert_eq!(w.len(), 3, "{w:?}");
    assert!(w[0].contains("fluid.walls[0]"), "{w:?}");
}

/// No shipped case with a fluid warns at its own spacing.
#[test]
fn no_shipped_case_warns() {
    for e in std::fs::read_dir(case("")).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if p.extension().is_some_and(|x| x == "toml") && cosim::load(&p, &[]).unwrap().case.fluid.is_some() {
            let (lc, d) = described(&name, &[]);
            assert!(geometry::warnings(&lc, &d).is_empty(), "{name}: {:?}", geometry::warnings(&lc, &d));
        }
    }
}

/// A tank's three walls are the layers the fluid says fill its support,
/// outside the tank's interior (Wendland's 2h needs 3 at h = 1.33 dp, the
/// Gaussian's 3h 4).
#[test]
fn a_tank_has_the_wall_layers_the_fluid_describes() {
    for (kernel, layers) in [("gaussian", 4), ("wendland_c2", 3)] {
        let (lc, d) = described("sloshing_tank.toml", &[&format!("fluid.kernel=\"{kernel}\"")]);
        assert_eq!(d.wall_layers, layers, "{kernel}");
        let cfg = contract::fluid_config(&lc.case, Some(&d)).unwrap();
        let (fl, tank) = (lc.case.fluid.as_ref().unwrap(), lc.case.fluid.as_ref().unwrap().tank.as_ref().unwrap());
        let walls = &cfg.wall_blocks[fl.walls.len()..];
        assert_eq!(walls.len(), 3);
        let thick = layers as f64 * fl.dp;
        assert!((walls[0].x1 - walls[0].x0 - thick).abs() < 1e-12 && walls[0].x1 == tank.origin_at(2)[0], "{kernel}: {:?}", walls[0]);
        assert!((walls[2].y1 - walls[2].y0 - thick).abs() < 1e-12 && walls[2].y1 == tank.origin_at(2)[1], "{kernel}: {:?}", walls[2]);
    }
}
