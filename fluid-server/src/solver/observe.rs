//! What the fluid reports of itself: statistics, conservation sums, probes,
//! snapshots, and the penetration check of the interface.

use super::*;

impl FluidSolver {
    /// A fluid particle inside the solid: behind the surface of its nearest
    /// interface particle (within dp) by more than dp / 4, or, with no
    /// interface particle within dp, closer than dp / 4 to any solid particle
    /// (deep in the body's lattice). Corner particles (no normal, or the
    /// chord's with `interface_corners`) do not decide: flow squeezing past a
    /// sharp corner comes close to it without crossing either face. Only
    /// fluid in the solid's bounding box is tested.
    pub fn fluid_inside_solid(&self) -> Option<BlowUp> {
        let p = &self.parts;
        if p.n_solid == 0 {
            return None;
        }
        let base = p.first_solid();
        let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
        for k in base..base + p.n_solid {
            lo = [lo[0].min(p.x[k]), lo[1].min(p.y[k])];
            hi = [hi[0].max(p.x[k]), hi[1].max(p.y[k])];
        }
        let dp = self.cfg.dp;
        let normal = &self.iface_normal;
        // What decides for fluid particle i: the nearest interface particle
        // within dp (index, offset, normal) or, with none, a solid particle
        // within dp / 4 (deep).
        let verdict = |i: usize| -> Option<(usize, [f64; 2], Option<[f64; 2]>)> {
            if p.x[i] < lo[0] - dp || p.x[i] > hi[0] + dp || p.y[i] < lo[1] - dp || p.y[i] > hi[1] + dp {
                return None;
            }
            let (mut face, mut deep): (Option<(usize, f64, f64, f64, [f64; 2])>, Option<(usize, f64, f64)>) = (None, None);
            self.grid.for_each_neighbour(p.x[i], p.y[i], dp * dp, &p.x, &p.y, |j, dx, dy, r2| {
                if j < base {
                    return;
                }
                match normal[j - base] {
                    Some(n) if face.is_none_or(|f| r2 < f.3) => face = Some((j - base, dx, dy, r2, n)),
                    Some(_) => {}
                    None if r2 < 0.0625 * dp * dp && deep.is_none() => deep = Some((j - base, dx, dy)),
                    None => {}
                }
            });
            match face {
                Some((k, dx, dy, _, n)) => (dx * n[0] + dy * n[1] < -0.25 * dp).then_some((k, [dx, dy], Some(n))),
                None => deep.map(|(k, dx, dy)| (k, [dx, dy], None)),
            }
        };
        let hit = first_index(p.n_fluid, |i| verdict(i).is_some())?;
        let (k, d, n) = verdict(hit)?;
        let (sx, sy) = (p.x[base + k], p.y[base + k]);
        let why = match n {
            Some(n) => format!("{:.3} dp behind the face of coupling particle {k} at ({sx:.6}, {sy:.6}), normal ({:.3}, {:.3})", -(d[0] * n[0] + d[1] * n[1]) / dp, n[0], n[1]),
            None => format!("{:.3} dp from coupling particle {k} at ({sx:.6}, {sy:.6}), no interface particle within dp", d[0].hypot(d[1]) / dp),
        };
        Some(BlowUp { step: self.step, time: self.t, particle: p.id[hit] as u64, reason: format!("fluid particle {} entered the solid at ({:.6}, {:.6}): {why}", p.id[hit], p.x[hit], p.y[hit]) })
    }

