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
