//! The solid's interface with the fluid: the outer layer of each body as a
//! chain of particles, their outward normals and segment lengths (Eq. 23).

use crate::forces::V2;

/// An ordered chain of outer-layer particles (counter-clockwise around the
/// body), split where clamped particles interrupt it.
#[derive(Clone, Debug, Default)]
pub struct Chain {
    pub nodes: Vec<usize>,
    /// Whether the chain closes on itself.
    pub closed: bool,
    /// Per node: whether it is a body corner (no force: normal undefined).
    pub corner: Vec<bool>,
}

/// Eq. 23: dS_k = |x_k - x_{k-1}| / 2 + |x_{k+1} - x_k| / 2, and the outward
/// normal from the chord x_{k+1} - x_{k-1} (right-hand normal of a
/// counter-clockwise chain). At an open end the one segment there counts twice.
pub fn segment_and_normal(chain: &Chain, k: usize, x: &[V2]) -> (f64, V2) {
    let n = chain.nodes.len();
    let at = |m: usize| x[chain.nodes[m]];
    let prev = if k > 0 { Some(k - 1) } else if chain.closed { Some(n - 1) } else { None };
    let next = if k + 1 < n { Some(k + 1) } else if chain.closed { Some(0) } else { None };
    let xk = at(k);
    let (xp, xn) = match (prev, next) {
        (Some(p), Some(q)) => (at(p), at(q)),
        (Some(p), None) => (at(p), xk + (xk - at(p))),
        (None, Some(q)) => (xk - (at(q) - xk), at(q)),
        (None, None) => (xk, xk),
    };
    let ds = 0.5 * (xk - xp).norm() + 0.5 * (xn - xk).norm();
    let t = xn - xp;
    let len = t.norm();
    let normal = if len > 0.0 { V2::new(t.y, -t.x) / len } else { V2::zeros() };
    (ds, normal)
}
