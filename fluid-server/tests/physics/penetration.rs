//! The check that no fluid particle enters the solid (`fluid_inside_solid`):
//! which particle it names, and what decided.
use crate::common;
use common::*;
use cosim_proto::SolidKinematics;
use wcsph::FluidSolver;
use wcsph::Solver as _;

const DP: f64 = 0.01;

/// A 5 x 5 lattice of coupling particles on [0, 5 dp]^2, its outer layer but
/// the corners as interface particles with outward normals, and one fluid
/// particle centred at `at`.
fn slab_and_one_particle(at: [f64; 2]) -> FluidSolver {
    slab_and_one_particle_with(at, false)
}

fn slab_and_one_particle_with(at: [f64; 2], no_wall_attraction: bool) -> FluidSolver {
    slab_and_one_particle_corners(at, no_wall_attraction, None)
}

/// With `corners` = Some(marked): the corners too as interface particles with
/// the chord normal (the solid's `interface_corners` option), listed in
/// corner_index if `marked`.
fn slab_and_one_particle_corners(at: [f64; 2], no_wall_attraction: bool, corners: Option<bool>) -> FluidSolver {
    let mut k = SolidKinematics::default();
    for j in 0..5 {
        for i in 0..5 {
            let idx = k.x.len() as u32;
            k.x.push((i as f64 + 0.5) * DP);
            k.y.push((j as f64 + 0.5) * DP);
            k.vx.push(0.0);
            k.vy.push(0.0);
            k.ax.push(0.0);
            k.ay.push(0.0);
            k.volume.push(DP * DP);
            let n = match (i, j) {
                (0, 1..=3) => Some((-1.0, 0.0)),
                (4, 1..=3) => Some((1.0, 0.0)),
                (1..=3, 0) => Some((0.0, -1.0)),
                (1..=3, 4) => Some((0.0, 1.0)),
                _ if corners.is_some() => Some(((i as f64 - 2.0) / 2f64.sqrt() / 2.0, (j as f64 - 2.0) / 2f64.sqrt() / 2.0)),
                _ => None,
            };
            if n.is_some() && (i % 4, j % 4) == (0, 0) && corners == Some(true) {
                k.corner_index.push(idx);
            }
            if let Some((nx, ny)) = n {
                k.interface_index.push(idx);
                k.normal_x.push(nx);
                k.normal_y.push(ny);
                k.segment_length.push(DP);
            }
        }
    }
    let mut cfg = paper_fluid(DP, 0.5);
    cfg.gravity_y = 0.0;
    cfg.domain = Some(prect(-0.5, -0.5, 0.5, 0.5));
    cfg.fluid_blocks.push(prect(at[0] - 0.5 * DP, at[1] - 0.5 * DP, at[0] + 0.5 * DP, at[1] + 0.5 * DP));
    cfg.solid = Some(k);
    cfg.no_wall_attraction = no_wall_attraction;
    let s = FluidSolver::new(cfg).unwrap();
    assert_eq!(s.parts.n_fluid, 1);
    s
}

#[test]
fn a_fluid_particle_behind_a_face_is_named_with_the_face_that_decided() {
    // 0.4 dp behind the centre of the left face's middle particle (index 10).
    let s = slab_and_one_particle([0.9 * DP, 2.5 * DP]);
    let b = s.fluid_inside_solid().expect("inside by 0.9 dp from the surface");
    assert_eq!(b.particle, 0);
    assert!(b.reason.contains("0.400 dp behind the face of coupling particle 10") && b.reason.contains("normal (-1.000, 0.000)"), "{}", b.reason);
}

#[test]
fn a_fluid_particle_deep_in_the_lattice_is_named_with_the_nearest_solid_particle() {
    // 0.1 dp from the centre particle (index 12), 2 dp from every face.
    let s = slab_and_one_particle([2.6 * DP, 2.5 * DP]);
    let b = s.fluid_inside_solid().expect("deep inside");
    assert!(b.reason.contains("0.100 dp from coupling particle 12") && b.reason.contains("no interface particle within dp"), "{}", b.reason);
}

