//! Structure-of-arrays particle storage in `D` dimensions. One index space
//! for the whole scene: fluid particles `0..n_fluid`, wall dummies
//! `n_fluid..n_fluid + n_wall`, solid dummies (the solid's coupling
//! particles) after them. Fluid particles are kept in cell order (re-sorted
//! as they move); `id` maps each back to its creation index so output order
//! is stable. A vector field is one `Vec<f64>` per axis (`sph::math::Coords`).

use sph::math::Coords;

#[derive(Clone, Debug)]
pub struct Particles<const D: usize> {
    pub n_fluid: usize,
    pub n_wall: usize,
    pub n_solid: usize,
    /// Position and velocity, every particle.
    pub x: Coords<D>,
    pub v: Coords<D>,
    /// Density: evolved for fluid (Eq. 4), from Eq. 9 for dummies.
    pub rho: Vec<f64>,
    /// Pressure: Eq. 3 for fluid, Eq. 8 for dummies.
    pub p: Vec<f64>,
    /// Dummy particles only (indexed from 0 = first wall particle): acceleration
    /// a_s of Eq. 8 and volume.
    pub dummy_a: Coords<D>,
    pub dummy_volume: Vec<f64>,
    /// Wall particles: reference position (before prescribed motion).
    pub wall_x0: Coords<D>,
    /// Fluid rates from the last evaluation.
    pub drho: Vec<f64>,
    pub a: Coords<D>,
    /// Fluid creation index.
    pub id: Vec<u32>,
    /// Fluid particle masses (constant): kg/m in 2-D, kg in 3-D.
    pub mass: Vec<f64>,
    /// Per-particle factors of the pair sums, for every particle (fluid and
    /// dummy), refreshed by each evaluation so the pair loops divide less:
    /// m (a dummy's rho V, Eq. 5), p / rho^2 (Eq. 5) and V = m / rho (a dummy's
    /// own volume, Eq. 4).
    pub pair_mass: Vec<f64>,
    pub p_rho2: Vec<f64>,
    pub volume: Vec<f64>,
}

impl<const D: usize> Default for Particles<D> {
    fn default() -> Self {
        let e = || std::array::from_fn(|_| Vec::new());
        Particles {
            n_fluid: 0,
            n_wall: 0,
            n_solid: 0,
            x: e(),
            v: e(),
            rho: Vec::new(),
            p: Vec::new(),
            dummy_a: e(),
            dummy_volume: Vec::new(),
            wall_x0: e(),
            drho: Vec::new(),
            a: e(),
            id: Vec::new(),
            mass: Vec::new(),
            pair_mass: Vec::new(),
            p_rho2: Vec::new(),
            volume: Vec::new(),
        }
    }
}

impl<const D: usize> Particles<D> {
    /// Becomes a copy of `o` in the buffers it has (a retake's rewind).
    pub fn copy_from(&mut self, o: &Particles<D>) {
        let Particles { n_fluid, n_wall, n_solid, x, v, rho, p, dummy_a, dummy_volume, wall_x0, drho, a, id, mass, pair_mass, p_rho2, volume } = o;
        (self.n_fluid, self.n_wall, self.n_solid) = (*n_fluid, *n_wall, *n_solid);
        for k in 0..D {
            for (d, s) in [(&mut self.x[k], &x[k]), (&mut self.v[k], &v[k]), (&mut self.dummy_a[k], &dummy_a[k]), (&mut self.wall_x0[k], &wall_x0[k]), (&mut self.a[k], &a[k])] {
                d.clone_from(s);
            }
        }
        for (d, s) in [
            (&mut self.rho, rho),
            (&mut self.p, p),
            (&mut self.dummy_volume, dummy_volume),
            (&mut self.drho, drho),
            (&mut self.mass, mass),
            (&mut self.pair_mass, pair_mass),
            (&mut self.p_rho2, p_rho2),
            (&mut self.volume, volume),
        ] {
            d.clone_from(s);
        }
        self.id.clone_from(id);
    }

    pub fn len(&self) -> usize {
        self.x[0].len()
    }
    pub fn is_empty(&self) -> bool {
        self.x[0].is_empty()
    }
    pub fn n_dummy(&self) -> usize {
        self.n_wall + self.n_solid
    }
    pub fn first_solid(&self) -> usize {
        self.n_fluid + self.n_wall
    }

    /// Particle i's position.
    #[inline(always)]
    pub fn pos(&self, i: usize) -> [f64; D] {
        sph::math::at(sph::math::slices(&self.x), i)
    }

    /// Particle i's velocity.
    #[inline(always)]
    pub fn vel(&self, i: usize) -> [f64; D] {
        sph::math::at(sph::math::slices(&self.v), i)
    }

    /// Refreshes `pair_mass`, `p_rho2` and `volume` from the current
    /// densities and pressures.
    pub fn update_pair_factors(&mut self) {
        use rayon::prelude::*;
        let n = self.len();
        let nf = self.n_fluid;
        self.pair_mass.resize(n, 0.0);
        self.p_rho2.resize(n, 0.0);
        self.volume.resize(n, 0.0);
        let (rho, p, mass, dv) = (&self.rho, &self.p, &self.mass, &self.dummy_volume);
        self.pair_mass.par_iter_mut().zip(self.p_rho2.par_iter_mut()).zip(self.volume.par_iter_mut()).enumerate().with_min_len(2048).for_each(|(j, ((m, pr), v))| {
            let r = rho[j];
            *pr = p[j] / (r * r);
            if j < nf {
                *m = mass[j];
                *v = mass[j] / r;
            } else {
                *m = r * dv[j - nf];
                *v = dv[j - nf];
            }
        });
    }

    /// Removes the last `m` fluid particles (the dummies move down).
    pub fn truncate_fluid(&mut self, m: usize) {
        let nf = self.n_fluid;
        let cut = nf - m..nf;
        for a in self.x.iter_mut().chain(self.v.iter_mut()).chain([&mut self.rho, &mut self.p]) {
            a.drain(cut.clone());
        }
        for a in self.a.iter_mut().chain([&mut self.drho, &mut self.mass]) {
            a.truncate(nf - m);
        }
        self.id.truncate(nf - m);
        self.n_fluid = nf - m;
    }

    /// Puts the fluid particles in the order `perm` (a permutation of 0..n_fluid),
    /// using `scratch` and `id_scratch` (no allocation once they have grown).
    pub fn permute_fluid(&mut self, perm: &[u32], scratch: &mut Vec<f64>, id_scratch: &mut Vec<u32>) {
        let n = self.n_fluid;
        debug_assert_eq!(perm.len(), n);
        scratch.resize(n, 0.0);
        for a in self.x.iter_mut().chain(self.v.iter_mut()).chain([&mut self.rho, &mut self.p, &mut self.drho]).chain(self.a.iter_mut()).chain([&mut self.mass]) {
            for (k, &i) in perm.iter().enumerate() {
                scratch[k] = a[i as usize];
            }
            a[..n].copy_from_slice(&scratch[..n]);
        }
        id_scratch.clear();
        id_scratch.extend(perm.iter().map(|&i| self.id[i as usize]));
        self.id[..n].copy_from_slice(id_scratch);
    }
}
