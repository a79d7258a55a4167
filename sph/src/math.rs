//! The dimension in one place: points and vectors of `D` = 2 or 3 components
//! as plain arrays, and the few operations the solvers take of them. Every
//! sum runs over the components in order from the first (never from a 0.0:
//! a sum that starts at +0 turns a -0 first term into +0), so a 2-D result is
//! bit for bit what the code spelled with x and y gave.
//!
//! Particle storage is structure-of-arrays: one `Vec<f64>` per component
//! (`Coords`), read as `[&[f64]; D]` by the neighbour search.

/// A point or vector in `D` dimensions.
pub type Vector<const D: usize> = [f64; D];

/// a . b
#[inline(always)]
pub fn dot<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    let mut s = a[0] * b[0];
    for k in 1..D {
        s += a[k] * b[k];
    }
    s
}

/// |a|^2
#[inline(always)]
pub fn norm2<const D: usize>(a: &[f64; D]) -> f64 {
    dot(a, a)
}

/// a - b
#[inline(always)]
pub fn sub<const D: usize>(a: &[f64; D], b: &[f64; D]) -> [f64; D] {
    std::array::from_fn(|k| a[k] - b[k])
}

/// The `D` component arrays of particle positions (or velocities), one
/// `Vec<f64>` per axis.
pub type Coords<const D: usize> = [Vec<f64>; D];

/// Component arrays as the slices the neighbour search reads.
#[inline(always)]
pub fn slices<const D: usize>(c: &[Vec<f64>; D]) -> [&[f64]; D] {
    std::array::from_fn(|k| c[k].as_slice())
}

/// Particle i's point from component arrays.
#[inline(always)]
pub fn at<const D: usize>(c: [&[f64]; D], i: usize) -> [f64; D] {
    std::array::from_fn(|k| c[k][i])
}
