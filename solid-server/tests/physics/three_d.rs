//! The solid in 3-D: the same source as 2-D, on a box of particles.
use cosim_proto::{Rect, Solid, SolidBody, SolidConfig, SolidMaterial};
use tlsph::math::Matrix;
use tlsph::Tlsph;

fn cuboid(lo: [f64; 3], hi: [f64; 3]) -> Rect {
    Rect { x0: lo[0], y0: lo[1], z0: lo[2], x1: hi[0], y1: hi[1], z1: hi[2] }
}

/// A free 0.1 x 0.06 x 0.06 m steel block at dp = 0.01 (10 x 6 x 6 particles).
fn block(gradient: &str) -> SolidConfig {
    let mut c = SolidConfig::paper(0.01);
    c.dimension = 3;
    c.bodies.push(SolidBody { rect: Some(cuboid([0.0; 3], [0.1, 0.06, 0.06])), material: Some(SolidMaterial { rho0: 7800.0, youngs_modulus: 2.1e11, poisson_ratio: 0.3 }), ..Default::default() });
    c.domain = Some(cuboid([-1.0; 3], [1.0; 3]));
    let t = c.tlsph.as_mut().expect("the paper's TLSPH options");
    match gradient {
        "bonet_lok" => t.kernel_correction = true,
        "quadratic" => t.second_order_gradient = true,
        _ => {}
    }
    c
}

/// A homogeneous deformation x = (I + G) X: with the Bonet-Lok and the
/// quadratic gradients every particle's F is I + G (to 1e-12) and its stress
/// the law's for that F, the surface particles included.
#[test]
fn a_homogeneous_deformation_is_read_exactly_in_3d() {
    let g = Matrix::<3>::new(0.010, -0.004, 0.002, 0.003, -0.006, 0.001, -0.002, 0.005, 0.008);
    for gradient in ["bonet_lok", "quadratic"] {
        let mut s = Tlsph::<3>::new(block(gradient)).expect("the block configures");
        assert_eq!(s.len(), 360);
        for i in 0..s.len() {
            s.x[i] = s.x0[i] + g * s.x0[i];
        }
        assert_eq!(s.update_stress(), None);
        let f = Matrix::<3>::identity() + g;
        let h = tlsph::stress::Hooke::new(2.1e11, 0.3, true);
        let sigma = tlsph::stress::paper_hooke_almansi(&f, &h).unwrap().sigma;
        for i in 0..s.len() {
            let e = (s.deformation_gradient(i) - f).abs().max();
            assert!(e < 1e-12, "{gradient}: particle {i}: |F - (I + G)| = {e:e}");
            let es = (s.cauchy_stress(i) - sigma).abs().max();
            assert!(es < 1e-9 * sigma.abs().max(), "{gradient}: particle {i}: stress off by {es:e} Pa");
        }
    }
}

/// A free block stirred (each particle its own velocity): its momentum along
/// each axis is constant to round-off over 50 steps (the pair forces are
/// equal and opposite, Eq. 20).
#[test]
fn a_free_3d_block_conserves_momentum() {
    let mut s = Tlsph::<3>::new(block("quadratic")).expect("the block configures");
    for i in 0..s.len() {
        let k = i as f64;
        s.v[i] = tlsph::math::vector([(0.37 * k).sin(), (0.61 * k).cos(), (0.23 * k).sin() * 0.5]) * 2.0;
    }
    let p0 = s.stats();
    let dt = s.stable_dt();
    for _ in 0..50 {
        assert!(Solid::integrate(&mut s, dt).is_none());
    }
    let p1 = s.stats();
    let scale = p0.mass * 2.0;
    for (a, b) in [(p0.momentum_x, p1.momentum_x), (p0.momentum_y, p1.momentum_y), (p0.momentum_z, p1.momentum_z)] {
        assert!((a - b).abs() < 1e-12 * scale, "momentum {a} -> {b}");
    }
    assert!(p1.strain_energy > 0.0, "the stirred block deforms");
}

