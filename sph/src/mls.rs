//! Reading a particle field at a point: the linear moving-least-squares fit
//! that the probes at a point use (`Probe.interpolate` in the contract).

use nalgebra::{DMatrix, DVector};

/// The weights w_j of a linear moving-least-squares fit at a point, from
/// neighbours at offsets (dx_j, dy_j) = x_j - x with kernel weights k_j:
/// sum_j w_j f_j is the value at the point of the plane fitted to the f_j in
/// the k-weighted least-squares sense, so any field linear in space is read
/// exactly, inside the particles or outside them (a surface point). `scale`
/// (the smoothing length) keeps the moment matrix well scaled. Returns false,
/// leaving `out` empty, when the neighbours do not fix a plane: fewer than
/// three, or (nearly) all on one line.
pub fn linear_weights(neighbours: &[(f64, f64, f64)], scale: f64, out: &mut Vec<f64>) -> bool {
    fit(neighbours, scale, |x, y| DVector::from_column_slice(&[1.0, x, y]), out)
}

/// As `linear_weights` with a quadratic basis: exact for any field
/// quadratic in space (a bent beam's displacement), from at least six
/// neighbours that fix a conic.
pub fn quadratic_weights(neighbours: &[(f64, f64, f64)], scale: f64, out: &mut Vec<f64>) -> bool {
    fit(neighbours, scale, |x, y| DVector::from_column_slice(&[1.0, x, y, x * x, x * y, y * y]), out)
}

fn fit(neighbours: &[(f64, f64, f64)], scale: f64, basis: impl Fn(f64, f64) -> DVector<f64>, out: &mut Vec<f64>) -> bool {
    out.clear();
    let p = |dx: f64, dy: f64| basis(dx / scale, dy / scale);
    let n = p(0.0, 0.0).len();
    let mut m = DMatrix::<f64>::zeros(n, n);
    for &(dx, dy, k) in neighbours {
        let q = p(dx, dy);
        m += k * &q * q.transpose();
    }
    // The basis is fixed when the moment matrix is far from singular.
    let e = m.clone().symmetric_eigenvalues();
    let (lo, hi) = (e.min(), e.max());
    if neighbours.len() < n || !(hi > 0.0) || lo < 1e-10 * hi {
        return false;
    }
    let Some(c) = m.try_inverse().map(|mi| mi.column(0).into_owned()) else { return false };
    out.extend(neighbours.iter().map(|&(dx, dy, k)| k * c.dot(&p(dx, dy))));
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear field is read exactly at a point inside a lattice, at its
    /// corner and outside it (dp / 2 beyond its last row, a surface point);
    /// three particles on a line are refused.
    #[test]
    fn linear_fields_are_read_exactly() {
        let f = |x: f64, y: f64| 3.0 - 2.0 * x + 0.5 * y;
        let dp = 0.1;
        let pts: Vec<(f64, f64)> = (0..5).flat_map(|i| (0..4).map(move |j| ((i as f64 + 0.5) * dp, (j as f64 + 0.5) * dp))).collect();
        let mut w = Vec::new();
        for (x, y) in [(0.23, 0.17), (0.0, 0.0), (0.5, 0.2), (0.25, 0.4)] {
            let nb: Vec<(f64, f64, f64)> = pts.iter().map(|&(px, py)| (px - x, py - y, (-((px - x).powi(2) + (py - y).powi(2)) / (1.3 * dp).powi(2)).exp())).filter(|n| n.2 > 1e-4).collect();
            assert!(linear_weights(&nb, 1.3 * dp, &mut w), "({x}, {y})");
            let v: f64 = nb.iter().zip(&w).map(|(n, w)| w * f(x + n.0, y + n.1)).sum();
            assert!((v - f(x, y)).abs() < 1e-12, "({x}, {y}): {v} vs {}", f(x, y));
        }
        let line: Vec<(f64, f64, f64)> = (0..3).map(|i| (i as f64 * dp, 0.0, 1.0)).collect();
        assert!(!linear_weights(&line, dp, &mut w) && w.is_empty());
        // The quadratic fit reads a quadratic field exactly, outside the lattice too.
        let q = |x: f64, y: f64| f(x, y) + 4.0 * x * x - 3.0 * x * y + 2.0 * y * y;
        for (x, y) in [(0.23, 0.17), (0.0, 0.0), (0.55, 0.2)] {
            let nb: Vec<(f64, f64, f64)> = pts.iter().map(|&(px, py)| (px - x, py - y, (-((px - x).powi(2) + (py - y).powi(2)) / (1.3 * dp).powi(2)).exp())).filter(|n| n.2 > 1e-4).collect();
            assert!(quadratic_weights(&nb, 1.3 * dp, &mut w), "({x}, {y})");
            let v: f64 = nb.iter().zip(&w).map(|(n, w)| w * q(x + n.0, y + n.1)).sum();
            assert!((v - q(x, y)).abs() < 1e-10, "({x}, {y}): {v} vs {}", q(x, y));
        }
    }
}
