//! TLSPH pair sums over the fixed reference neighbour list.

pub use crate::math::V2;
use crate::math::{Matrix, Vector};

/// One reference neighbour j of particle i: grad_0 W_ij (gradient with
/// respect to X_i, uncorrected), W_ij, X_j - X_i, and V_0j; and the gradient
/// weights of the pair: `gi` = g_ij, the weight of u_j - u_i in F_i, and
/// `gj` = -g_ji, the weight of the same pair in F_j with the sign turned so
/// that both enter the momentum sum alike. Paper: gi = gj = grad_0 W_ij;
/// Bonet-Lok: gi = B_i grad_0 W_ij, gj = B_j grad_0 W_ij; second order: the
/// quadratic moving-least-squares weights (see [`quadratic_gradient_weights`]).
#[derive(Clone, Copy, Debug)]
pub struct RefPair<const D: usize> {
    pub j: u32,
    pub grad: Vector<D>,
    pub gi: Vector<D>,
    pub gj: Vector<D>,
    pub w: f64,
    pub dx0: Vector<D>,
    pub vol_j: f64,
}

/// The reference neighbour list in the form the per-step loops read it
/// (compressed rows, structure of arrays), with the neighbour's volume V_j
/// folded into each weight: per pair the paper's scheme reads 20 bytes (j and
/// V_j grad_0 W_ij) instead of a whole [`RefPair`], and the loops are bound by
/// memory traffic. Where two weights coincide for every pair (the paper's
/// scheme: g_ij = -g_ji = grad_0 W_ij) one array serves both.
#[derive(Clone, Default)]
pub struct Bonds<const D: usize> {
    /// Row i is `start[i]..start[i + 1]`.
    pub start: Vec<usize>,
    pub j: Vec<u32>,
    /// V_j g_ij.
    pub gi: Vec<Vector<D>>,
    /// V_j (-g_ji); empty when equal to `gi`.
    gj: Vec<Vector<D>>,
    /// V_j grad_0 W_ij; empty when equal to `gi`.
    grad: Vec<Vector<D>>,
    /// Hourglass option: X_j - X_i and V_j W_ij / |X_j - X_i|^2; empty when off.
    hg: Vec<(Vector<D>, f64)>,
    /// Periodic axes: what takes x_j to its image nearest x_i (whole
    /// periods); empty without periodic axes.
    shift: Vec<Vector<D>>,
}

/// One particle's row of [`Bonds`].
#[derive(Clone, Copy)]
pub struct BondRow<'a, const D: usize> {
    pub j: &'a [u32],
    pub gi: &'a [Vector<D>],
    pub gj: &'a [Vector<D>],
    pub grad: &'a [Vector<D>],
    pub hg: &'a [(Vector<D>, f64)],
    /// Empty, or per bond the image shift of j.
    pub shift: &'a [Vector<D>],
}

impl<const D: usize> Bonds<D> {
    pub fn new(start: Vec<usize>, pairs: &[RefPair<D>], hourglass: bool) -> Self {
        let same = |f: fn(&RefPair<D>) -> Vector<D>| pairs.iter().all(|q| f(q) == q.gi);
        let scaled = |f: fn(&RefPair<D>) -> Vector<D>| pairs.iter().map(|q| f(q) * q.vol_j).collect::<Vec<Vector<D>>>();
        Bonds {
            start,
            j: pairs.iter().map(|q| q.j).collect(),
            gi: scaled(|q| q.gi),
            gj: if same(|q| q.gj) { Vec::new() } else { scaled(|q| q.gj) },
            grad: if same(|q| q.grad) { Vec::new() } else { scaled(|q| q.grad) },
            hg: if hourglass { pairs.iter().map(|q| (q.dx0, q.vol_j * q.w / q.dx0.norm_squared())).collect() } else { Vec::new() },
            shift: Vec::new(),
        }
    }

    /// The bonds with their periodic image shifts (None: no periodic axis).
    pub fn with_shifts(mut self, shift: Option<Vec<Vector<D>>>) -> Self {
        self.shift = shift.unwrap_or_default();
        self
    }


