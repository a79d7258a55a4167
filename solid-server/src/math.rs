//! The dimension in one place: the solid's vectors and matrices for `D` = 2
//! or 3 (nalgebra's static types), so that every equation is written once.

use nalgebra::{SMatrix, SVector};

pub type Vector<const D: usize> = SVector<f64, D>;
pub type Matrix<const D: usize> = SMatrix<f64, D, D>;
pub type V2 = Vector<2>;
pub type M2 = Matrix<2>;

/// det M by nalgebra's own 2x2 and 3x3 formulas (its `determinant` needs a
/// bound a const-generic D cannot state), so 2-D results keep their bits.
#[inline(always)]
pub fn det<const D: usize>(m: &Matrix<D>) -> f64 {
    if D == 2 {
        m[(0, 0)] * m[(1, 1)] - m[(1, 0)] * m[(0, 1)]
    } else {
        let (m11, m12, m13) = (m[(0, 0)], m[(0, 1)], m[(0, 2)]);
        let (m21, m22, m23) = (m[(1, 0)], m[(1, 1)], m[(1, 2)]);
        let (m31, m32, m33) = (m[(2, 0)], m[(2, 1)], m[(2, 2)]);
        let minor_m12_m23 = m22 * m33 - m32 * m23;
        let minor_m11_m23 = m21 * m33 - m31 * m23;
        let minor_m11_m22 = m21 * m32 - m31 * m22;
        m11 * minor_m12_m23 - m12 * minor_m11_m23 + m13 * minor_m11_m22
    }
}

/// The vector of the components `c`.
#[inline(always)]
pub fn vector<const D: usize>(c: [f64; D]) -> Vector<D> {
    Vector::<D>::from(c)
}

/// The components of v.
#[inline(always)]
pub fn array<const D: usize>(v: &Vector<D>) -> [f64; D] {
    std::array::from_fn(|k| v[k])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn det_is_nalgebras() {
        let m2 = M2::new(1.3, -0.2, 0.7, 2.1);
        assert_eq!(det(&m2).to_bits(), m2.determinant().to_bits());
        let m3 = nalgebra::Matrix3::new(1.3, -0.2, 0.4, 0.7, 2.1, -0.3, 0.05, 0.6, 0.9);
        assert_eq!(det(&m3).to_bits(), m3.determinant().to_bits());
    }
}
