//! What the contract reads of the solid: probes (at particles and material
//! points) and snapshots.

use super::*;

impl FeSolver {
    /// The particle nearest the reference point (the first of equals).
    fn nearest(&self, x: f64, y: f64) -> usize {
        let p = V2::new(x, y);
        let x0 = |q: usize| self.mesh.x0[self.mesh.particle_node(q)];
        (0..self.len()).min_by(|&a, &b| (x0(a) - p).norm_squared().total_cmp(&(x0(b) - p).norm_squared())).unwrap_or(0)
    }

    /// The fluid's force on each particle of body `b`, in particle order.
    fn fluid_on(&self, b: u16) -> impl Iterator<Item = (V2, V2)> + '_ {
        (0..self.len()).filter(move |&p| self.mesh.body_of[p] == b).map(|p| {
            let node = self.mesh.particle_node(p);
            (self.x[node], self.fluid[node])
        })
    }

    pub fn probe(&self, k: usize) -> f64 {
        let pr = &self.cfg.probes[k];
        let kind = ProbeKind::try_from(pr.kind);
        if let Some((e, xi, eta)) = self.probe_points[k] {
            let nodes = &self.mesh.elements[e];
            let mat = &self.materials[self.mesh.body_of[e] as usize];
            let n = shape(xi, eta);
            let u = (0..NODES).fold(V2::zeros(), |s, q| s + (self.x[nodes[q] as usize] - self.mesh.x0[nodes[q] as usize]) * n[q]);
            let sigma = || {
                let grad = gradients(xi, eta, self.cfg.dp);
                let f = (0..NODES).fold(M2::identity(), |f, q| f + (self.x[nodes[q] as usize] - self.mesh.x0[nodes[q] as usize]) * grad[q].transpose());
                mat.stress(&f).map_or(M2::from_element(f64::NAN), |s| s.sigma)
            };
            return match kind {
                Ok(ProbeKind::ProbeDisplacementX) => u.x,
                Ok(ProbeKind::ProbeDisplacementY) => u.y,
                Ok(ProbeKind::ProbeStressYy) => sigma()[(1, 1)],
                Ok(ProbeKind::ProbeVonMises) => mat.von_mises(&sigma()),
                _ => f64::NAN,
            };
        }
        let p = self.nearest(pr.x, pr.y);
        let node = self.mesh.particle_node(p);
        let b = self.mesh.body_of[p];
        let sigma = self.centre[p].1.sigma;
        let total = || self.fluid_on(b).fold(V2::zeros(), |s, (_, f)| s + f);
        match kind {
            Ok(ProbeKind::ProbeDisplacementX) => self.x[node].x - self.mesh.x0[node].x,
            Ok(ProbeKind::ProbeDisplacementY) => self.x[node].y - self.mesh.x0[node].y,
            Ok(ProbeKind::ProbeStressYy) => sigma[(1, 1)],
            Ok(ProbeKind::ProbeVonMises) => self.materials[b as usize].von_mises(&sigma),
            Ok(ProbeKind::ProbeFluidForceX) => total().x,
            Ok(ProbeKind::ProbeFluidForceY) => total().y,
            Ok(ProbeKind::ProbeFluidMoment) => {
                let o = V2::new(pr.x, pr.y);
                self.fluid_on(b).map(|(x, f)| (x - o).x * f.y - (x - o).y * f.x).sum()
            }
            _ => f64::NAN,
        }
    }

    pub fn snapshot(&self, particles: bool) -> SolidSnapshot {
        let mut s = SolidSnapshot { t: self.t, probe_values: cosim_proto::Solver::probe_values(self), ..Default::default() };
        if particles {
            for p in 0..self.len() {
                let node = self.mesh.particle_node(p);
                let (x, u) = (self.x[node], self.x[node] - self.mesh.x0[node]);
                let sigma = self.centre[p].1.sigma;
                s.x.push(x.x);
                s.y.push(x.y);
                s.ux.push(u.x);
                s.uy.push(u.y);
                s.vx.push(self.v[node].x);
                s.vy.push(self.v[node].y);
                s.sigma_yy.push(sigma[(1, 1)]);
                s.von_mises.push(self.materials[self.mesh.body_of[p] as usize].von_mises(&sigma));
                s.clamped.push(self.particle_clamped[p] as u32);
            }
        }
        s
    }
}