    #[inline]
    pub fn row<'a>(&'a self, i: usize) -> BondRow<'a, D> {
        let r = self.start[i]..self.start[i + 1];
        let gi = &self.gi[r.clone()];
        let or_gi = |v: &'a [Vector<D>]| if v.is_empty() { gi } else { &v[r.clone()] };
        let part = |v: &'a [(Vector<D>, f64)]| if v.is_empty() { &v[..] } else { &v[r.clone()] };
        BondRow { j: &self.j[r.clone()], gi, gj: or_gi(&self.gj), grad: or_gi(&self.grad), hg: part(&self.hg), shift: if self.shift.is_empty() { &[] } else { &self.shift[r] } }
    }
}

/// Eq. 19 and 14: displacement gradient L_i = sum_j V_j (u_j - u_i) (x) g_ij
/// and F_i = I + L_i, with g_ij = B_i grad_0 W_ij (B_i the Bonet-Lok
/// correction, identity in the paper's scheme) or the second-order weights.
/// With a correction, F from Eq. 14 and I + L from Eq. 19 coincide exactly;
/// without it they differ where the kernel is truncated, and we take F = I + L
/// so that an undeformed body has F = I everywhere.
#[inline]
pub fn deformation_gradient<const D: usize>(i: usize, row: BondRow<D>, u: &[Vector<D>]) -> Matrix<D> {
    let ui = u[i];
    let mut l = Matrix::<D>::zeros();
    for (&j, g) in row.j.iter().zip(row.gi) {
        let du = u[j as usize] - ui;
        l += du * g.transpose();
    }
    Matrix::<D>::identity() + l
}

/// Quadratic moving least squares about X_i: the weights g_ij such that
/// sum_j V_j (u_j - u_i) (x) g_ij is the exact gradient at X_i of every field
/// of degree two. With basis p(d) = [d, the D (D + 1) / 2 products d_a d_b] / h^k
/// ([dx, dy, dx^2, dx dy, dy^2] in 2-D, nine terms in 3-D) and moment matrix
/// M = sum_j V_j W_ij p_j p_j^T, g_ij = W_ij [M^-1 p_j]_(0..D) / h.
/// The first-order (Bonet-Lok) correction reproduces linear fields only, so at
/// a free surface, where the neighbourhood is one-sided, it reads the strain
/// of a bent beam about a point shifted inwards: the outer fibres, which carry
/// the bending stress, are under-strained and the beam is too soft.
/// Returns None where M is singular (too few independent neighbours).
pub fn quadratic_gradient_weights<const D: usize>(pairs: &[RefPair<D>], h: f64) -> Option<Vec<Vector<D>>> {
    if D == 2 {
        let basis = |d: &Vector<D>| {
            let (x, y) = (d[0] / h, d[1] / h);
            nalgebra::Vector5::new(x, y, x * x, x * y, y * y)
        };
        quadratic_fit(pairs, h, basis, |m| m.symmetric_eigenvalues().iter().copied().collect())
    } else {
        let basis = |d: &Vector<D>| {
            let (x, y, z) = (d[0] / h, d[1] / h, d[2] / h);
            nalgebra::SVector::<f64, 9>::from([x, y, z, x * x, x * y, x * z, y * y, y * z, z * z])
        };
        quadratic_fit(pairs, h, basis, |m| m.symmetric_eigenvalues().iter().copied().collect())
    }
}

/// The fit of `quadratic_gradient_weights` with its N-term basis;
/// `eigenvalues`: the moment matrix's (nalgebra's needs a concrete N).
fn quadratic_fit<const D: usize, const N: usize>(
    pairs: &[RefPair<D>],
    h: f64,
    basis: impl Fn(&Vector<D>) -> nalgebra::SVector<f64, N>,
    eigenvalues: impl Fn(&nalgebra::SMatrix<f64, N, N>) -> Vec<f64>,
) -> Option<Vec<Vector<D>>> {
    let mut m = nalgebra::SMatrix::<f64, N, N>::zeros();
    for q in pairs {
        let p = basis(&q.dx0);
        m += p * p.transpose() * (q.vol_j * q.w);
    }
    // Near-singular moments (e.g. two rows, where y^2 = a + b y on the
    // lattice) would give huge weights and a vanishing stable step.
    let ev = eigenvalues(&m);
    let (lo, hi) = ev.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &e| (lo.min(e), hi.max(e)));
    if !(lo > 1e-8 * hi) {
        return None;
    }
    let mi = m.try_inverse()?;
    Some(
        pairs
            .iter()
            .map(|q| {
                let c = mi * basis(&q.dx0);
                Vector::<D>::from_fn(|k, _| c[k]) * (q.w / h)
            })
            .collect(),
    )
}

