//! Particle lattices filling rectangles (boxes in 3-D).

/// Axis-aligned rectangle [x0, x1] x [y0, y1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    pub fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Rect { x0, y0, x1, y1 }
    }
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }
    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }
}

/// An axis-aligned box [lo, hi] in `D` dimensions (a rectangle in 2-D).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb<const D: usize> {
    pub lo: [f64; D],
    pub hi: [f64; D],
}

impl<const D: usize> Aabb<D> {
    /// Whether p is inside (the boundary counts as inside).
    pub fn contains(&self, p: &[f64; D]) -> bool {
        (0..D).all(|k| p[k] >= self.lo[k] && p[k] <= self.hi[k])
    }
    /// The box's extent along each axis.
    pub fn size(&self) -> [f64; D] {
        std::array::from_fn(|k| self.hi[k] - self.lo[k])
    }
    /// Positive and finite along every axis.
    pub fn is_solid(&self) -> bool {
        self.size().iter().all(|&w| w > 0.0 && w.is_finite())
    }
}

impl From<Rect> for Aabb<2> {
    fn from(r: Rect) -> Self {
        Aabb { lo: [r.x0, r.y0], hi: [r.x1, r.y1] }
    }
}

/// Points at cell centres of a lattice of spacing `dp` filling `b`:
/// lo + (i + 1/2) dp along each axis, x fastest, then y, then z.
pub fn fill_box<const D: usize>(b: &Aabb<D>, dp: f64) -> Vec<[f64; D]> {
    let n: [usize; D] = std::array::from_fn(|k| cells_across(b.hi[k] - b.lo[k], dp));
    lattice_points(n, |k, i| b.lo[k] + (i as f64 + 0.5) * dp)
}

/// Points tiling `b` exactly (see `tile_rect`), and the cell volume.
pub fn tile_box<const D: usize>(b: &Aabb<D>, dp: f64) -> (Vec<[f64; D]>, f64) {
    let n: [usize; D] = std::array::from_fn(|k| ((b.hi[k] - b.lo[k]) / dp).round().max(1.0) as usize);
    let d: [f64; D] = std::array::from_fn(|k| (b.hi[k] - b.lo[k]) / n[k] as f64);
    let mut cell = d[0];
    for k in 1..D {
        cell *= d[k];
    }
    (lattice_points(n, |k, i| b.lo[k] + (i as f64 + 0.5) * d[k]), cell)
}

/// The points of an n[0] x n[1] (x n[2]) lattice, coordinate k of index i
/// given by `at`, x fastest.
fn lattice_points<const D: usize>(n: [usize; D], at: impl Fn(usize, usize) -> f64) -> Vec<[f64; D]> {
    let total: usize = n.iter().product();
    let mut out = Vec::with_capacity(total);
    let mut idx = [0usize; D];
    for _ in 0..total {
        out.push(std::array::from_fn(|k| at(k, idx[k])));
        for k in 0..D {
            idx[k] += 1;
            if idx[k] < n[k] {
                break;
            }
            idx[k] = 0;
        }
    }
    out
}

/// The most lattice sites of spacing dp a solver's domain may hold: its cell
/// grid spans the domain (2-4 sites a cell, 12 bytes a cell), so this bounds
/// the grid to about 1 GB.
pub const MAX_DOMAIN_SITES: f64 = 2.0e8;

/// The most particles a solver takes: about 700 bytes each for a fluid
/// particle with its pair lists, so some 14 GB at this count (the largest
/// set-up here, the 1-million-particle dam break of the scaling benchmark,
/// has 1.03 million in a domain of 9.3 million sites).
pub const MAX_PARTICLES: f64 = 2.0e7;

/// Checks, before anything is allocated, that `domain` at spacing `dp` stays
/// within [`MAX_DOMAIN_SITES`] and that the `blocks` to be filled (fluid,
/// walls or bodies) hold at most [`MAX_PARTICLES`]; the error gives the count
/// and what to change.
pub fn check_lattice_size(domain: &Rect, blocks: &[Rect], dp: f64) -> Result<(), String> {
    let blocks: Vec<Aabb<2>> = blocks.iter().map(|&b| b.into()).collect();
    check_box_size(&Aabb::from(*domain), &blocks, dp)
}

