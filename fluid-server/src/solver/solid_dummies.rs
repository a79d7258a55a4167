//! The solid's coupling particles as the fluid's dummies (Eq. 8-9): taken
//! from each exchange (checked: inside the domain, with a plausible volume),
//! and, with the multi-rate option, extrapolated between exchanges.

use super::{Fluid, FluidError};
use cosim_proto::{FluidLoads, SolidKinematics};

impl<const D: usize> Fluid<D> {
    /// Takes the solid's coupling particles (the solid at step n) as dummies.
    pub fn set_solid(&mut self, s: &SolidKinematics, initial: bool) -> Result<(), FluidError> {
        s.validate().map_err(FluidError::Request)?;
        let n = s.len();
        if D == 3 {
            for (name, len) in [("z", s.z.len()), ("vz", s.vz.len())] {
                if len != n {
                    return Err(FluidError::Request(format!("SolidKinematics.{name} has {len} entries for {n} coupling particles (a 3-D fluid needs z components)")));
                }
            }
            if !s.ax.is_empty() && s.az.len() != n {
                return Err(FluidError::Request(format!("SolidKinematics.az has {} entries for {n} coupling particles", s.az.len())));
            }
            if s.normal_z.len() != s.interface_index.len() {
                return Err(FluidError::Request(format!("SolidKinematics.normal_z has {} entries for {} interface particles", s.normal_z.len(), s.interface_index.len())));
            }
        }
        let comp = |a: &[f64], b: &[f64], c: &[f64], k: usize| -> [f64; D] {
            let v = [a[k], b[k], if D == 3 { c[k] } else { 0.0 }];
            std::array::from_fn(|i| v[i])
        };
        // Inside the domain, with a volume within four decades of a fluid
        // particle's either way (the solid's spacing is of the fluid's order).
        let (d, cell) = (&self.domain, if D == 2 { self.cfg.dp * self.cfg.dp } else { self.cfg.dp.powi(3) });
        if let Some(k) = (0..n).find(|&k| !d.contains(&comp(&s.x, &s.y, &s.z, k)) || !(s.volume[k] >= 1e-4 * cell && s.volume[k] <= 1e4 * cell)) {
            let at = if D == 2 { format!("({}, {})", s.x[k], s.y[k]) } else { format!("({}, {}, {})", s.x[k], s.y[k], s.z[k]) };
            return Err(FluidError::Request(format!("SolidKinematics particle {k} at {at} with volume {}: outside the domain, or a volume not within 1e-4..1e4 dp^{D}", s.volume[k])));
        }
        let use_a = !self.cfg.ignore_solid_acceleration;
        if use_a && s.ax.is_empty() && !s.is_empty() {
            return Err(FluidError::Request("SolidKinematics.ax and ay are empty, but Eq. 8 uses the solid's acceleration (ignore_solid_acceleration is off)".into()));
        }
        let p = &mut self.parts;
        if initial {
            let base = p.n_fluid + p.n_wall;
            p.n_solid = n;
            for v in p.x.iter_mut().chain(p.v.iter_mut()).chain([&mut p.p]) {
                v.truncate(base);
                v.resize(base + n, 0.0);
            }
            p.rho.truncate(base);
            p.rho.resize(base + n, self.cfg.rho0);
            for v in p.dummy_a.iter_mut().chain([&mut p.dummy_volume]) {
                v.truncate(p.n_wall);
                v.resize(p.n_wall + n, 0.0);
            }
            let z = if D == 3 { vec![0.0; n] } else { Vec::new() };
            self.loads = FluidLoads { pressure: vec![0.0; n], force_x: vec![0.0; n], force_y: vec![0.0; n], force_z: z };
        } else if n != p.n_solid {
            return Err(FluidError::Request(format!("solid kinematics has {} coupling particles, Configure had {}", n, p.n_solid)));
        }
        let base = p.first_solid();
        // The acceleration only where Eq. 8 uses it (`ignore_solid_acceleration`:
        // the particle-scale accelerations of a light structure are noise).
        let a = |k: usize| if use_a { comp(&s.ax, &s.ay, &s.az, k) } else { [0.0; D] };
        self.solid_exchange.0 = self.t;
        self.solid_exchange.1.clear();
        for k in 0..n {
            let (x, v, ak) = (comp(&s.x, &s.y, &s.z, k), comp(&s.vx, &s.vy, &s.vz, k), a(k));
            for c in 0..D {
                p.x[c][base + k] = x[c];
                p.v[c][base + k] = v[c];
                p.dummy_a[c][p.n_wall + k] = ak[c];
            }
            p.dummy_volume[p.n_wall + k] = s.volume[k];
            self.solid_exchange.1.push([x, v, ak]);
        }
        self.iface.clear();
        self.iface_normal.clear();
        self.iface_normal.resize(n, None);
        for (k, &i) in s.interface_index.iter().enumerate() {
            let nk = comp(&s.normal_x, &s.normal_y, &s.normal_z, k);
            self.iface.push((i as usize, nk, s.segment_length[k]));
            self.iface_normal[i as usize] = Some(nk);
        }
        // Corners (option `interface_corners`) carry a force, not a face.
        for &i in &s.corner_index {
            self.iface_normal[i as usize] = None;
        }
        Ok(())
    }

    /// Multi-rate option (several fluid substeps per exchange): the solid's
    /// coupling particles at the current time, extrapolated from the exchange
    /// with its velocity and acceleration (the latter left out with
    /// `ignore_solid_acceleration`). Unused in the paper's scheme (one
    /// substep per exchange, the solid held at step n).
    pub(super) fn extrapolate_solid(&mut self) {
        let p = &mut self.parts;
        let base = p.first_solid();
        let tau = self.t - self.solid_exchange.0;
        for (k, [x, v, a]) in self.solid_exchange.1.iter().enumerate() {
            for c in 0..D {
                p.x[c][base + k] = x[c] + tau * (v[c] + 0.5 * tau * a[c]);
                p.v[c][base + k] = v[c] + tau * a[c];
            }
        }
    }
}
