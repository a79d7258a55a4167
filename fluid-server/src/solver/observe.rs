//! What the fluid reports of itself: statistics, conservation sums, probes,
//! snapshots, and the penetration check of the interface.

use super::*;
use sph::math::dot;

impl<const D: usize> Fluid<D> {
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
        let (mut lo, mut hi) = ([f64::MAX; D], [f64::MIN; D]);
        for k in base..base + p.n_solid {
            for c in 0..D {
                lo[c] = lo[c].min(p.x[c][k]);
                hi[c] = hi[c].max(p.x[c][k]);
            }
        }
        let dp = self.cfg.dp;
        let normal = &self.iface_normal;
        let x = slices(&p.x);
        // What decides for fluid particle i: the nearest interface particle
        // within dp (index, offset, normal) or, with none, a solid particle
        // within dp / 4 (deep).
        let verdict = |i: usize| -> Option<(usize, [f64; D], Option<[f64; D]>)> {
            let xi = p.pos(i);
            if (0..D).any(|c| xi[c] < lo[c] - dp || xi[c] > hi[c] + dp) {
                return None;
            }
            let (mut face, mut deep): (Option<(usize, [f64; D], f64, [f64; D])>, Option<(usize, [f64; D])>) = (None, None);
            self.grid.for_each_neighbour(xi, dp * dp, x, |j, d, r2| {
                if j < base {
                    return;
                }
                match normal[j - base] {
                    Some(n) if face.is_none_or(|f| r2 < f.2) => face = Some((j - base, d, r2, n)),
                    Some(_) => {}
                    None if r2 < 0.0625 * dp * dp && deep.is_none() => deep = Some((j - base, d)),
                    None => {}
                }
            });
            match face {
                Some((k, d, _, n)) => (dot(&d, &n) < -0.25 * dp).then_some((k, d, Some(n))),
                None => deep.map(|(k, d)| (k, d, None)),
            }
        };
        let hit = first_index(p.n_fluid, |i| verdict(i).is_some())?;
        let (k, d, n) = verdict(hit)?;
        let s = point(&p.pos(base + k));
        let why = match n {
            Some(n) => {
                let nn: Vec<String> = n.iter().map(|v| format!("{v:.3}")).collect();
                format!("{:.3} dp behind the face of coupling particle {k} at {s}, normal ({})", -dot(&d, &n) / dp, nn.join(", "))
            }
            None => format!("{:.3} dp from coupling particle {k} at {s}, no interface particle within dp", norm2(&d).sqrt() / dp),
        };
        Some(BlowUp { step: self.step, time: self.t, particle: p.id[hit] as u64, reason: format!("fluid particle {} entered the solid at {}: {why}", p.id[hit], point(&p.pos(hit))) })
    }

    pub fn stats(&mut self) -> StepStats {
        let mass = self.total_mass();
        let p = &self.parts;
        let m = &p.mass;
        let n = p.n_fluid;
        StepStats {
            v_max: self.v_max(),
            kinetic_energy: fixed_order_sum(n, |i| 0.5 * m[i] * norm2(&p.vel(i))),
            momentum_x: fixed_order_sum(n, |i| m[i] * p.v[0][i]),
            momentum_y: fixed_order_sum(n, |i| m[i] * p.v[1][i]),
            momentum_z: if D == 3 { fixed_order_sum(n, |i| m[i] * p.v[2][i]) } else { 0.0 },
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
    pub fn total_fluid_force(&self) -> [f64; D] {
        let p = &self.parts;
        let m = &p.mass;
        std::array::from_fn(|c| fixed_order_sum(p.n_fluid, |i| m[i] * p.a[c][i]))
    }

    /// Reaction of every wall dummy at the last evaluation (N/m), the same
    /// pairwise form as the solid's; computed only with the momentum-conserving
    /// interface (otherwise zero).
    pub fn total_wall_reaction(&self) -> [f64; D] {
        self.wall_reaction
    }

    /// Probe values in configured order.
    pub fn probe_values(&self) -> Vec<f64> {
        self.cfg.probes.iter().map(|pr| self.probe(pr)).collect()
    }

    fn probe(&self, pr: &Probe) -> f64 {
        let mut shift = [0.0; D];
        if let Some(m) = self.tank_motion() {
            shift[m.axis as usize] = crate::motion::wall_motion(m, self.t).0;
        }
        // Probe positions are in the tank's frame: they move with the walls.
        let at: [f64; D] = crate::solver::setup::point_of(pr.x, pr.y, pr.z);
        let at: [f64; D] = std::array::from_fn(|c| at[c] + shift[c]);
        let up = D - 1;
        match ProbeKind::try_from(pr.kind) {
            Ok(ProbeKind::ProbeSurfaceElevation) => crate::probes::surface_elevation(at, &self.parts, self.grid_fluid(), &self.kernel, &self.domain) - shift[up],
            Ok(ProbeKind::ProbePressure) if pr.interpolate => crate::probes::pressure_fitted(at, &self.parts, self.grid_fluid(), &self.kernel),
            Ok(ProbeKind::ProbePressure) => crate::probes::pressure_at(at, &self.parts, self.grid_fluid(), &self.kernel),
            Ok(ProbeKind::ProbeFrontX) => {
                let p = &self.parts;
                (0..p.n_fluid).map(|i| p.x[0][i]).fold(f64::NEG_INFINITY, f64::max) - shift[0]
            }
            _ => f64::NAN,
        }
    }

    /// The current grid (rebuilt at the last evaluation; positions have not moved since).
    fn grid_fluid(&self) -> &CellGrid<D> {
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
            let pick = |v: &Vec<f64>| order.iter().map(|&i| v[i]).collect::<Vec<f64>>();
            (s.x, s.y, s.vx, s.vy) = (pick(&p.x[0]), pick(&p.x[1]), pick(&p.v[0]), pick(&p.v[1]));
            if D == 3 {
                (s.z, s.vz) = (pick(&p.x[2]), pick(&p.v[2]));
            }
            s.pressure = order.iter().map(|&i| p.p[i]).collect();
            s.density = order.iter().map(|&i| p.rho[i]).collect();
            s.fluid_count = nf as u64;
            s.particle_id = order[..nf].iter().map(|&i| p.id[i] as u64).collect();
        }
        s
    }
}