/// `check_lattice_size` for boxes in `D` dimensions.
pub fn check_box_size<const D: usize>(domain: &Aabb<D>, blocks: &[Aabb<D>], dp: f64) -> Result<(), String> {
    // (Numbers as a person writes them: 1e-300, not its 300 digits.)
    let shown = |v: f64| if v == 0.0 || (1e-4..1e6).contains(&v.abs()) { format!("{v}") } else { format!("{v:e}") };
    let sites = |r: &Aabb<D>| r.size().iter().fold(1.0, |n, w| n * (w / dp));
    let d = sites(domain);
    if !(d.is_finite() && d <= MAX_DOMAIN_SITES) {
        let size: Vec<String> = domain.size().iter().map(|&w| shown(w)).collect();
        return Err(format!(
            "dp = {} puts {d:.3e} particle spacings in the {} m domain, more than the {MAX_DOMAIN_SITES:.0e} its cell grid is sized for: use a larger dp or a smaller domain",
            shown(dp),
            size.join(" x ")
        ));
    }
    let n: f64 = blocks.iter().map(sites).sum();
    if n > MAX_PARTICLES {
        return Err(format!("dp = {} fills the blocks with {n:.3e} particles, more than the {MAX_PARTICLES:.0e} a run is sized for (some 14 GB): use a larger dp", shown(dp)));
    }
    Ok(())
}

/// Number of lattice cells of size `dp` across `len`: rounded (so 0.6 / 0.01
/// is 60 despite round-off), but never overhanging `len` by more than dp / 4,
/// so that a block as wide as its tank (1.73 m at dp = 0.02: 86.5 cells) does
/// not put its last column on the wall face, half a spacing from the dummies.
pub fn cells_across(len: f64, dp: f64) -> usize {
    let n = (len / dp).round().max(0.0);
    let n = if n * dp > len + 0.25 * dp { n - 1.0 } else { n };
    n as usize
}

/// Points at cell centres of a lattice of spacing `dp` filling `r`:
/// x0 + (i + 1/2) dp, y0 + (j + 1/2) dp, row by row from the bottom.
pub fn fill_rect(r: &Rect, dp: f64) -> Vec<[f64; 2]> {
    fill_box(&Aabb::from(*r), dp)
}

/// Points tiling `r` exactly: round(width / dp) by round(height / dp) cells
/// (at least one each), the spacing stretched to fit, so that blocks which
/// share an edge leave no seam (a block 116.67 spacings wide filled at dp
/// would leave a gap of 0.67 dp at its end, which a fast particle can slip
/// through at a wall corner). Returns the points and the cell area.
pub fn tile_rect(r: &Rect, dp: f64) -> (Vec<[f64; 2]>, f64) {
    tile_box(&Aabb::from(*r), dp)
}