    pub fn stats(&mut self) -> StepStats {
        let mass = self.total_mass();
        let p = &self.parts;
        let m = &p.mass;
        let n = p.n_fluid;
        StepStats {
            v_max: self.v_max(),
            kinetic_energy: fixed_order_sum(n, |i| 0.5 * m[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i])),
            momentum_x: fixed_order_sum(n, |i| m[i] * p.vx[i]),
            momentum_y: fixed_order_sum(n, |i| m[i] * p.vy[i]),
            mass,
            ..Default::default()
        }
    }

    /// Total fluid mass, summed in creation order (so the bits do not depend on
    /// the cell re-sorting of storage): each particle's mass never changes.
    /// Removed particles (`remove_escaped`) count zero.
    pub fn total_mass(&mut self) -> f64 {
        let (p, by_id) = (&self.parts, &mut self.mass_by_id);
        by_id.fill(0.0);
        for (k, &id) in p.id.iter().enumerate() {
            by_id[id as usize] = p.mass[k];
        }
        by_id.iter().sum()
    }

    /// Pairs of the last momentum pass within the kernel's support:
    /// [fluid-fluid (each once), fluid-dummy]. A particle's neighbour count
    /// is what the pair loop's cost follows: on the initial lattice the
    /// Gaussian's 3h = 3.99 dp holds 44 neighbours, in a developed flow about
    /// pi (3.99)^2 - 1 = 49 (the fluid_step example prints both).
    pub fn pair_counts(&self) -> [u64; 2] {
        let nf = self.parts.n_fluid as u32;
        let mut n = [0u64; 2];
        if self.symmetric {
            for band in &self.bands {
                let mut start = 0usize;
                for &[a, _, end] in &band.heads {
                    for &[b, _] in &band.idx[start..end as usize] {
                        n[usize::from(a >= nf || b >= nf)] += 1;
                    }
                    start = end as usize;
                }
            }
        } else {
            for c in &self.pairs {
                for &j in &c.j {
                    n[usize::from(j >= nf)] += 1;
                }
            }
            n[0] /= 2;
        }
        n
    }

    /// Mass removed with `remove_escaped` since the start, kg/m.
    pub fn escaped_mass(&self) -> f64 {
        self.escaped_mass
    }

    /// Fluid mass times acceleration summed (N/m): with the force balance of
    /// the momentum-conserving interface this equals M g plus the reactions.
    pub fn total_fluid_force(&self) -> [f64; 2] {
        let p = &self.parts;
        let m = &p.mass;
        [fixed_order_sum(p.n_fluid, |i| m[i] * p.ax[i]), fixed_order_sum(p.n_fluid, |i| m[i] * p.ay[i])]
    }

    /// Reaction of every wall dummy at the last evaluation (N/m), the same
    /// pairwise form as the solid's; computed only with the momentum-conserving
    /// interface (otherwise zero).
    pub fn total_wall_reaction(&self) -> [f64; 2] {
        self.wall_reaction
    }

    /// Probe values in configured order.
    pub fn probe_values(&self) -> Vec<f64> {
        self.cfg.probes.iter().map(|pr| self.probe(pr)).collect()
    }

    fn probe(&self, pr: &Probe) -> f64 {
        let shift = match self.tank_motion() {
            Some(m) => {
                let s = crate::motion::wall_motion(m, self.t).0;
                if m.axis == 0 {
                    [s, 0.0]
                } else {
                    [0.0, s]
                }
            }
            None => [0.0, 0.0],
        };
        // Probe positions are in the tank's frame: they move with the walls.
        let (px, py) = (pr.x + shift[0], pr.y + shift[1]);
        match ProbeKind::try_from(pr.kind) {
            Ok(ProbeKind::ProbeSurfaceElevation) => crate::probes::surface_elevation(px, &self.parts, self.grid_fluid(), &self.kernel, self.domain) - shift[1],
            Ok(ProbeKind::ProbePressure) if pr.interpolate => crate::probes::pressure_fitted(px, py, &self.parts, self.grid_fluid(), &self.kernel),
            Ok(ProbeKind::ProbePressure) => crate::probes::pressure_at(px, py, &self.parts, self.grid_fluid(), &self.kernel),
            Ok(ProbeKind::ProbeFrontX) => {
                let p = &self.parts;
                (0..p.n_fluid).map(|i| p.x[i]).fold(f64::NEG_INFINITY, f64::max) - shift[0]
            }
            _ => f64::NAN,
        }
    }

    /// The current grid (rebuilt at the last evaluation; positions have not moved since).
    fn grid_fluid(&self) -> &CellGrid {
        &self.grid
    }

    pub fn snapshot(&self, particles: bool) -> FluidSnapshot {
        let mut s = FluidSnapshot { t: self.t, probe_values: self.probe_values(), ..Default::default() };
        if particles {
            let p = &self.parts;
            let nf = p.n_fluid;
            let n = nf + p.n_wall;
            // Fluid in creation order, then walls.
            let mut order: Vec<usize> = (0..nf).collect();
            order.sort_unstable_by_key(|&k| p.id[k]);
            order.extend(nf..n);
            s.x = order.iter().map(|&i| p.x[i]).collect();
            s.y = order.iter().map(|&i| p.y[i]).collect();
            s.vx = order.iter().map(|&i| p.vx[i]).collect();
            s.vy = order.iter().map(|&i| p.vy[i]).collect();
            s.pressure = order.iter().map(|&i| p.p[i]).collect();
            s.density = order.iter().map(|&i| p.rho[i]).collect();
            s.fluid_count = nf as u64;
            s.particle_id = order[..nf].iter().map(|&i| p.id[i] as u64).collect();
        }
        s
    }
}
