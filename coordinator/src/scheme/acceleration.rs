//! How the implicit scheme turns a take's input x_k and the solid's answer
//! x~_k = S(F(x_k)) into the next take's input, as strategy objects. The
//! residual is r_k = x~_k - x_k; `w` weighs each entry (one over its
//! block's scale) so that displacements, velocities and accelerations count
//! alike in the dot products and the least squares.

/// A convergence accelerator of the fixed-point iteration x = S(F(x)).
pub trait Accelerator {
    /// A new coupling step starts (its first take comes next).
    fn new_step(&mut self);
    /// The next take's input from this take's input `x` and answer `xt`.
    fn next(&mut self, x: &[f64], xt: &[f64], w: &[f64], out: &mut Vec<f64>);
}

fn dot(w: &[f64], a: &[f64], b: &[f64]) -> f64 {
    w.iter().zip(a).zip(b).map(|((w, a), b)| w * w * a * b).sum()
}

fn residual(x: &[f64], xt: &[f64]) -> Vec<f64> {
    xt.iter().zip(x).map(|(a, b)| a - b).collect()
}

/// Aitken's dynamic under-relaxation (Irons and Tuck 1969; Küttler and
/// Wall 2008): x_{k+1} = x_k + omega_k r_k with
/// omega_k = -omega_{k-1} r_{k-1}.(r_k - r_{k-1}) / |r_k - r_{k-1}|^2,
/// omega_0 the initial relaxation in every step.
pub struct Aitken {
    pub initial: f64,
    omega: f64,
    last: Option<Vec<f64>>,
}

impl Aitken {
    pub fn new(initial: f64) -> Self {
        Aitken { initial, omega: initial, last: None }
    }
}

impl Accelerator for Aitken {
    fn new_step(&mut self) {
        (self.omega, self.last) = (self.initial, None);
    }

    fn next(&mut self, x: &[f64], xt: &[f64], w: &[f64], out: &mut Vec<f64>) {
        let r = residual(x, xt);
        if let Some(last) = &self.last {
            let dr: Vec<f64> = r.iter().zip(last).map(|(a, b)| a - b).collect();
            let d2 = dot(w, &dr, &dr);
            if d2 > 0.0 {
                self.omega = -self.omega * dot(w, last, &dr) / d2;
            }
        }
        out.clear();
        out.extend(x.iter().zip(&r).map(|(x, r)| x + self.omega * r));
        self.last = Some(r);
    }
}

/// A column of IQN-ILS is dropped when the part of it the newer columns do
/// not span is below this fraction of its length (the QR2 filter of
/// Haelterman et al. 2016): nearly dependent columns make the least squares
/// ill-conditioned.
const FILTER: f64 = 1e-2;

/// Interface quasi-Newton with the inverse Jacobian from least squares
/// (IQN-ILS, Degroote, Bathe and Vierendeels 2009). Each take after the
/// first of a step adds the columns dr = r_k - r_{k-1} to V and
/// dx~ = x~_k - x~_{k-1} to W; then c minimises |V c + r_k| and
/// x_{k+1} = x~_k + W c. Columns of the last `reuse` steps stay in the model,
/// so a step can start from what the earlier ones learnt; with no column
/// the take is under-relaxed by the initial relaxation.
pub struct IqnIls {
    pub initial: f64,
    pub reuse: u32,
    step: u64,
    /// Newest first: (step it came from, dr, dx~).
    columns: Vec<(u64, Vec<f64>, Vec<f64>)>,
    last: Option<(Vec<f64>, Vec<f64>)>,
}

impl IqnIls {
    pub fn new(initial: f64, reuse: u32) -> Self {
        IqnIls { initial, reuse, step: 0, columns: Vec::new(), last: None }
    }

    /// c of the least squares over the columns (weighted), by modified
    /// Gram-Schmidt newest first, dropping the columns the filter rejects.
    fn coefficients(&mut self, r: &[f64], w: &[f64]) -> Vec<f64> {
        let scaled = |v: &[f64]| -> Vec<f64> { v.iter().zip(w).map(|(v, w)| v * w).collect() };
        let (mut q, mut rr, mut keep): (Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<bool>) = (Vec::new(), Vec::new(), Vec::new());
        for (_, dr, _) in &self.columns {
            let mut v = scaled(dr);
            let n0 = v.iter().map(|a| a * a).sum::<f64>().sqrt();
            let mut col = Vec::with_capacity(q.len() + 1);
            for qi in &q {
                let p: f64 = qi.iter().zip(&v).map(|(a, b)| a * b).sum();
                v.iter_mut().zip(qi).for_each(|(a, b)| *a -= p * b);
                col.push(p);
            }
            let n = v.iter().map(|a| a * a).sum::<f64>().sqrt();
            if !(n0 > 0.0 && n >= FILTER * n0) {
                keep.push(false);
                continue;
            }
            v.iter_mut().for_each(|a| *a /= n);
            col.push(n);
            q.push(v);
            rr.push(col);
            keep.push(true);
        }
        let mut k = keep.iter();
        self.columns.retain(|_| *k.next().unwrap_or(&true));
        // R c = -Q^T r, R upper triangular (column j of R in rr[j]).
        let rs = scaled(r);
        let b: Vec<f64> = q.iter().map(|qi| -qi.iter().zip(&rs).map(|(a, b)| a * b).sum::<f64>()).collect();
        let m = q.len();
        let mut c = vec![0.0; m];
        for i in (0..m).rev() {
            let s: f64 = (i + 1..m).map(|j| rr[j][i] * c[j]).sum();
            c[i] = (b[i] - s) / rr[i][i];
        }
        c
    }
}