/// Which wall particles the fluid can ever reach: the fluid lives in the
/// part of the walls' bounding box (the tank) that no wall block covers and
/// that is connected to where the fluid starts; a wall particle farther than
/// `reach` (the kernel support) from all of that region never enters a fluid
/// particle's sum, so it need not be made. Walls drawn thicker than the
/// support (a case's fixed 0.0096 m at a finer dp) are trimmed to it this way,
/// exactly: the region is found by a flood fill on cells of dp / 2 and the
/// reach widened by dp / 2 to cover the cells' size.
pub fn walls_within_reach(fluid: &[[f64; 2]], blocks: &[crate::Shape], wall: &[[f64; 2]], reach: f64, dp: f64) -> Vec<bool> {
    if blocks.is_empty() {
        return vec![true; wall.len()];
    }
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for b in blocks.iter().map(|b| b.bounds()) {
        (x0, y0, x1, y1) = (x0.min(b.x0), y0.min(b.y0), x1.max(b.x1), y1.max(b.y1));
    }
    let cs = 0.5 * dp;
    let nx = ((x1 - x0) / cs).ceil().max(1.0) as usize;
    let ny = ((y1 - y0) / cs).ceil().max(1.0) as usize;
    let centre = |i: usize, j: usize| (x0 + (i as f64 + 0.5) * cs, y0 + (j as f64 + 0.5) * cs);
    let blocked: Vec<bool> = (0..nx * ny)
        .map(|c| {
            let (x, y) = centre(c % nx, c / nx);
            // outside the box (the last row and column may overhang it) counts as wall
            x > x1 || y > y1 || blocks.iter().any(|b| b.contains(x, y))
        })
        .collect();
    // Flood fill (4-connected) from the cells the fluid starts in.
    let mut reached = vec![false; nx * ny];
    let mut stack = Vec::new();
    for p in fluid {
        let (fi, fj) = ((p[0] - x0) / cs, (p[1] - y0) / cs);
        if fi >= 0.0 && fj >= 0.0 && (fi as usize) < nx && (fj as usize) < ny {
            let c = fj as usize * nx + fi as usize;
            if !blocked[c] && !reached[c] {
                reached[c] = true;
                stack.push(c);
            }
        }
    }
    while let Some(c) = stack.pop() {
        let (i, j) = (c % nx, c / nx);
        let mut visit = |n: usize| {
            if !blocked[n] && !reached[n] {
                reached[n] = true;
                stack.push(n);
            }
        };
        if i > 0 {
            visit(c - 1);
        }
        if i + 1 < nx {
            visit(c + 1);
        }
        if j > 0 {
            visit(c - nx);
        }
        if j + 1 < ny {
            visit(c + nx);
        }
    }
    let r = reach + 0.5 * dp;
    let k = (r / cs).ceil() as i64 + 1;
    wall.iter()
        .map(|p| {
            let (ci, cj) = (((p[0] - x0) / cs).floor() as i64, ((p[1] - y0) / cs).floor() as i64);
            for j in (cj - k).max(0)..=(cj + k).min(ny as i64 - 1) {
                for i in (ci - k).max(0)..=(ci + k).min(nx as i64 - 1) {
                    let c = j as usize * nx + i as usize;
                    if reached[c] {
                        let (x, y) = centre(i as usize, j as usize);
                        if (x - p[0]).powi(2) + (y - p[1]).powi(2) <= r * r {
                            return true;
                        }
                    }
                }
            }
            false
        })
        .collect()
}

