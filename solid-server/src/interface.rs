//! The solid's interface with the fluid: the outer layer of each body as a
//! chain of particles (a rectangle's outer ring, split into open chains at
//! the clamps), their outward normals and segment lengths (Eq. 23).

use crate::forces::V2;
use cosim_proto::SolidKinematics;

/// An ordered chain of outer-layer particles (counter-clockwise around the
/// body), split where clamped particles interrupt it.
#[derive(Clone, Debug, Default)]
pub struct Chain {
    pub nodes: Vec<usize>,
    /// Whether the chain closes on itself.
    pub closed: bool,
    /// Per node: whether it is a body corner (Eq. 23: no force, normal
    /// undefined; option `interface_corners`: its two faces' share).
    pub corner: Vec<bool>,
}

/// The chain's neighbours of node k: (x_{k-1}, x_k, x_{k+1}); at an open end
/// the one segment there is mirrored.
fn around(chain: &Chain, k: usize, x: &[V2]) -> (V2, V2, V2) {
    let n = chain.nodes.len();
    let at = |m: usize| x[chain.nodes[m]];
    let prev = if k > 0 {
        Some(k - 1)
    } else if chain.closed {
        Some(n - 1)
    } else {
        None
    };
    let next = if k + 1 < n {
        Some(k + 1)
    } else if chain.closed {
        Some(0)
    } else {
        None
    };
    let xk = at(k);
    match (prev, next) {
        (Some(p), Some(q)) => (at(p), xk, at(q)),
        (Some(p), None) => (at(p), xk, xk + (xk - at(p))),
        (None, Some(q)) => (xk - (at(q) - xk), xk, at(q)),
        (None, None) => (xk, xk, xk),
    }
}

/// Outward unit normal from the chord x_{k+1} - x_{k-1} (right-hand normal of
/// a counter-clockwise chain).
fn chord_normal(xp: V2, xn: V2) -> V2 {
    let t = xn - xp;
    let len = t.norm();
    if len > 0.0 {
        V2::new(t.y, -t.x) / len
    } else {
        V2::zeros()
    }
}

/// Eq. 23: dS_k = |x_k - x_{k-1}| / 2 + |x_{k+1} - x_k| / 2, and the outward
/// normal from the chord x_{k+1} - x_{k-1}. At an open end the one segment
/// there counts twice.
pub fn segment_and_normal(chain: &Chain, k: usize, x: &[V2]) -> (f64, V2) {
    let (xp, xk, xn) = around(chain, k, x);
    let ds = 0.5 * (xk - xp).norm() + 0.5 * (xn - xk).norm();
    (ds, chord_normal(xp, xn))
}

/// Option `interface_corners`, at a body corner (which Eq. 23 leaves out): the
/// corner particle stands for a full segment on each of its two faces, so
/// dS n = |x_k - x_{k-1}| n_1 + |x_{k+1} - x_k| n_2 = R(x_{k+1} - x_{k-1}):
/// dS = |x_{k+1} - x_{k-1}| along the chord normal. With it the closed chain's
/// sum of dS n is zero and a hydrostatic load integrates over the body's
/// whole faces.
pub fn corner_segment_and_normal(chain: &Chain, k: usize, x: &[V2]) -> (f64, V2) {
    let (xp, _, xn) = around(chain, k, x);
    ((xn - xp).norm(), chord_normal(xp, xn))
}

/// What the body's interface particle `k` of `chain` carries: Eq. 23, or at
/// a corner (with `interface_corners`) its two faces' share. A corner at an
/// open end (the other face clamped) keeps Eq. 23: the one free face's share.
pub fn interface_segment(chain: &Chain, k: usize, x: &[V2]) -> (f64, V2) {
    let inner = chain.closed || (k > 0 && k + 1 < chain.nodes.len());
    if chain.corner[k] && inner {
        corner_segment_and_normal(chain, k, x)
    } else {
        segment_and_normal(chain, k, x)
    }
}

