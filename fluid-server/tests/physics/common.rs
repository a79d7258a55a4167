//! Scene builders shared by the fluid tests.
#![allow(dead_code)]
use cosim_proto::{FluidConfig, Probe, ProbeKind, Rect as PRect};

pub fn prect(x0: f64, y0: f64, x1: f64, y1: f64) -> PRect {
    PRect { x0, y0, x1, y1, ..Default::default() }
}

/// The paper's scheme (`cosim_proto::paper`).
pub fn paper_fluid(dp: f64, depth: f64) -> FluidConfig {
    FluidConfig::paper(dp, depth)
}

/// A tank of interior [0, w] x [0, ht] with walls as thick as the kernel support.
pub fn with_tank(mut c: FluidConfig, w: f64, ht: f64) -> FluidConfig {
    let support = if c.kernel == 0 { 3.0 } else { 2.0 } * c.h_factor * c.dp;
    let layers = sph::wall_layers(support, c.dp);
    for r in sph::tank_walls([0.0, 0.0], w, ht, c.dp, layers) {
        c.wall_blocks.push(prect(r.x0, r.y0, r.x1, r.y1));
    }
    let m = (layers + 2) as f64 * c.dp;
    c.domain = Some(prect(-m, -m, w + m, ht + m));
    c
}

pub fn probe(name: &str, kind: ProbeKind, x: f64, y: f64) -> Probe {
    Probe { name: name.into(), kind: kind as i32, x, y, interpolate: false, ..Default::default() }
}

/// A 3-D box [x0, x1] x [y0, y1] x [z0, z1].
pub fn pbox(lo: [f64; 3], hi: [f64; 3]) -> PRect {
    PRect { x0: lo[0], y0: lo[1], x1: hi[0], y1: hi[1], z0: lo[2], z1: hi[2] }
}

/// The 3-D fluid of `paper_fluid` (gravity along -z) in an open box tank of
/// interior [0, w] x [0, b] x [0, ht] with walls as thick as the kernel
/// support: a floor and four sides, the corners filled.
pub fn with_box_tank(mut c: FluidConfig, w: f64, b: f64, ht: f64) -> FluidConfig {
    c.dimension = 3;
    (c.gravity_x, c.gravity_y, c.gravity_z) = (0.0, 0.0, -9.8);
    let support = if c.kernel == 0 { 3.0 } else { 2.0 } * c.h_factor * c.dp;
    let t = sph::wall_layers(support, c.dp) as f64 * c.dp;
    c.wall_blocks.extend([
        pbox([-t, -t, -t], [w + t, b + t, 0.0]),
        pbox([-t, -t, 0.0], [0.0, b + t, ht]),
        pbox([w, -t, 0.0], [w + t, b + t, ht]),
        pbox([0.0, -t, 0.0], [w, 0.0, ht]),
        pbox([0.0, b, 0.0], [w, b + t, ht]),
    ]);
    let m = t + 2.0 * c.dp;
    c.domain = Some(pbox([-m, -m, -m], [w + m, b + m, ht + m]));
    c
}

pub fn probe3(name: &str, kind: ProbeKind, at: [f64; 3], interpolate: bool) -> Probe {
    Probe { name: name.into(), kind: kind as i32, x: at[0], y: at[1], z: at[2], interpolate }
}