impl Accelerator for IqnIls {
    fn new_step(&mut self) {
        self.step += 1;
        let oldest = self.step.saturating_sub(self.reuse as u64);
        self.columns.retain(|(s, ..)| *s >= oldest);
        self.last = None;
    }

    fn next(&mut self, x: &[f64], xt: &[f64], w: &[f64], out: &mut Vec<f64>) {
        let r = residual(x, xt);
        if let Some((r0, xt0)) = &self.last {
            let dr = r.iter().zip(r0).map(|(a, b)| a - b).collect();
            let dx = xt.iter().zip(xt0).map(|(a, b)| a - b).collect();
            self.columns.insert(0, (self.step, dr, dx));
        }
        out.clear();
        if self.columns.is_empty() {
            out.extend(x.iter().zip(&r).map(|(x, r)| x + self.initial * r));
        } else {
            let c = self.coefficients(&r, w);
            out.extend_from_slice(xt);
            for (cj, (_, _, dx)) in c.iter().zip(&self.columns) {
                out.iter_mut().zip(dx).for_each(|(o, d)| *o += cj * d);
            }
        }
        self.last = Some((r, xt.to_vec()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x = S(x) for S(x) = A x + b, a linear interface whose plain
    /// iteration diverges (a spectral radius of 3, the added mass of a
    /// light structure): IQN-ILS solves it in n + 1 takes for n unknowns,
    /// Aitken converges, and both find the fixed point.
    #[test]
    fn accelerators_solve_a_divergent_linear_fixed_point() {
        let a = [[-3.0, 0.5, 0.0], [0.2, -2.0, 0.1], [0.0, 0.3, 0.5]];
        let b = [1.0, -2.0, 0.5];
        let s = |x: &[f64]| -> Vec<f64> { (0..3).map(|i| (0..3).map(|j| a[i][j] * x[j]).sum::<f64>() + b[i]).collect() };
        let w = [1.0; 3];
        let solve = |acc: &mut dyn Accelerator| -> (Vec<f64>, usize) {
            let (mut x, mut out) = (vec![0.0; 3], Vec::new());
            acc.new_step();
            for k in 1..200 {
                let xt = s(&x);
                let r: f64 = xt.iter().zip(&x).map(|(p, q)| (p - q).powi(2)).sum::<f64>().sqrt();
                if r < 1e-10 {
                    return (x, k);
                }
                acc.next(&x, &xt, &w, &mut out);
                x.clone_from(&out);
            }
            (x, 200)
        };
        let (xq, kq) = solve(&mut IqnIls::new(0.1, 0));
        let (xa, ka) = solve(&mut Aitken::new(0.1));
        assert!(kq <= 5, "IQN-ILS took {kq} takes");
        assert!(ka < 100, "Aitken took {ka} takes");
        for x in [&xq, &xa] {
            let sx = s(x);
            assert!(x.iter().zip(&sx).all(|(p, q)| (p - q).abs() < 1e-8), "{x:?} is not the fixed point");
        }
    }

    /// Columns reused from the step before: the same linear problem again
    /// converges in fewer takes.
    #[test]
    fn reused_columns_speed_up_the_next_step() {
        let s = |x: &[f64]| -> Vec<f64> { vec![-2.5 * x[0] + 0.1 * x[1] + 1.0, 0.4 * x[0] - 1.5 * x[1] - 1.0] };
        let run = |acc: &mut IqnIls| -> usize {
            let (mut x, mut out) = (vec![0.0; 2], Vec::new());
            acc.new_step();
            for k in 1..100 {
                let xt = s(&x);
                if xt.iter().zip(&x).all(|(p, q)| (p - q).abs() < 1e-12) {
                    return k;
                }
                acc.next(&x, &xt, &[1.0, 1.0], &mut out);
                x.clone_from(&out);
            }
            100
        };
        let mut acc = IqnIls::new(0.1, 4);
        let first = run(&mut acc);
        let second = run(&mut acc);
        assert!(second < first, "reuse: {first} then {second} takes");
    }
}
