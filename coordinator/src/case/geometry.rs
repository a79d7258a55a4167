//! What a case's geometry makes once the fluid has said how far its kernel
//! reaches (`FluidDescription`, the fluid's Describe answer): a tank's wall
//! rectangles, and the walls too thin for that reach.

use super::{LoadedCase, Tank};
use cosim_proto as pb;

/// The three walls of an open tank (left, right, floor), `layers` particle
/// rows thick at spacing dp, outside its interior.
pub fn tank_walls(t: &Tank, dp: f64, layers: u32) -> [pb::Rect; 3] {
    let lt = layers as f64 * dp;
    let (x0, y0) = (t.origin[0], t.origin[1]);
    [
        pb::Rect { x0: x0 - lt, y0: y0 - lt, x1: x0, y1: y0 + t.height },
        pb::Rect { x0: x0 + t.width, y0: y0 - lt, x1: x0 + t.width + lt, y1: y0 + t.height },
        pb::Rect { x0, y0: y0 - lt, x1: x0 + t.width, y1: y0 },
    ]
}

/// What is allowed but likely not meant, one line each: a wall rectangle
/// thinner than the fluid kernel's support, so that fluid beside it sums over
/// a truncated dummy layer (the wall pushes back less than a full one; a
/// `tank` gets its layers from the support itself).
pub fn warnings(lc: &LoadedCase, d: &pb::FluidDescription) -> Vec<String> {
    let Some(fl) = &lc.case.fluid else { return Vec::new() };
    let support = d.kernel_support;
    fl.walls
        .iter()
        .enumerate()
        .filter_map(|(k, w)| {
            let w = w.rect()?;
            let thick = (w[2] - w[0]).min(w[3] - w[1]);
            (thick < support * (1.0 - 1e-6)).then(|| {
                format!(
                    "{}: fluid.walls[{k}] is {thick:.4} m thick, under the fluid kernel's support {support:.4} m ({:.1} of the {:.1} layers it reaches at dp {}): fluid beside it feels a truncated wall",
                    lc.path.display(),
                    thick / fl.dp,
                    support / fl.dp,
                    fl.dp
                )
            })
        })
        .collect()
}
