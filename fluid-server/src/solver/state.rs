//! SaveState / RestoreState: the fluid's state between two Advance calls,
//! for checkpoints. It holds the particles as stored (cell order, with the
//! ids), the rates and loads of the last evaluation, the solid's last
//! exchange and the clocks. The pair caches of the last momentum pass are
//! not stored: they depend on the positions alone, so a restore rebuilds
//! them at the stored positions (the walls left where that pass saw them)
//! and then puts back the rates, which also depend on the velocities of the
//! half step and cannot be recomputed after the closing kick.

use super::{FluidError, FluidSolver};
use cosim_proto::{digest, SolverState, StateArrays};
use prost::Message;

pub const FORMAT: &str = "cosim.fluid-server.state";
pub const VERSION: u32 = 1;

impl FluidSolver {
    fn config_digest(&self) -> u64 {
        digest(&self.cfg.encode_to_vec())
    }

    fn restore_arrays(&mut self, a: &StateArrays) -> Result<(), String> {
        let counts = a.integers("counts", Some(3))?;
        let (nf, nw, ns) = (counts[0] as usize, counts[1] as usize, counts[2] as usize);
        let p = &self.parts;
        if nw != p.n_wall || ns != p.n_solid || nf > self.mass_by_id.len() {
            return Err(format!("{nf} fluid, {nw} wall and {ns} solid particles; Configure made {} (fluid at most), {} and {}", self.mass_by_id.len(), p.n_wall, p.n_solid));
        }
        let (n, nd) = (nf + nw + ns, nw + ns);
        let finite = |name: &str, len: usize| -> Result<Vec<f64>, String> {
            let v = a.values(name, Some(len))?;
            match v.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(format!("`{name}`[{i}] is not finite")),
                None => Ok(v.to_vec()),
            }
        };
        let ids = a.integers("id", Some(nf))?;
        if let Some(i) = ids.iter().position(|&i| i as usize >= self.mass_by_id.len()) {
            return Err(format!("`id`[{i}] = {} out of range", ids[i]));
        }
        let p = &mut self.parts;
        (p.n_fluid, p.x, p.y, p.vx, p.vy, p.rho, p.p) = (nf, finite("x", n)?, finite("y", n)?, finite("vx", n)?, finite("vy", n)?, finite("rho", n)?, finite("p", n)?);
        (p.drho, p.ax, p.ay, p.mass) = (finite("drho", nf)?, finite("ax", nf)?, finite("ay", nf)?, finite("mass", nf)?);
        (p.dummy_ax, p.dummy_ay, p.dummy_volume) = (finite("dummy_ax", nd)?, finite("dummy_ay", nd)?, finite("dummy_volume", nd)?);
        p.id = ids.iter().map(|&i| i as u32).collect();
        let clock = finite("clock", 5)?;
        (self.t, self.escaped_mass, self.solid_exchange.0) = (clock[0], clock[1], clock[4]);
        self.step = a.integers("step", Some(1))?[0];
        let ex = finite("solid_exchange", 6 * ns)?;
        self.solid_exchange.1 = ex.chunks_exact(6).map(|c| [c[0], c[1], c[2], c[3], c[4], c[5]]).collect();
        let index = a.integers("iface_index", None)?;
        let faces = finite("iface", 3 * index.len())?;
        if let Some(k) = index.iter().position(|&i| i as usize >= ns) {
            return Err(format!("`iface_index`[{k}] = {} out of range", index[k]));
        }
        self.iface = index.iter().zip(faces.chunks_exact(3)).map(|(&i, f)| (i as usize, [f[0], f[1]], f[2])).collect();
        let set = a.integers("iface_normal_set", Some(ns))?;
        let normals = finite("iface_normal", 2 * ns)?;
        self.iface_normal = set.iter().zip(normals.chunks_exact(2)).map(|(&s, n)| (s != 0).then_some([n[0], n[1]])).collect();
        for name in ["loads_pressure", "loads_force_x", "loads_force_y"] {
            finite(name, ns)?;
        }
        self.blow_up = None;
        Ok(())
    }
}

impl cosim_proto::Checkpointed for FluidSolver {
    /// The state a later RestoreState continues from bit for bit.
    fn save_state(&self) -> SolverState {
        let p = &self.parts;
        let mut a = StateArrays::default();
        a.put_integers("counts", [p.n_fluid, p.n_wall, p.n_solid].map(|n| n as u64));
        a.put_integers("id", p.id.iter().map(|&i| i as u64));
        for (name, v) in [("x", &p.x), ("y", &p.y), ("vx", &p.vx), ("vy", &p.vy), ("rho", &p.rho), ("p", &p.p)] {
            a.put(name, v.iter().copied());
        }
        for (name, v) in [("drho", &p.drho), ("ax", &p.ax), ("ay", &p.ay), ("mass", &p.mass), ("dummy_ax", &p.dummy_ax), ("dummy_ay", &p.dummy_ay), ("dummy_volume", &p.dummy_volume)] {
            a.put(name, v.iter().copied());
        }
        a.put("clock", [self.t, self.escaped_mass, self.wall_reaction[0], self.wall_reaction[1], self.solid_exchange.0]);
        a.put_integers("step", [self.step]);
        a.put("solid_exchange", self.solid_exchange.1.iter().flatten().copied());
        a.put_integers("iface_index", self.iface.iter().map(|f| f.0 as u64));
        a.put("iface", self.iface.iter().flat_map(|f| [f.1[0], f.1[1], f.2]));
        a.put_integers("iface_normal_set", self.iface_normal.iter().map(|n| n.is_some() as u64));
        a.put("iface_normal", self.iface_normal.iter().flat_map(|n| n.unwrap_or_default()));
        a.put("loads_pressure", self.loads.pressure.iter().copied());
        a.put("loads_force_x", self.loads.force_x.iter().copied());
        a.put("loads_force_y", self.loads.force_y.iter().copied());
        SolverState::of_arrays(FORMAT, VERSION, self.t, self.step, self.config_digest(), &a)
    }

    /// Takes a state SaveState gave under the same configuration; the stable
    /// step after it.
    fn restore_state(&mut self, s: &SolverState) -> Result<f64, FluidError> {
        let a = s.arrays(FORMAT, VERSION, self.config_digest()).map_err(FluidError::State)?;
        if let Err(e) = self.restore_arrays(&a) {
            // Part of the state may be in: no further step from it.
            self.advancing.halted = Some(format!("a RestoreState failed ({e}); Configure again"));
            return Err(FluidError::State(format!("state not restored: {e}")));
        }
        self.advancing.halted = None;
        // The grid and the pair caches at the stored positions, then the
        // stored rates and loads over what that pass computed.
        self.evaluate_in_place();
        let v = |name: &str| a.values(name, None).map_err(FluidError::State);
        let p = &mut self.parts;
        p.ax.copy_from_slice(v("ax")?);
        p.ay.copy_from_slice(v("ay")?);
        p.p.copy_from_slice(v("p")?);
        p.rho.copy_from_slice(v("rho")?);
        p.update_pair_factors();
        self.loads.pressure.copy_from_slice(v("loads_pressure")?);
        self.loads.force_x.copy_from_slice(v("loads_force_x")?);
        self.loads.force_y.copy_from_slice(v("loads_force_y")?);
        let clock = v("clock")?;
        self.wall_reaction = [clock[2], clock[3]];
        Ok(self.stable_dt())
    }
}