/// `walls_within_reach` in 3-D, for walls that are boxes and extruded
/// shapes (`blocked` says whether a point lies in one; `bounds` is the
/// walls' bounding box): the region the fluid can be in is flood-filled
/// (6-connected) on cells of dp / 2 from where the fluid starts, dilated by
/// the reach (plus the cells' size) as a cube, one axis at a time, and a
/// wall particle is kept if its cell lies in the dilation. The cube holds
/// the sphere of the reach, so every particle within reach is kept (and a
/// few beyond it, at the cube's corners).
pub fn walls_within_reach_3d(fluid: &[[f64; 3]], bounds: &Aabb<3>, blocked: impl Fn([f64; 3]) -> bool + Sync, wall: &[[f64; 3]], reach: f64, dp: f64) -> Vec<bool> {
    let cs = 0.5 * dp;
    let n: [usize; 3] = std::array::from_fn(|a| ((bounds.hi[a] - bounds.lo[a]) / cs).ceil().max(1.0) as usize);
    let index = |i: [usize; 3]| (i[2] * n[1] + i[1]) * n[0] + i[0];
    let cell_of = |p: &[f64; 3]| -> Option<[usize; 3]> {
        let f: [f64; 3] = std::array::from_fn(|a| (p[a] - bounds.lo[a]) / cs);
        (0..3).all(|a| f[a] >= 0.0 && (f[a] as usize) < n[a]).then(|| std::array::from_fn(|a| f[a] as usize))
    };
    let total = n[0] * n[1] * n[2];
    use rayon::prelude::*;
    let closed: Vec<bool> = (0..total)
        .into_par_iter()
        .with_min_len(4096)
        .map(|c| {
            let i = [c % n[0], (c / n[0]) % n[1], c / (n[0] * n[1])];
            let x: [f64; 3] = std::array::from_fn(|a| bounds.lo[a] + (i[a] as f64 + 0.5) * cs);
            // (The last cells may overhang the box: they count as wall.)
            (0..3).any(|a| x[a] > bounds.hi[a]) || blocked(x)
        })
        .collect();
    let mut reached = vec![false; total];
    let mut stack = Vec::new();
    for c in fluid.iter().filter_map(cell_of).map(index) {
        if !closed[c] && !reached[c] {
            reached[c] = true;
            stack.push(c);
        }
    }
    let stride = [1, n[0], n[0] * n[1]];
    while let Some(c) = stack.pop() {
        let i = [c % n[0], (c / n[0]) % n[1], c / (n[0] * n[1])];
        for a in 0..3 {
            for (ok, nb) in [(i[a] > 0, c.wrapping_sub(stride[a])), (i[a] + 1 < n[a], c + stride[a])] {
                if ok && !closed[nb] && !reached[nb] {
                    reached[nb] = true;
                    stack.push(nb);
                }
            }
        }
    }
    // Dilation by k cells along each axis in turn: a cell is in it if a
    // reached cell lies within k along that axis of one in the last pass.
    let k = ((reach + 0.5 * dp) / cs).ceil() as usize + 1;
    let mut near = reached;
    for a in 0..3 {
        let mut out = vec![false; total];
        for c in 0..total {
            if near[c] {
                let ia = (c / stride[a]) % n[a];
                let base = c - ia * stride[a];
                for j in ia.saturating_sub(k)..=(ia + k).min(n[a] - 1) {
                    out[base + j * stride[a]] = true;
                }
            }
        }
        near = out;
    }
    wall.iter().map(|p| cell_of(p).is_none_or(|i| near[index(i)])).collect()
}

/// Wall blocks of an open-topped tank with interior [0, width] x [0, height]
/// translated by `origin`: `layers` rows of particles on the left, right and
/// bottom (corners filled), as dummy particles for the fluid.
pub fn tank_walls(origin: [f64; 2], width: f64, height: f64, dp: f64, layers: usize) -> Vec<Rect> {
    let t = layers as f64 * dp;
    let (x0, y0) = (origin[0], origin[1]);
    vec![Rect::new(x0 - t, y0 - t, x0, y0 + height), Rect::new(x0 + width, y0 - t, x0 + width + t, y0 + height), Rect::new(x0, y0 - t, x0 + width, y0)]
}

/// Layers of dummy particles needed to fill a kernel support: ceil(support / dp), at least 3.
pub fn wall_layers(support: f64, dp: f64) -> usize {
    ((support / dp - 1e-9).ceil() as usize).max(3)
}

/// Why a point moving at (vx, vy) has left the run's bounds, if it has: a
/// NaN or infinite state, a position outside `domain`, or a speed above
/// `c` (the solids' blow-up checks).
pub fn out_of_bounds(x: f64, y: f64, vx: f64, vy: f64, domain: &Rect, c: f64) -> Option<String> {
    out_of_bounds_at(&[x, y], &[vx, vy], &Aabb::from(*domain), c)
}

