//! The reference configuration's neighbours (total Lagrangian: found once):
//! each particle's list with kernel values and gradients, the gradient
//! weights of Eq. 14/19, and across a periodic axis each bond's image.

use super::*;

/// The reference neighbour lists (each sorted by neighbour) with kernel
/// values and gradients, and the grid they were found with.
pub(super) struct Reference<const D: usize> {
    pub start: Vec<usize>,
    pub pairs: Vec<RefPair<D>>,
    pub grid: CellGrid<D>,
    /// The reference positions by axis.
    pub xs: [Vec<f64>; D],
}

/// Along a periodic axis the grid tiles the domain's period and a pair is
/// taken at its nearest image.
pub(super) fn reference_pairs<const D: usize>(kernel: &Kernel, x0: &[Vector<D>], body_of: &[u16], vol0: &[f64], periodic: [bool; D], domain: &Aabb<D>) -> Reference<D> {
    let (n, s) = (x0.len(), kernel.support());
    let (mut lo, mut hi) = x0.iter().fold(([f64::MAX; D], [f64::MIN; D]), |(lo, hi), p| (std::array::from_fn(|k| lo[k].min(p[k])), std::array::from_fn(|k| hi[k].max(p[k]))));
    let mut grid = if periodic.iter().any(|&p| p) {
        for a in (0..D).filter(|&a| periodic[a]) {
            (lo[a], hi[a]) = (domain.lo[a], domain.hi[a]);
        }
        CellGrid::with_periods(lo, hi, s, 1, periodic)
    } else {
        CellGrid::new(lo, hi, s)
    };
    let xs: [Vec<f64>; D] = std::array::from_fn(|k| x0.iter().map(|p| p[k]).collect());
    let pos = sph::math::slices(&xs);
    grid.rebuild(pos);
    let mut start = vec![0usize; n + 1];
    let mut pairs = Vec::new();
    for i in 0..n {
        let mut list = Vec::new();
        grid.for_each_neighbour(std::array::from_fn(|k| xs[k][i]), s * s, pos, |j, d, r2| {
            if j != i && body_of[j] == body_of[i] {
                let (w, gf) = kernel.w_and_grad_factor_r2(r2);
                let grad = Vector::<D>::from_fn(|k, _| gf * d[k]);
                list.push(RefPair { j: j as u32, grad, gi: grad, gj: grad, w, dx0: Vector::<D>::from_fn(|k, _| -d[k]), vol_j: vol0[j] });
            }
        });
        list.sort_by_key(|q| q.j);
        pairs.extend(list);
        start[i + 1] = pairs.len();
    }
    Reference { start, pairs, grid, xs }
}

/// Gradient weights g_ij of Eq. 14/19 (see RefPair): the paper's grad W, the
/// Bonet-Lok corrected B_i grad W, or the second-order ones; then
/// g_j = -g_ji from the reverse pair (lists are sorted by j).
pub(super) fn gradient_weights<const D: usize>(cfg: &SolidConfig, h: f64, r: &mut Reference<D>) -> Result<(), SolidError> {
    let (start, pairs) = (&r.start, &mut r.pairs);
    let n = start.len() - 1;
    if cfg.tlsph_options().second_order_gradient {
        for i in 0..n {
            let list = &mut pairs[start[i]..start[i + 1]];
            let g = crate::forces::quadratic_gradient_weights(list, h).ok_or_else(|| SolidError::Config(format!("second-order gradient singular at particle {i} (too few neighbours)")))?;
            for (q, g) in list.iter_mut().zip(g) {
                q.gi = g;
            }
        }
    } else if cfg.tlsph_options().kernel_correction {
        for i in 0..n {
            let list = &mut pairs[start[i]..start[i + 1]];
            let mut m = Matrix::<D>::zeros();
            for q in list.iter() {
                m += q.dx0 * q.grad.transpose() * q.vol_j;
            }
            let b = m.try_inverse().map(|mi| mi.transpose()).ok_or_else(|| SolidError::Config(format!("kernel correction singular at particle {i}")))?;
            for q in list.iter_mut() {
                q.gi = b * q.grad;
            }
        }
    }
    if cfg.tlsph_options().second_order_gradient || cfg.tlsph_options().kernel_correction {
        let gij: Vec<Vector<D>> = pairs.iter().map(|q| q.gi).collect();
        for i in 0..n {
            for k in start[i]..start[i + 1] {
                let j = pairs[k].j as usize;
                let r = &pairs[start[j]..start[j + 1]];
                let kk = r.binary_search_by_key(&(i as u32), |q| q.j).map_err(|_| SolidError::Config(format!("neighbour list not symmetric at particles {i}, {j}")))?;
                pairs[k].gj = -gij[start[j] + kk];
            }
        }
    }
    Ok(())
}

/// Per bond, what takes neighbour j to its image nearest i: a whole number
/// of periods along each periodic axis (zero for most bonds).
pub(super) fn image_shifts<const D: usize>(r: &Reference<D>, x0: &[Vector<D>], domain: &Aabb<D>, periodic: [bool; D]) -> Vec<Vector<D>> {
    let n = r.start.len() - 1;
    let mut out = Vec::with_capacity(r.pairs.len());
    for i in 0..n {
        for q in &r.pairs[r.start[i]..r.start[i + 1]] {
            let off = x0[i] + q.dx0 - x0[q.j as usize];
            out.push(Vector::<D>::from_fn(|a, _| {
                let len = domain.hi[a] - domain.lo[a];
                if periodic[a] { (off[a] / len).round() * len } else { 0.0 }
            }));
        }
    }
    out
}

