//! What the solid reports of itself: statistics, the coupling particles'
//! state (the interface of Eq. 23 in 2-D, Nanson's areas in 3-D), probes and
//! snapshots.

use super::*;

impl<const D: usize> Tlsph<D> {
    pub fn stats(&self) -> StepStats {
        let n = self.len();
        StepStats {
            v_max: max_of(n, |i| self.v[i].norm()),
            kinetic_energy: fixed_order_sum(n, |i| 0.5 * self.mass(i) * self.v[i].norm_squared()),
            strain_energy: fixed_order_sum(n, |i| self.vol0[i] * self.state[i].energy),
            momentum_x: fixed_order_sum(n, |i| self.mass(i) * self.v[i][0]),
            momentum_y: fixed_order_sum(n, |i| self.mass(i) * self.v[i][1]),
            momentum_z: if D == 3 { fixed_order_sum(n, |i| self.mass(i) * self.v[i][D - 1]) } else { 0.0 },
            mass: fixed_order_sum(n, |i| self.mass(i)),
            ..Default::default()
        }
    }

    /// The coupling particles' state (solid -> fluid): in 2-D the interface
    /// along the chains of the bodies' outer layers (Eq. 23); in 3-D each
    /// interface particle's area vector N dA pushed forward by its own F
    /// (Nanson: n da = J F^-T N dA), the 3-D counterpart of Eq. 23's
    /// segments.
    pub fn kinematics(&self) -> SolidKinematics {
        let mass_free = |i: usize| if self.clamped[i] { self.vol0[i] } else { self.vol0[i] * det(&self.f[i]) };
        if let Some(x) = (&self.x as &dyn std::any::Any).downcast_ref::<Vec<V2>>() {
            let v2 = |v: &Vector<D>| V2::new(v[0], v[1]);
            // A clamped particle is wall: its F (the mirror clamp's image of
            // the root's, which inverts under a large rotation) is no volume change.
            let particle = |k: usize| {
                let i = self.coupling[k];
                (v2(&self.x[i]), v2(&self.v[i]), v2(&self.a[i]), mass_free(i))
            };
            return coupling_kinematics(self.coupling.len(), self.cfg.omit_acceleration, particle, &self.iface, &self.chains, x);
        }
        let (n, m) = (self.coupling.len(), self.surface.len());
        let na = if self.cfg.omit_acceleration { 0 } else { n };
        let mut k = SolidKinematics::default();
        let [(x, y, z), (vx, vy, vz), (ax, ay, az)] = [(&mut k.x, &mut k.y, &mut k.z), (&mut k.vx, &mut k.vy, &mut k.vz), (&mut k.ax, &mut k.ay, &mut k.az)];
        for (c, len) in [(x, n), (y, n), (z, n), (vx, n), (vy, n), (vz, n), (ax, na), (ay, na), (az, na)] {
            c.reserve_exact(len);
        }
        for &i in &self.coupling {
            let (p, v, a) = (&self.x[i], &self.v[i], &self.a[i]);
            (k.x.push(p[0]), k.y.push(p[1]), k.z.push(p[2]));
            (k.vx.push(v[0]), k.vy.push(v[1]), k.vz.push(v[2]));
            if na > 0 {
                (k.ax.push(a[0]), k.ay.push(a[1]), k.az.push(a[2]));
            }
            k.volume.push(mass_free(i));
        }
        for (c, len) in [(&mut k.normal_x, m), (&mut k.normal_y, m), (&mut k.normal_z, m), (&mut k.segment_length, m)] {
            c.reserve_exact(len);
        }
        for &(ci, nda, corner) in &self.surface {
            let i = self.coupling[ci as usize];
            let f = &self.f[i];
            let area = match f.try_inverse() {
                Some(fi) => fi.transpose() * nda * det(f),
                None => nda,
            };
            let da = area.norm();
            let nrm = if da > 0.0 { area / da } else { area };
            if corner {
                k.corner_index.push(ci);
            }
            k.interface_index.push(ci);
            (k.normal_x.push(nrm[0]), k.normal_y.push(nrm[1]), k.normal_z.push(nrm[2]));
            k.segment_length.push(da);
        }
        k
    }

    /// The mirror clamp's ghosts (clamped particles mirroring a free one).
    pub fn ghost_count(&self) -> usize {
        self.ghosts.len()
    }

    pub fn clamped_count(&self) -> usize {
        self.clamped.iter().filter(|&&c| c).count()
    }

    /// The particle nearest to the reference point p (the first of equals).
    fn nearest(&self, p: Vector<D>) -> usize {
        (0..self.len()).min_by(|&a, &b| (self.x0[a] - p).norm_squared().total_cmp(&(self.x0[b] - p).norm_squared())).unwrap_or(0)
    }

    /// Total fluid load on body `b` (N/m), summed in particle order.
    pub fn fluid_force_on_body(&self, b: u16) -> Vector<D> {
        let on = |i: usize| self.body_of[i] == b;
        Vector::<D>::from_fn(|c, _| fixed_order_sum(self.len(), |i| if on(i) { self.mass(i) * self.fluid_acc[i][c] } else { 0.0 }))
    }

    /// Moment of the fluid load on body `b` about `o` (N m/m, counter-clockwise
    /// positive; in 3-D its z component, N m), at the particles' current positions.
    pub fn fluid_moment_on_body(&self, b: u16, o: Vector<D>) -> f64 {
        fixed_order_sum(self.len(), |i| {
            if self.body_of[i] != b {
                return 0.0;
            }
            let (r, f) = (self.x[i] - o, self.mass(i) * self.fluid_acc[i]);
            r[0] * f[1] - r[1] * f[0]
        })
    }