/// A 3-D body is refused where only 2-D serves: a shaped body.
#[test]
fn what_only_2d_has_is_refused_in_3d() {
    let mut c = block("plain");
    c.bodies[0].shape = Some(cosim_proto::Shape { kind: Some(cosim_proto::shape::Kind::Circle(cosim_proto::Circle { cx: 0.0, cy: 0.0, r: 0.1 })), ..Default::default() });
    let e = Tlsph::<3>::new(c).err().expect("refused").to_string();
    assert!(e.contains("box"), "{e}");
}

/// The mirror clamp in 3-D: a clamp box's face with free particles beyond it
/// mirrors the clamped layers within the support; each ghost's image is the
/// free particle at its mirror point.
#[test]
fn a_3d_clamp_face_mirrors() {
    let mut c = block("quadratic");
    c.tlsph.as_mut().unwrap().mirror_clamp = true;
    c.clamps.push(cosim_proto::Clamp { region: Some(cuboid([-1.0; 3], [0.03, 1.0, 1.0])), shape: None });
    let s = Tlsph::<3>::new(c).expect("the clamped block configures");
    // 3 clamped layers of 36, each within the support (2.6 dp... 3.9 dp) of the face x = 0.03.
    assert_eq!(s.clamped_count(), 108);
    assert_eq!(s.ghost_count(), 108);
}

/// The 3-D interface: with `interface_corners` the outer layer's area
/// vectors N dA close (sum zero) and the top face's add up to its area;
/// under a homogeneous deformation each is J F^-T N dA (Nanson), so the
/// sum stays zero and the top face's becomes J F^-T e_z A.
#[test]
fn the_3d_interface_areas_close_and_follow_the_deformation() {
    let mut c = block("bonet_lok");
    (c.coupling_reach, c.interface_corners) = (0.02, true);
    let mut s = Tlsph::<3>::new(c).expect("the block configures");
    let sum = |k: &cosim_proto::SolidKinematics, pick: &dyn Fn(usize) -> bool| -> [f64; 3] {
        let mut a = [0.0; 3];
        for (m, &ci) in k.interface_index.iter().enumerate() {
            if pick(ci as usize) {
                let da = k.segment_length[m];
                for (c, n) in [&k.normal_x, &k.normal_y, &k.normal_z].iter().enumerate() {
                    a[c] += n[m] * da;
                }
            }
        }
        a
    };
    let k0 = s.kinematics();
    // The top layer (z = 0.055) in the reference state.
    let on_top: Vec<bool> = k0.z.iter().map(|z| (z - 0.055).abs() < 1e-9).collect();
    let top = |ci: usize| on_top[ci];
    let all = |_: usize| true;
    let (closed, t0) = (sum(&k0, &all), sum(&k0, &top));
    assert!(closed.iter().all(|v| v.abs() < 1e-15), "{closed:?}");
    // The top face's 60 particles, its 40 edge and corner ones by their top share too.
    assert!((t0[2] - 0.1 * 0.06).abs() < 1e-15 && t0[0].abs() < 1e-15 && t0[1].abs() < 1e-15, "{t0:?}");
    let g = Matrix::<3>::new(0.02, 0.0, 0.01, 0.0, -0.01, 0.0, 0.005, 0.0, 0.03);
    for i in 0..s.len() {
        s.x[i] = s.x0[i] + g * s.x0[i];
    }
    s.update_stress();
    let k1 = s.kinematics();
    let f = Matrix::<3>::identity() + g;
    let expect = f.try_inverse().unwrap().transpose() * tlsph::math::vector([0.0, 0.0, 0.1 * 0.06]) * f.determinant();
    let (closed, t1) = (sum(&k1, &all), sum(&k1, &top));
    assert!(closed.iter().all(|v| v.abs() < 1e-14), "{closed:?}");
    for c in 0..3 {
        assert!((t1[c] - expect[c]).abs() < 1e-12, "{t1:?} against {expect:?}");
    }
}
