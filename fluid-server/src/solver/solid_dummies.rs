//! The solid's coupling particles as the fluid's dummies (Eq. 8-9): taken
//! from each exchange (checked: inside the domain, with a plausible volume),
//! and, with the multi-rate option, extrapolated between exchanges.

use super::{FluidError, FluidSolver};
use cosim_proto::{FluidLoads, SolidKinematics};

impl FluidSolver {
    /// Takes the solid's coupling particles (the solid at step n) as dummies.
    pub fn set_solid(&mut self, s: &SolidKinematics, initial: bool) -> Result<(), FluidError> {
        s.validate().map_err(FluidError::Request)?;
        // Inside the domain, with a volume within four decades of a fluid
        // particle's either way (the solid's spacing is of the fluid's order).
        let (d, cell) = (&self.domain, self.cfg.dp * self.cfg.dp);
        if let Some(k) = (0..s.len()).find(|&k| !d.contains(s.x[k], s.y[k]) || !(s.volume[k] >= 1e-4 * cell && s.volume[k] <= 1e4 * cell)) {
            return Err(FluidError::Request(format!(
                "SolidKinematics particle {k} at ({}, {}) with volume {}: outside the domain, or a volume not within 1e-4..1e4 dp^2",
                s.x[k], s.y[k], s.volume[k]
            )));
        }
        let use_a = !self.cfg.ignore_solid_acceleration;
        if use_a && s.ax.is_empty() && !s.is_empty() {
            return Err(FluidError::Request("SolidKinematics.ax and ay are empty, but Eq. 8 uses the solid's acceleration (ignore_solid_acceleration is off)".into()));
        }
        let p = &mut self.parts;
        if initial {
            let base = p.n_fluid + p.n_wall;
            p.n_solid = s.len();
            for v in [&mut p.x, &mut p.y, &mut p.vx, &mut p.vy, &mut p.p] {
                v.truncate(base);
                v.resize(base + s.len(), 0.0);
            }
            p.rho.truncate(base);
            p.rho.resize(base + s.len(), self.cfg.rho0);
            for v in [&mut p.dummy_ax, &mut p.dummy_ay, &mut p.dummy_volume] {
                v.truncate(p.n_wall);
                v.resize(p.n_wall + s.len(), 0.0);
            }
            self.loads = FluidLoads { pressure: vec![0.0; s.len()], force_x: vec![0.0; s.len()], force_y: vec![0.0; s.len()] };
        } else if s.len() != p.n_solid {
            return Err(FluidError::Request(format!("solid kinematics has {} coupling particles, Configure had {}", s.len(), p.n_solid)));
        }
        let base = p.first_solid();
        for k in 0..s.len() {
            p.x[base + k] = s.x[k];
            p.y[base + k] = s.y[k];
            p.vx[base + k] = s.vx[k];
            p.vy[base + k] = s.vy[k];
            p.dummy_ax[p.n_wall + k] = if use_a { s.ax[k] } else { 0.0 };
            p.dummy_ay[p.n_wall + k] = if use_a { s.ay[k] } else { 0.0 };
            p.dummy_volume[p.n_wall + k] = s.volume[k];
        }
        self.solid_exchange.0 = self.t;
        self.solid_exchange.1.clear();
        // The acceleration only where Eq. 8 uses it (`ignore_solid_acceleration`:
        // the particle-scale accelerations of a light structure are noise).
        let a = |v: &[f64], k: usize| if use_a { v[k] } else { 0.0 };
        self.solid_exchange.1.extend((0..s.len()).map(|k| [s.x[k], s.y[k], s.vx[k], s.vy[k], a(&s.ax, k), a(&s.ay, k)]));
        self.iface.clear();
        self.iface_normal.clear();
        self.iface_normal.resize(s.len(), None);
        for (k, &i) in s.interface_index.iter().enumerate() {
            self.iface.push((i as usize, [s.normal_x[k], s.normal_y[k]], s.segment_length[k]));
            self.iface_normal[i as usize] = Some([s.normal_x[k], s.normal_y[k]]);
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
        for (k, e) in self.solid_exchange.1.iter().enumerate() {
            p.x[base + k] = e[0] + tau * (e[2] + 0.5 * tau * e[4]);
            p.y[base + k] = e[1] + tau * (e[3] + 0.5 * tau * e[5]);
            p.vx[base + k] = e[2] + tau * e[4];
            p.vy[base + k] = e[3] + tau * e[5];
        }
    }
}
