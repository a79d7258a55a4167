//! The nine-node Lagrange quadrilateral on a square cell of side dp:
//! nodes at the corners, the mid-sides and the centre, biquadratic shape
//! functions, 3 x 3 Gauss-Legendre quadrature. Every element of the mesh is
//! the same square in the reference configuration, so the shape-function
//! gradients at the Gauss points are computed once.

use nalgebra::Vector2;

pub type V2 = Vector2<f64>;

/// Local node k = 3 b + a sits at natural coordinates (a - 1, b - 1), a, b in 0..3.
pub const NODES: usize = 9;
pub const GAUSS: usize = 9;

/// 1-D quadratic shape functions on [-1, 1] at nodes -1, 0, 1, and their derivatives.
fn n1(xi: f64) -> [f64; 3] {
    [0.5 * xi * (xi - 1.0), 1.0 - xi * xi, 0.5 * xi * (xi + 1.0)]
}
fn dn1(xi: f64) -> [f64; 3] {
    [xi - 0.5, -2.0 * xi, xi + 0.5]
}

/// Shape functions at natural coordinates (xi, eta).
pub fn shape(xi: f64, eta: f64) -> [f64; NODES] {
    let (nx, ny) = (n1(xi), n1(eta));
    std::array::from_fn(|k| nx[k % 3] * ny[k / 3])
}

/// Reference gradients dN/dX at (xi, eta) for a cell of side dp.
pub fn gradients(xi: f64, eta: f64, dp: f64) -> [V2; NODES] {
    let (nx, ny, dx, dy) = (n1(xi), n1(eta), dn1(xi), dn1(eta));
    let s = 2.0 / dp;
    std::array::from_fn(|k| V2::new(dx[k % 3] * ny[k / 3] * s, nx[k % 3] * dy[k / 3] * s))
}

/// The element's quadrature: gradients and weight (w_g det J) at each Gauss point.
#[derive(Clone, Debug)]
pub struct Quadrature {
    pub grad: [[V2; NODES]; GAUSS],
    pub weight: [f64; GAUSS],
    /// The Gauss point at the centre (xi = eta = 0), where the particle sits.
    pub centre: usize,
}

impl Quadrature {
    pub fn new(dp: f64) -> Self {
        let r = (0.6f64).sqrt();
        let (pts, w) = ([-r, 0.0, r], [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0]);
        let det = 0.25 * dp * dp;
        Quadrature { grad: std::array::from_fn(|g| gradients(pts[g % 3], pts[g / 3], dp)), weight: std::array::from_fn(|g| w[g % 3] * w[g / 3] * det), centre: 4 }
    }
}

/// Share of the element's mass at each node: the row sums of the consistent
/// mass matrix, (1/6, 4/6, 1/6) in each direction, all positive.
pub fn lumped_share(k: usize) -> f64 {
    let s = [1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0];
    s[k % 3] * s[k / 3]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_functions_interpolate_quadratics_exactly() {
        // Partition of unity, nodal values, and x^2 y reproduced.
        let node = |k: usize| ((k % 3) as f64 - 1.0, (k / 3) as f64 - 1.0);
        for (xi, eta) in [(0.3, -0.7), (-1.0, 1.0), (0.0, 0.25)] {
            let n = shape(xi, eta);
            assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            let f: f64 = (0..NODES).map(|k| n[k] * node(k).0.powi(2) * node(k).1).sum();
            assert!((f - xi * xi * eta).abs() < 1e-14);
        }
        let q = Quadrature::new(0.5);
        assert!((q.weight.iter().sum::<f64>() - 0.25).abs() < 1e-15, "the weights sum to the cell's area");
        // The gradients of X itself are the identity at every Gauss point.
        for g in 0..GAUSS {
            let xs: V2 = (0..NODES).map(|k| q.grad[g][k] * (node(k).0 * 0.25)).sum();
            assert!((xs - V2::new(1.0, 0.0)).norm() < 1e-14);
        }
        assert!(((0..NODES).map(lumped_share).sum::<f64>() - 1.0).abs() < 1e-15);
    }
}
