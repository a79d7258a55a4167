//! The outlines of shaped bodies (their lattice's outer layer traced, the
//! interface of Eq. 23) and the clamps' regions and the particles they hold;
//! a rectangle's ring and the chains are `crate::interface`'s.

use super::*;
use sph::Shape;

/// A body's region: its shape (contract 1.3) or its rectangle.
pub(super) fn body_shape(b: &cosim_proto::SolidBody) -> Option<Shape> {
    match b.shape.as_ref().and_then(|s| s.kind.as_ref()) {
        Some(k) => Some(cosim_serve::shape(k)),
        None => rect(&b.rect).map(Shape::Rect),
    }
}

/// The outer layer of a body of any shape filled on the lattice `pts`
/// (first particle `first`), counter-clockwise as `outer_ring`'s, found by
/// walking the boundary edges of its lattice cells with the body on the
/// left: each edge's cell in turn, repeats dropped. Its corners are
/// `polygon_corners` (a circle has none).
pub(super) fn traced_ring(shape: &Shape, pts: &[[f64; 2]], first: usize, dp: f64) -> (Vec<usize>, Vec<usize>) {
    use std::collections::HashMap;
    let b = shape.bounds();
    let cell = |p: &[f64; 2]| (((p[0] - b.x0) / dp).floor() as i64, ((p[1] - b.y0) / dp).floor() as i64);
    let index: HashMap<(i64, i64), usize> = pts.iter().enumerate().map(|(k, p)| (cell(p), k)).collect();
    let filled = |c: (i64, i64)| index.contains_key(&c);
    // Directed boundary edges, counter-clockwise around each cell: from a
    // lattice vertex to the next, with the cell that owns the edge.
    let mut next: HashMap<(i64, i64), ((i64, i64), usize)> = HashMap::new();
    for (k, p) in pts.iter().enumerate() {
        let (i, j) = cell(p);
        for ((di, dj), from, to) in [((0, -1), (i, j), (i + 1, j)), ((1, 0), (i + 1, j), (i + 1, j + 1)), ((0, 1), (i + 1, j + 1), (i, j + 1)), ((-1, 0), (i, j + 1), (i, j))] {
            if !filled((i + di, j + dj)) {
                next.entry(from).or_insert((to, k));
            }
        }
    }
    // Start at the lower-left cell's bottom edge, as outer_ring does.
    let start = pts.iter().enumerate().map(|(k, p)| (cell(p), k)).min_by_key(|&((i, j), _)| (j, i)).map(|((i, j), _)| (i, j)).unwrap_or((0, 0));
    let mut ring: Vec<usize> = Vec::new();
    let mut seen = vec![false; pts.len()];
    let mut at = start;
    for _ in 0..next.len() {
        let Some(&(to, k)) = next.get(&at) else { break };
        if !seen[k] {
            seen[k] = true;
            ring.push(k);
        }
        at = to;
        if at == start {
            break;
        }
    }
    let corners: Vec<usize> = polygon_corners(shape, pts, &ring);
    // The walk visits every cell of a staircase step; its outer cell, whose
    // neighbours along the walk are diagonal to each other, is dropped, so
    // that a slope or an arc is an 8-connected layer whose chords and
    // segment lengths follow it (the body's corners stay).
    let m = ring.len();
    let mut kept: Vec<usize> = Vec::with_capacity(m);
    for q in 0..m {
        let (a, c) = (cell(&pts[*kept.last().unwrap_or(&ring[m - 1])]), cell(&pts[ring[(q + 1) % m]]));
        let diagonal = (a.0 - c.0).abs() == 1 && (a.1 - c.1).abs() == 1;
        if m < 8 || q == 0 || corners.contains(&ring[q]) || !diagonal {
            kept.push(ring[q]);
        }
    }
    let ring = kept;
    (ring.into_iter().map(|k| first + k).collect(), corners.into_iter().map(|k| first + k).collect())
}

/// The particles of the outer layer `ring` nearest a polygon's vertices
/// that turn by more than 45 degrees.
fn polygon_corners(shape: &Shape, pts: &[[f64; 2]], ring: &[usize]) -> Vec<usize> {
    match shape {
        Shape::Polygon(v) => (0..v.len())
            .filter(|&q| {
                let (a, o, c) = (v[(q + v.len() - 1) % v.len()], v[q], v[(q + 1) % v.len()]);
                let (e1, e2) = ([o[0] - a[0], o[1] - a[1]], [c[0] - o[0], c[1] - o[1]]);
                let cos = (e1[0] * e2[0] + e1[1] * e2[1]) / ((e1[0].hypot(e1[1])) * (e2[0].hypot(e2[1])));
                cos < std::f64::consts::FRAC_1_SQRT_2
            })
            .filter_map(|q| ring.iter().copied().min_by(|&x, &y| dist2(&pts[x], &v[q]).total_cmp(&dist2(&pts[y], &v[q]))))
            .collect(),
        _ => Vec::new(),
    }
}

fn dist2(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// A clamp's region: its shape (contract 1.3) or its rectangle.
pub(super) fn clamp_shape(c: &cosim_proto::Clamp) -> Option<Shape> {
    match c.shape.as_ref().and_then(|s| s.kind.as_ref()) {
        Some(k) => Some(cosim_serve::shape(k)),
        None => rect(&c.region).map(Shape::Rect),
    }
}

/// Which particles the clamps hold; a clamp that holds none is refused.
pub(super) fn clamp(cfg: &SolidConfig, x0: &[V2]) -> Result<Vec<bool>, SolidError> {
    let n = x0.len();
    let mut clamped = vec![false; n];
    for (c, cl) in cfg.clamps.iter().enumerate() {
        let r = clamp_shape(cl).ok_or_else(|| SolidError::Config(format!("clamps[{c}]: region or shape missing")))?;
        if let Some(why) = r.invalid() {
            return Err(SolidError::Config(format!("clamps[{c}]: {why}")));
        }
        let mut any = false;
        for i in 0..n {
            if r.contains(x0[i].x, x0[i].y) {
                clamped[i] = true;
                any = true;
            }
        }
        if !any {
            return Err(SolidError::Config(format!("clamps[{c}] {r:?} holds no solid particle")));
        }
    }
    Ok(clamped)
}
