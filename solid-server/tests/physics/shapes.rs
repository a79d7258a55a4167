//! Bodies that are not rectangles (`SolidBody.shape`): a rectangle given as
//! a polygon is the rectangle, bit for bit; a disk's interface is a closed
//! layer of particles whose normals point outward and on which Eq. 22's
//! sum of p Delta s n gives Archimedes' lift. Measured at r = 20 dp: least
//! n . r^ 0.943, lift -0.70 % of the particles' area, sum of Delta s 6.3 %
//! over the layer's circle.

use tlsph::Solver as _;
use crate::common;
use common::*;
use cosim_proto::shape::Kind;
use cosim_proto::{Circle, Polygon, Shape, SolidBody, SolidConfig, SolidMaterial};
use tlsph::SolidSolver;

fn body(dp: f64, rect: Option<cosim_proto::Rect>, shape: Option<Kind>) -> SolidConfig {
    let mut c = paper_solid(dp);
    c.tlsph_mut().second_order_gradient = true;
    c.gravity_y = -9.8;
    c.coupling_reach = 3.0 * 1.33 * dp;
    c.bodies.push(SolidBody {
        rect,
        material: Some(SolidMaterial { rho0: 1000.0, youngs_modulus: 1e6, poisson_ratio: 0.3 }),
        plane_strain: true,
        thickness: 1.0,
        shape: shape.map(|k| Shape { kind: Some(k), ..Default::default() }),
    });
    c.domain = Some(prect(-0.2, -0.2, 0.3, 0.2));
    c
}

#[test]
fn a_rectangle_as_a_polygon_is_the_rectangle_bit_for_bit() {
    let dp = 0.0025;
    let mut a = body(dp, Some(prect(0.0, 0.0, 0.1, 0.02)), None);
    a.clamps.push(cosim_proto::Clamp { region: Some(prect(-1.0, -1.0, 0.01, 1.0)), shape: None });
    let mut b = body(dp, None, Some(Kind::Polygon(Polygon { x: vec![0.0, 0.1, 0.1, 0.0], y: vec![0.0, 0.0, 0.02, 0.02] })));
    b.clamps = a.clamps.clone();
    let (mut sa, mut sb) = (SolidSolver::new(a).unwrap(), SolidSolver::new(b).unwrap());
    let (ka, kb) = (sa.kinematics(), sb.kinematics());
    assert_eq!(ka.interface_index, kb.interface_index);
    for _ in 0..50 {
        let dt = sa.stable_dt();
        let (ka, _, _) = sa.advance(sa.t, dt, None).unwrap();
        let (kb, _, _) = sb.advance(sb.t, dt, None).unwrap();
        assert!(ka.x.iter().zip(&kb.x).all(|(p, q)| p.to_bits() == q.to_bits()) && ka.y.iter().zip(&kb.y).all(|(p, q)| p.to_bits() == q.to_bits()));
        assert!(ka.normal_x.iter().zip(&kb.normal_x).all(|(p, q)| p.to_bits() == q.to_bits()));
    }
}

#[test]
fn a_disks_interface_is_a_closed_outward_layer() {
    let (dp, r) = (0.0025, 0.05);
    let s = SolidSolver::new(body(dp, None, Some(Kind::Circle(Circle { cx: 0.0, cy: 0.0, r })))).unwrap();
    let k = s.kinematics();
    let n = k.interface_index.len();
    assert!(n > 0);
    let (mut ds_sum, mut sx, mut sy, mut worst) = (0.0, 0.0, 0.0, 1.0f64);
    for q in 0..n {
        let i = k.interface_index[q] as usize;
        let (x, y) = (k.x[i], k.y[i]);
        let rr = x.hypot(y);
        // On the outer layer: within a cell's diagonal of the circle.
        assert!(rr > r - 1.5 * dp && rr < r, "particle {i} at radius {rr}");
        worst = worst.min((k.normal_x[q] * x + k.normal_y[q] * y) / rr);
        ds_sum += k.segment_length[q];
        sx += k.segment_length[q] * k.normal_x[q];
        sy += k.segment_length[q] * k.normal_y[q];
    }
    // Archimedes on the layer: a hydrostatic pressure p = -y (rho g = 1) at
    // each interface particle, summed as Eq. 22 does, lifts the disk by its
    // particles' area.
    let lift: f64 = (0..n).map(|q| -(-k.y[k.interface_index[q] as usize]) * k.segment_length[q] * k.normal_y[q]).sum();
    let area = s.len() as f64 * dp * dp;
    println!("lift {lift:.6} vs area {area:.6} ({:+.2} %)", 100.0 * (lift / area - 1.0));
    // The layer's particles lie about dp / 2 inside the circle.
    let perimeter = std::f64::consts::TAU * (r - 0.5 * dp);
    println!("disk r = {r} at dp {dp}: {n} interface particles, least n . r^ = {worst:.3}, sum ds = {ds_sum:.5} m vs 2 pi (r - dp/2) = {perimeter:.5} m, |sum ds n| = {:.2e} m", sx.hypot(sy));
    assert!(worst > 0.85, "a normal points {worst} off the radius");
    // The 8-connected layer is longer than the circle (its diagonal steps),
    // but Delta s n integrates a pressure as the circle does.
    assert!(ds_sum > perimeter && ds_sum < 1.1 * perimeter, "{ds_sum} vs {perimeter}");
    assert!((lift / area - 1.0).abs() < 0.02, "lift {lift} vs area {area}");
    assert!(sx.hypot(sy) < 0.01 * perimeter, "the layer does not close: {sx}, {sy}");
}
