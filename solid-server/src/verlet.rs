//! What every explicit solid integrates with, whatever its discretisation
//! (TLSPH particles, finite-element nodes): the velocity-Verlet kicks and
//! drift over the free degrees of freedom, and the largest eigenvalue of
//! the stiffness that bounds its step.

use crate::math::Vector;
use rayon::prelude::*;
use sph::reduce::fixed_order_sum;

/// The opening half: v += dt/2 a(n), then x += dt v, where not `fixed`.
pub fn kick_drift<const D: usize>(v: &mut [Vector<D>], x: &mut [Vector<D>], a: &[Vector<D>], fixed: &[bool], dt: f64) {
    let half = 0.5 * dt;
    v.par_iter_mut().zip(x.par_iter_mut()).enumerate().with_min_len(1024).for_each(|(i, (v, x))| {
        if !fixed[i] {
            *v += a[i] * half;
            *x += *v * dt;
        }
    });
}

/// The closing half: v += dt/2 a(n + 1), where not `fixed`.
pub fn kick<const D: usize>(v: &mut [Vector<D>], a: &[Vector<D>], fixed: &[bool], dt: f64) {
    let half = 0.5 * dt;
    v.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, v)| {
        if !fixed[i] {
            *v += a[i] * half;
        }
    });
}

/// omega_max^2, the largest eigenvalue of the stiffness (acceleration per
/// displacement, 1/s^2), by power iteration: `stiffness(d)` is K d for a
/// unit displacement field d (by finite differences of the accelerations).
/// The start vector holds every wavelength (a fixed pseudo-random field over
/// the free degrees of freedom), so the result is deterministic.
pub fn largest_eigenvalue<const D: usize>(fixed: &[bool], iterations: usize, mut stiffness: impl FnMut(&[Vector<D>]) -> Vec<Vector<D>>) -> f64 {
    let n = fixed.len();
    let mut d: Vec<Vector<D>> = (0..n)
        .map(|i| {
            let h = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11;
            let s = (h as f64 / (1u64 << 53) as f64) * std::f64::consts::TAU;
            if fixed[i] {
                Vector::<D>::zeros()
            } else if D == 2 {
                Vector::<D>::from_fn(|k, _| if k == 0 { s.cos() } else { s.sin() })
            } else {
                // A second angle from the hash's other bits.
                let t = ((h >> 26) as f64 / (1u64 << 27) as f64) * std::f64::consts::PI;
                Vector::<D>::from_fn(|k, _| [s.cos() * t.sin(), s.sin() * t.sin(), t.cos()][k])
            }
        })
        .collect();
    let mut lambda = 0.0;
    for _ in 0..iterations {
        let norm = fixed_order_sum(n, |i| d[i].norm_squared()).sqrt();
        if !(norm > 0.0) {
            break;
        }
        d.iter_mut().for_each(|d| *d /= norm);
        let kd = stiffness(&d);
        lambda = fixed_order_sum(n, |i| d[i].dot(&kd[i]));
        d = kd;
    }
    lambda.abs()
}