/// Inputs of the momentum sum that change each step: where the particles
/// are and how they move, and the stress they carry.
pub struct MomentumInputs<'a, const D: usize> {
    pub motion: Motion<'a, D>,
    pub stress: Stress<'a, D>,
}

/// Current positions, velocities and displacements.
pub struct Motion<'a, const D: usize> {
    pub x: &'a [Vector<D>],
    pub v: &'a [Vector<D>],
    pub u: &'a [Vector<D>],
}

/// Per particle: the first Piola-Kirchhoff stress P, J F^-T and F.
pub struct Stress<'a, const D: usize> {
    pub pk1: &'a [Matrix<D>],
    pub jfit: &'a [Matrix<D>],
    pub f: &'a [Matrix<D>],
}

/// Constants of the momentum sum.
pub struct MomentumParams {
    pub rho0: f64,
    pub h: f64,
    pub alpha: f64,
    pub c: f64,
    /// Hourglass coefficient (0: off), and Young's modulus it scales with.
    pub hourglass: f64,
    pub youngs: f64,
}

/// Eq. 20 with Eq. 21: internal acceleration of particle i,
///   dv_i/dt = (1/rho0) sum_j V_j [P_i g_ij - P_j g_ji - rho0^2 Pi_ij (J F^-T)_ij grad_0 W_ij],
/// which for g_ij = grad_0 W_ij is the paper's
/// sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2 + P_nu,ij) grad W (the paper's sign
/// convention writes grad W_ij for grad_j; we use grad_i). The elastic part is
/// minus the derivative of the discrete strain energy sum_k V_k psi(F_k) with
/// F_k from [`deformation_gradient`], for any weights g: momentum and angular
/// momentum are conserved and the stiffness is that of the energy.
/// The viscous term Pi_ij (Eq. 6-7 with c_s) is pulled back with the mean of
/// J F^-T of the pair (Eq. 21, whose printed F^-1 we read as F^-T, as for Eq. 13).
/// Hourglass option (Ganzenmueller 2015): a pair force along the current bond
/// opposing the part of the bond stretch the linear map F does not explain.
#[inline]
pub fn internal_acceleration<const D: usize>(i: usize, row: BondRow<D>, inp: &MomentumInputs<D>, prm: &MomentumParams) -> Vector<D> {
    let mut a = Vector::<D>::zeros();
    let r0 = prm.rho0;
    let (xi, vi, pi_k, jfi) = (inp.motion.x[i], inp.motion.v[i], inp.stress.pk1[i], inp.stress.jfit[i]);
    // Eq. 6-7 with c_s and the reference density (Eq. 21 pulls it back).
    let visc = sph::ConstantDensityViscosity::new(prm.h, prm.alpha, prm.c, r0);
    let bonds = row.j.iter().zip(row.gi).zip(row.gj).zip(row.grad);
    // x_j, at its image nearest x_i across a periodic axis.
    let xj = |k: usize, j: usize| if row.shift.is_empty() { inp.motion.x[j] } else { inp.motion.x[j] + row.shift[k] };
    if prm.alpha > 0.0 {
        let half_r0_sq = 0.5 * r0 * r0;
        for (k, (((&j, &gi), &gj), &grad)) in bonds.enumerate() {
            let j = j as usize;
            let mut f = pi_k * gi + inp.stress.pk1[j] * gj;
            let dx = xi - xj(k, j);
            let pi = visc.pi((vi - inp.motion.v[j]).dot(&dx), dx.norm_squared());
            f -= (jfi + inp.stress.jfit[j]) * grad * (half_r0_sq * pi);
            a += f;
        }
    } else {
        for (((&j, &gi), &gj), _) in bonds {
            a += pi_k * gi + inp.stress.pk1[j as usize] * gj;
        }
    }
    a /= r0;
    if prm.hourglass > 0.0 {
        let fi = inp.stress.f[i];
        let mut b = Vector::<D>::zeros();
        for (k, (&j, &(dx0, wv))) in row.j.iter().zip(row.hg).enumerate() {
            let j = j as usize;
            let xij = xj(k, j) - xi;
            let r = xij.norm();
            if r > 0.0 {
                let e = xij / r;
                let di = (fi * dx0 - xij).dot(&e);
                let dj = (inp.stress.f[j] * dx0 - xij).dot(&e);
                b += e * (wv * (di + dj));
            }
        }
        a -= b * (0.5 * prm.hourglass * prm.youngs / r0);
    }
    a
}
