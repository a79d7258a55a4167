//! Structure-of-arrays particle storage. One index space for the whole scene:
//! fluid particles `0..n_fluid`, wall dummies `n_fluid..n_fluid + n_wall`,
//! solid dummies (the solid's coupling particles) after them. Fluid particles
//! are kept in cell order (re-sorted as they move); `id` maps each back to its
//! creation index so output order is stable.

#[derive(Clone, Debug, Default)]
pub struct Particles {
    pub n_fluid: usize,
    pub n_wall: usize,
    pub n_solid: usize,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    /// Density: evolved for fluid (Eq. 4), from Eq. 9 for dummies.
    pub rho: Vec<f64>,
    /// Pressure: Eq. 3 for fluid, Eq. 8 for dummies.
    pub p: Vec<f64>,
    /// Dummy particles only (indexed from 0 = first wall particle): acceleration
    /// a_s of Eq. 8 and volume.
    pub dummy_ax: Vec<f64>,
    pub dummy_ay: Vec<f64>,
    pub dummy_volume: Vec<f64>,
    /// Wall particles: reference position (before prescribed motion).
    pub wall_x0: Vec<f64>,
    pub wall_y0: Vec<f64>,
    /// Fluid rates from the last evaluation.
    pub drho: Vec<f64>,
    pub ax: Vec<f64>,
    pub ay: Vec<f64>,
    /// Fluid creation index.
    pub id: Vec<u32>,
    /// Fluid particle masses (constant), kg/m.
    pub mass: Vec<f64>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    pub fn n_dummy(&self) -> usize {
        self.n_wall + self.n_solid
    }
    pub fn first_solid(&self) -> usize {
        self.n_fluid + self.n_wall
    }

    /// Puts the fluid particles in the order `perm` (a permutation of 0..n_fluid),
    /// using `scratch` (no allocation once it has grown).
    pub fn permute_fluid(&mut self, perm: &[u32], scratch: &mut Vec<f64>) {
        let n = self.n_fluid;
        debug_assert_eq!(perm.len(), n);
        scratch.resize(n, 0.0);
        for a in [&mut self.x, &mut self.y, &mut self.vx, &mut self.vy, &mut self.rho, &mut self.p, &mut self.drho, &mut self.ax, &mut self.ay, &mut self.mass] {
            for (k, &i) in perm.iter().enumerate() {
                scratch[k] = a[i as usize];
            }
            a[..n].copy_from_slice(&scratch[..n]);
        }
        let old: Vec<u32> = perm.iter().map(|&i| self.id[i as usize]).collect();
        self.id.copy_from_slice(&old);
    }
}