    /// The smallest and largest stretch |x_j - x_i| / |X_j - X_i| of body
    /// `b`'s lattice-neighbour pairs (dp apart in the reference lattice, not
    /// both clamped), in particle order. Total Lagrangian SPH has no tensile
    /// instability in theory (its kernels never move); this measures it.
    pub fn pair_stretch(&self, b: u16) -> (f64, f64) {
        let dp = self.cfg.dp;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in (0..self.len()).filter(|&i| self.body_of[i] == b) {
            for &j in &self.bonds.j[self.bonds.start[i]..self.bonds.start[i + 1]] {
                let j = j as usize;
                if j <= i || self.body_of[j] != b || (self.clamped[i] && self.clamped[j]) {
                    continue;
                }
                let d0 = (self.x0[j] - self.x0[i]).norm();
                if (d0 - dp).abs() > 1e-6 * dp {
                    continue;
                }
                let s = (self.x[j] - self.x[i]).norm() / d0;
                lo = lo.min(s);
                hi = hi.max(s);
            }
        }
        (lo, hi)
    }

    pub fn probe(&self, k: usize) -> f64 {
        let pr = &self.cfg.probes[k];
        let at = Vector::<D>::from_fn(|c, _| [pr.x, pr.y, pr.z][c]);
        // A component that a 2-D solid has not: NaN (set-up refuses the probe).
        let comp = |v: &Vector<D>, c: usize| if c < D { v[c] } else { f64::NAN };
        if let Some(w) = &self.probe_points[k] {
            // The weights are all of one body's particles.
            let b = &self.bodies[w.first().map_or(0, |&(j, _)| self.body_of[j] as usize)];
            let at = |f: &dyn Fn(usize) -> f64| w.iter().map(|&(j, wj)| wj * f(j)).sum::<f64>();
            let sigma = || Matrix::<D>::from_fn(|r, c| at(&|j| self.state[j].sigma[(r, c)]));
            return match ProbeKind::try_from(pr.kind) {
                Ok(ProbeKind::ProbeDisplacementX) => at(&|j| self.x[j][0] - self.x0[j][0]),
                Ok(ProbeKind::ProbeDisplacementY) => at(&|j| self.x[j][1] - self.x0[j][1]),
                Ok(ProbeKind::ProbeDisplacementZ) => at(&|j| comp(&self.x[j], 2) - comp(&self.x0[j], 2)),
                Ok(ProbeKind::ProbeStressYy) => sigma()[(1, 1)],
                Ok(ProbeKind::ProbeVonMises) => von_mises(&sigma(), b.plane_strain, b.nu),
                _ => f64::NAN,
            };
        }
        let i = self.nearest(at);
        let b = &self.bodies[self.body_of[i] as usize];
        match ProbeKind::try_from(pr.kind) {
            Ok(ProbeKind::ProbeDisplacementX) => self.x[i][0] - self.x0[i][0],
            Ok(ProbeKind::ProbeDisplacementY) => self.x[i][1] - self.x0[i][1],
            Ok(ProbeKind::ProbeDisplacementZ) => comp(&self.x[i], 2) - comp(&self.x0[i], 2),
            Ok(ProbeKind::ProbeStressYy) => self.state[i].sigma[(1, 1)],
            Ok(ProbeKind::ProbeVonMises) => von_mises(&self.state[i].sigma, b.plane_strain, b.nu),
            Ok(ProbeKind::ProbeFluidForceX) => self.fluid_force_on_body(self.body_of[i])[0],
            Ok(ProbeKind::ProbeFluidForceY) => self.fluid_force_on_body(self.body_of[i])[1],
            Ok(ProbeKind::ProbeFluidForceZ) => comp(&self.fluid_force_on_body(self.body_of[i]), 2),
            Ok(ProbeKind::ProbeFluidMoment) => self.fluid_moment_on_body(self.body_of[i], at),
            Ok(ProbeKind::ProbePairStretchMin) => self.pair_stretch(self.body_of[i]).0,
            Ok(ProbeKind::ProbePairStretchMax) => self.pair_stretch(self.body_of[i]).1,
            _ => f64::NAN,
        }
    }

    pub fn snapshot(&self, particles: bool) -> SolidSnapshot {
        let mut s = SolidSnapshot { t: self.t, probe_values: cosim_proto::Solver::probe_values(self), ..Default::default() };
        if particles {
            for i in 0..self.len() {
                let b = &self.bodies[self.body_of[i] as usize];
                s.x.push(self.x[i][0]);
                s.y.push(self.x[i][1]);
                s.ux.push(self.x[i][0] - self.x0[i][0]);
                s.uy.push(self.x[i][1] - self.x0[i][1]);
                s.vx.push(self.v[i][0]);
                s.vy.push(self.v[i][1]);
                if D == 3 {
                    s.z.push(self.x[i][2]);
                    s.uz.push(self.x[i][2] - self.x0[i][2]);
                    s.vz.push(self.v[i][2]);
                }
                s.sigma_yy.push(self.state[i].sigma[(1, 1)]);
                s.von_mises.push(von_mises(&self.state[i].sigma, b.plane_strain, b.nu));
                s.clamped.push(self.clamped[i] as u32);
            }
        }
        s
    }
}