#[test]
fn a_corner_sent_with_a_force_is_still_judged_by_distance() {
    // 0.071 dp from the bottom left corner particle (index 0), on its outer
    // side: in front of the chord normal, but closer than dp / 4.
    let at = [0.45 * DP, 0.45 * DP];
    let b = slab_and_one_particle_corners(at, false, Some(true)).fluid_inside_solid().expect("on the corner particle");
    assert!(b.reason.contains("0.071 dp from coupling particle 0"), "{}", b.reason);
    assert!(slab_and_one_particle_corners(at, false, None).fluid_inside_solid().is_some(), "the paper's corners (no normal): the same");
    // Had the fluid taken the corner's chord normal for a face, it would pass.
    assert!(slab_and_one_particle_corners(at, false, Some(false)).fluid_inside_solid().is_none());
}

#[test]
fn a_fluid_particle_at_the_surface_or_outside_is_not_inside() {
    // 0.2 dp behind the face's particle centre (0.3 dp inside the body's
    // surface: within what the particles' spacing blurs), and 0.3 dp outside it.
    for at in [[0.7 * DP, 2.5 * DP], [-0.3 * DP, 2.5 * DP], [2.5 * DP, 5.3 * DP]] {
        let s = slab_and_one_particle(at);
        assert!(s.fluid_inside_solid().is_none(), "{at:?}: {:?}", s.fluid_inside_solid());
    }
}

/// A fluid particle in tension (rho = 0.98 rho0: p = -0.13 p0) at rest one dp
/// outside the slab's left face. With Eq. 5 as printed the dummies' pressure
/// (Eq. 8: that particle's own, negative) pulls it into the face; with
/// `no_wall_attraction` the fluid-dummy pressure term is floored at 0, so it
/// is not pulled at all, while a particle under pressure is still pushed off.
#[test]
fn with_no_wall_attraction_a_fluid_particle_in_tension_is_not_drawn_into_the_solid() {
    let at = [-0.5 * DP, 2.5 * DP];
    let mut speeds = vec![];
    for (option, rho) in [(false, 0.98), (true, 0.98), (true, 1.02)] {
        let mut s = slab_and_one_particle_with(at, option);
        s.parts.rho[0] = rho * 1000.0;
        let dt = 0.2 * s.stable_dt();
        s.advance(0.0, dt, None).unwrap();
        assert!(s.parts.v[1][0].abs() < 1e-15, "symmetric about the face's middle row but for round-off: {}", s.parts.v[1][0]);
        speeds.push(s.parts.v[0][0]);
    }
    assert!(speeds[0] > 1e-6, "without the option the particle in tension is drawn towards the face (+x): {speeds:?}");
    assert_eq!(speeds[1], 0.0, "with it, no pull at all: {speeds:?}");
    assert!(speeds[2] < -1e-6, "and a particle under pressure is still pushed off (-x): {speeds:?}");
}

/// `wall_no_penetration`: a fluid particle 0.4 dp from a tank wall's first
/// layer, moving at it at 1 m/s (placed there, as an impact leaves one):
/// over a step of 1 us, with the option its velocity toward the wall is
/// gone (left: under 1 % of it), without it kept (within 1 %).
#[test]
fn no_penetration_takes_the_approach_out_of_a_particle_at_a_wall() {
    let w = 0.1;
    let after = |hold: bool| {
        let mut cfg = with_tank(paper_fluid(DP, 0.5), w, 0.1);
        cfg.gravity_y = 0.0;
        cfg.fluid_blocks.push(prect(w - 4.0 * DP, 0.05, w - 3.0 * DP, 0.05 + DP));
        cfg.wall_no_penetration = hold;
        let mut s = FluidSolver::new(cfg).unwrap();
        // The wall's first layer is at x = w + dp / 2; the particle's row
        // is level with one of its particles.
        s.parts.x[0][0] = w + 0.1 * DP;
        s.parts.v[0][0] = 1.0;
        let (_, _, st) = s.advance(s.t, 1e-6, None).unwrap();
        assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
        s.parts.v[0][0]
    };
    let (free, held) = (after(false), after(true));
    println!("velocity toward the wall after 1 us: {free:.4} m/s without, {held:.4} m/s with no_penetration");
    assert!((free - 1.0).abs() < 0.01, "{free}");
    assert!(held.abs() < 0.01, "{held}");
}