/// The outer layer of an nx x ny lattice whose first particle is `first`,
/// counter-clockwise (bottom, right, top, left), and its corners.
pub fn outer_ring(first: usize, nx: usize, ny: usize) -> (Vec<usize>, [usize; 4]) {
    let id = |i: usize, j: usize| first + j * nx + i;
    let mut ring = Vec::new();
    for i in 0..nx {
        ring.push(id(i, 0));
    }
    for j in 1..ny {
        ring.push(id(nx - 1, j));
    }
    if ny > 1 {
        for i in (0..nx.saturating_sub(1)).rev() {
            ring.push(id(i, ny - 1));
        }
    }
    if nx > 1 {
        for j in (1..ny.saturating_sub(1)).rev() {
            ring.push(id(0, j));
        }
    }
    (ring, [id(0, 0), id(nx - 1, 0), id(nx - 1, ny - 1), id(0, ny - 1)])
}

/// The outer rings split at clamped particles into open chains (the
/// interface of Eq. 23 runs along them).
pub fn open_chains(rings: Vec<(Vec<usize>, Vec<usize>)>, clamped: &[bool]) -> Vec<Chain> {
    let mut out_chains = Vec::new();
    for (ring, corners) in rings {
        let free: Vec<bool> = ring.iter().map(|&i| !clamped[i]).collect();
        let mk = |nodes: Vec<usize>, closed| Chain { corner: nodes.iter().map(|i| corners.contains(i)).collect(), nodes, closed };
        if free.iter().all(|&f| f) {
            out_chains.push(mk(ring, true));
            continue;
        }
        // Start just after a clamped node so that chains do not wrap.
        let m = ring.len();
        let s0 = (0..m).find(|&k| !free[k]).unwrap();
        let mut cur = Vec::new();
        for d in 1..=m {
            let k = (s0 + d) % m;
            if free[k] {
                cur.push(ring[k]);
            } else if !cur.is_empty() {
                out_chains.push(mk(std::mem::take(&mut cur), false));
            }
        }
        if !cur.is_empty() {
            out_chains.push(mk(cur, false));
        }
    }
    out_chains
}

/// The coupling particles' state as a solid sends it to the fluid, any
/// solid: `particle(k)` is coupling particle k's position, velocity,
/// acceleration and current volume (the acceleration left out when
/// `omit_acceleration`); then each interface entry (chain, node, coupling
/// index) with its segment length and outward normal on the chain through
/// `positions` (Eq. 23). Each array allocated once, at its length.
pub fn coupling_kinematics(n: usize, omit_acceleration: bool, particle: impl Fn(usize) -> (V2, V2, V2, f64), iface: &[(usize, usize, u32)], chains: &[Chain], positions: &[V2]) -> SolidKinematics {
    let m = iface.len();
    let na = if omit_acceleration { 0 } else { n };
    let v = |len: usize| Vec::with_capacity(len);
    let mut k = SolidKinematics {
        x: v(n),
        y: v(n),
        vx: v(n),
        vy: v(n),
        ax: v(na),
        ay: v(na),
        volume: v(n),
        interface_index: Vec::with_capacity(m),
        normal_x: v(m),
        normal_y: v(m),
        segment_length: v(m),
        ..Default::default()
    };
    for i in 0..n {
        let (x, vel, a, volume) = particle(i);
        k.x.push(x.x);
        k.y.push(x.y);
        k.vx.push(vel.x);
        k.vy.push(vel.y);
        if !omit_acceleration {
            k.ax.push(a.x);
            k.ay.push(a.y);
        }
        k.volume.push(volume);
    }
    for &(c, node, ci) in iface {
        let (ds, nrm) = interface_segment(&chains[c], node, positions);
        if chains[c].corner[node] {
            k.corner_index.push(ci);
        }
        k.interface_index.push(ci);
        k.normal_x.push(nrm.x);
        k.normal_y.push(nrm.y);
        k.segment_length.push(ds);
    }
    k
}
