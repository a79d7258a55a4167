//! Reading a particle field at a point: the linear moving-least-squares fit
//! that the probes at a point use (`Probe.interpolate` in the contract).

use nalgebra::{DMatrix, DVector};

/// The weights w_j of a linear moving-least-squares fit at a point, from
/// neighbours at offsets d_j = x_j - x with kernel weights k_j: sum_j w_j f_j
/// is the value at the point of the plane (a linear function) fitted to the
/// f_j in the k-weighted least-squares sense, so any field linear in space is
/// read exactly, inside the particles or outside them (a surface point).
/// `scale` (the smoothing length) keeps the moment matrix well scaled.
/// Returns false, leaving `out` empty, when the neighbours do not fix a
/// plane: fewer than D + 1, or (nearly) all on one line (one plane in 3-D).
pub fn linear_weights<const D: usize>(neighbours: &[([f64; D], f64)], scale: f64, out: &mut Vec<f64>) -> bool {
    fit(
        neighbours,
        scale,
        |d| {
            let mut b = vec![1.0];
            b.extend_from_slice(d);
            DVector::from_vec(b)
        },
        out,
    )
}

/// As `linear_weights` with a quadratic basis: exact for any field
/// quadratic in space (a bent beam's displacement), from at least six
/// neighbours that fix a conic (ten that fix a quadric in 3-D).
pub fn quadratic_weights<const D: usize>(neighbours: &[([f64; D], f64)], scale: f64, out: &mut Vec<f64>) -> bool {
    fit(
        neighbours,
        scale,
        |d| {
            let mut b = vec![1.0];
            b.extend_from_slice(d);
            for i in 0..D {
                for j in i..D {
                    b.push(d[i] * d[j]);
                }
            }
            DVector::from_vec(b)
        },
        out,
    )
}

fn fit<const D: usize>(neighbours: &[([f64; D], f64)], scale: f64, basis: impl Fn(&[f64; D]) -> DVector<f64>, out: &mut Vec<f64>) -> bool {
    out.clear();
    let p = |d: &[f64; D]| basis(&d.map(|v| v / scale));
    let n = p(&[0.0; D]).len();
    let mut m = DMatrix::<f64>::zeros(n, n);
    for (d, k) in neighbours {
        let q = p(d);
        m += *k * &q * q.transpose();
    }
    // The basis is fixed when the moment matrix is far from singular.
    let e = m.clone().symmetric_eigenvalues();
    let (lo, hi) = (e.min(), e.max());
    if neighbours.len() < n || !(hi > 0.0) || lo < 1e-10 * hi {
        return false;
    }
    let Some(c) = m.try_inverse().map(|mi| mi.column(0).into_owned()) else { return false };
    out.extend(neighbours.iter().map(|(d, k)| k * c.dot(&p(d))));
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
            let nb: Vec<([f64; 2], f64)> = pts.iter().map(|&(px, py)| ([px - x, py - y], (-((px - x).powi(2) + (py - y).powi(2)) / (1.3 * dp).powi(2)).exp())).filter(|n| n.1 > 1e-4).collect();
            assert!(linear_weights(&nb, 1.3 * dp, &mut w), "({x}, {y})");
            let v: f64 = nb.iter().zip(&w).map(|(n, w)| w * f(x + n.0[0], y + n.0[1])).sum();
            assert!((v - f(x, y)).abs() < 1e-12, "({x}, {y}): {v} vs {}", f(x, y));
        }
        let line: Vec<([f64; 2], f64)> = (0..3).map(|i| ([i as f64 * dp, 0.0], 1.0)).collect();
        assert!(!linear_weights(&line, dp, &mut w) && w.is_empty());
        // The quadratic fit reads a quadratic field exactly, outside the lattice too.
        let q = |x: f64, y: f64| f(x, y) + 4.0 * x * x - 3.0 * x * y + 2.0 * y * y;
        for (x, y) in [(0.23, 0.17), (0.0, 0.0), (0.55, 0.2)] {
            let nb: Vec<([f64; 2], f64)> = pts.iter().map(|&(px, py)| ([px - x, py - y], (-((px - x).powi(2) + (py - y).powi(2)) / (1.3 * dp).powi(2)).exp())).filter(|n| n.1 > 1e-4).collect();
            assert!(quadratic_weights(&nb, 1.3 * dp, &mut w), "({x}, {y})");
            let v: f64 = nb.iter().zip(&w).map(|(n, w)| w * q(x + n.0[0], y + n.0[1])).sum();
            assert!((v - q(x, y)).abs() < 1e-10, "({x}, {y}): {v} vs {}", q(x, y));
        }
    }
}