/// `out_of_bounds` in `D` dimensions: position x, velocity v.
pub fn out_of_bounds_at<const D: usize>(x: &[f64; D], v: &[f64; D], domain: &Aabb<D>, c: f64) -> Option<String> {
    let speed = if D == 2 { v[0].hypot(v[1]) } else { v.iter().map(|c| c * c).sum::<f64>().sqrt() };
    if !(x.iter().all(|c| c.is_finite()) && speed.is_finite()) {
        Some("NaN or infinite state".to_string())
    } else if !domain.contains(x) {
        Some(format!("left the domain at ({})", x.iter().map(|c| format!("{c:.6}")).collect::<Vec<_>>().join(", ")))
    } else if speed > c {
        Some(format!("speed {speed:.4} m/s above the sound speed {c:.4} m/s"))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn only_wall_beyond_the_fluids_reach_is_trimmed() {
        // The obstacle tank (walls 8 layers thick at dp 0.0012, a gap in the
        // floor where the obstacle is clamped): with a support of 3.99 dp the
        // rows at 0.5 .. 3.5 dp from a face the fluid can reach stay, the rows
        // from 4.5 dp on go, the outer faces included.
        let dp = 0.0012;
        let blocks = [Rect::new(-0.0096, -0.0096, 0.0, 0.584), Rect::new(0.584, -0.0096, 0.5936, 0.584), Rect::new(0.0, -0.0096, 0.292, 0.0), Rect::new(0.304, -0.0096, 0.584, 0.0)];
        let fluid = fill_rect(&Rect::new(0.0, 0.0, 0.146, 0.292), dp);
        let wall: Vec<[f64; 2]> = blocks.iter().flat_map(|b| tile_rect(b, dp).0).collect();
        let shapes: Vec<crate::Shape> = blocks.iter().map(|&b| crate::Shape::Rect(b)).collect();
        let keep = walls_within_reach(&fluid, &shapes, &wall, 3.0 * 1.33 * dp, dp);
        let depth = |p: &[f64; 2]| {
            // distance to the tank's inside (x in [0, 0.584], y >= 0) or to the gap
            let dx = (-p[0]).max(p[0] - 0.584).max(0.0);
            let dy = (-p[1]).max(0.0);
            let d_in = (dx * dx + dy * dy).sqrt();
            let d_gap = if p[1] < 0.0 { (0.292 - p[0]).max(p[0] - 0.304).max(0.0) } else { f64::MAX };
            d_in.min(d_gap)
        };
        for (p, &k) in wall.iter().zip(&keep) {
            let d = depth(p);
            assert_eq!(k, d < 4.0 * dp, "wall particle at {p:?}, depth {} dp", d / dp);
        }
        let kept = keep.iter().filter(|&&k| k).count();
        assert!(kept < wall.len() * 6 / 10, "{kept} of {}", wall.len());
    }

    #[test]
    fn tiles_leave_no_seam() {
        let (p, area) = tile_rect(&Rect::new(0.304, -0.0096, 0.584, 0.0), 0.0024);
        assert_eq!(p.len(), 117 * 4);
        let dx = 0.28 / 117.0;
        assert!((area - dx * 0.0024).abs() < 1e-15);
        // the last column sits half a (stretched) spacing from the block's end
        assert!((p.iter().map(|q| q[0]).fold(0.0, f64::max) - (0.584 - 0.5 * dx)).abs() < 1e-12);
    }

    use super::*;
    #[test]
    fn a_lattice_too_fine_for_its_spacing_is_refused_with_the_count() {
        let d = Rect::new(0.0, 0.0, 4.0, 3.0);
        let column = [Rect::new(0.0, 0.0, 1.0, 2.0)];
        assert!(check_lattice_size(&d, &column, 0.00141).is_ok());
        // The domain's grid first, then the particles.
        let e = check_lattice_size(&d, &column, 1e-6).unwrap_err();
        assert!(e.contains("1.200e13") && e.contains("domain"), "{e}");
        assert!(check_lattice_size(&d, &column, 1e-300).is_err());
        let e = check_lattice_size(&d, &column, 3e-4).unwrap_err();
        assert!(e.contains("2.222e7 particles"), "{e}");
        assert!(check_lattice_size(&d, &column, 4e-4).is_ok());
    }

    #[test]
    fn never_overhangs_by_more_than_a_quarter_spacing() {
        assert_eq!(cells_across(1.73, 0.02), 86);
        assert_eq!(cells_across(0.146, 0.0024), 61);
        assert_eq!(cells_across(0.6, 0.01), 60);
        assert_eq!(cells_across(0.083, 0.001), 83);
    }

    #[test]
    fn fills_with_rounded_counts() {
        let p = fill_rect(&Rect::new(0.0, 0.0, 0.6, 0.3), 0.01);
        assert_eq!(p.len(), 60 * 30);
        assert!((p[0][0] - 0.005).abs() < 1e-15);
        assert!((p.last().unwrap()[1] - 0.295).abs() < 1e-12);
    }
}
