//! SaveState / RestoreState: the fluid's state between two Advance calls,
//! for checkpoints. It holds the particles as stored (cell order, with the
//! ids), the rates and loads of the last evaluation, the solid's last
//! exchange and the clocks. The pair caches of the last momentum pass are
//! not stored: they depend on the positions alone, so a restore rebuilds
//! them at the stored positions (the walls left where that pass saw them)
//! and then puts back the rates, which also depend on the velocities of the
//! half step and cannot be recomputed after the closing kick.

use super::{Fluid, FluidError};
use cosim_proto::{digest, SolverState, StateArrays};
use prost::Message;

pub const FORMAT: &str = "cosim.fluid-server.state";
pub const VERSION: u32 = 1;

impl<const D: usize> Fluid<D> {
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
        p.n_fluid = nf;
        for c in 0..D {
            p.x[c] = finite(AXES[c], n)?;
            p.v[c] = finite(&format!("v{}", AXES[c]), n)?;
            p.a[c] = finite(&format!("a{}", AXES[c]), nf)?;
            p.dummy_a[c] = finite(&format!("dummy_a{}", AXES[c]), nd)?;
        }
        (p.rho, p.p) = (finite("rho", n)?, finite("p", n)?);
        (p.drho, p.mass) = (finite("drho", nf)?, finite("mass", nf)?);
        p.dummy_volume = finite("dummy_volume", nd)?;
        p.id = ids.iter().map(|&i| i as u32).collect();
        let clock = finite("clock", 3 + D)?;
        (self.t, self.escaped_mass, self.solid_exchange.0) = (clock[0], clock[1], clock[2 + D]);
        self.step = a.integers("step", Some(1))?[0];
        let ex = finite("solid_exchange", 3 * D * ns)?;
        self.solid_exchange.1 = ex.chunks_exact(3 * D).map(|c| std::array::from_fn(|q| std::array::from_fn(|k| c[q * D + k]))).collect();
        let index = a.integers("iface_index", None)?;
        let faces = finite("iface", (D + 1) * index.len())?;
        if let Some(k) = index.iter().position(|&i| i as usize >= ns) {
            return Err(format!("`iface_index`[{k}] = {} out of range", index[k]));
        }
        self.iface = index.iter().zip(faces.chunks_exact(D + 1)).map(|(&i, f)| (i as usize, std::array::from_fn(|k| f[k]), f[D])).collect();
        let set = a.integers("iface_normal_set", Some(ns))?;
        let normals = finite("iface_normal", D * ns)?;
        self.iface_normal = set.iter().zip(normals.chunks_exact(D)).map(|(&s, n)| (s != 0).then_some(std::array::from_fn(|k| n[k]))).collect();
        for name in LOADS[..1 + D].iter() {
            finite(name, ns)?;
        }
        self.blow_up = None;
        Ok(())
    }
}

/// The axes' names, as the state's arrays are named.
const AXES: [&str; 3] = ["x", "y", "z"];
const LOADS: [&str; 4] = ["loads_pressure", "loads_force_x", "loads_force_y", "loads_force_z"];

impl<const D: usize> cosim_proto::Checkpointed for Fluid<D> {
    /// The state a later RestoreState continues from bit for bit.
    fn save_state(&self) -> SolverState {
        let p = &self.parts;
        let mut a = StateArrays::default();
        a.put_integers("counts", [p.n_fluid, p.n_wall, p.n_solid].map(|n| n as u64));
        a.put_integers("id", p.id.iter().map(|&i| i as u64));
        for c in 0..D {
            a.put(AXES[c], p.x[c].iter().copied());
        }
        for c in 0..D {
            a.put(&format!("v{}", AXES[c]), p.v[c].iter().copied());
        }
        for (name, v) in [("rho", &p.rho), ("p", &p.p), ("drho", &p.drho)] {
            a.put(name, v.iter().copied());
        }
        for c in 0..D {
            a.put(&format!("a{}", AXES[c]), p.a[c].iter().copied());
        }
        a.put("mass", p.mass.iter().copied());
        for c in 0..D {
            a.put(&format!("dummy_a{}", AXES[c]), p.dummy_a[c].iter().copied());
        }
        a.put("dummy_volume", p.dummy_volume.iter().copied());
        a.put("clock", [self.t, self.escaped_mass].into_iter().chain(self.wall_reaction).chain([self.solid_exchange.0]));
        a.put_integers("step", [self.step]);
        a.put("solid_exchange", self.solid_exchange.1.iter().flatten().flatten().copied());
        a.put_integers("iface_index", self.iface.iter().map(|f| f.0 as u64));
        a.put("iface", self.iface.iter().flat_map(|f| f.1.into_iter().chain([f.2])));
        a.put_integers("iface_normal_set", self.iface_normal.iter().map(|n| n.is_some() as u64));
        a.put("iface_normal", self.iface_normal.iter().flat_map(|n| n.unwrap_or([0.0; D])));
        let l = &self.loads;
        for (name, v) in LOADS.iter().zip([&l.pressure, &l.force_x, &l.force_y, &l.force_z]).take(1 + D) {
            a.put(name, v.iter().copied());
        }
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
        for c in 0..D {
            p.a[c].copy_from_slice(v(&format!("a{}", AXES[c]))?);
        }
        p.p.copy_from_slice(v("p")?);
        p.rho.copy_from_slice(v("rho")?);
        p.update_pair_factors();
        self.loads.pressure.copy_from_slice(v("loads_pressure")?);
        self.loads.force_x.copy_from_slice(v("loads_force_x")?);
        self.loads.force_y.copy_from_slice(v("loads_force_y")?);
        if D == 3 {
            self.loads.force_z.copy_from_slice(v("loads_force_z")?);
        }
        let clock = v("clock")?;
        self.wall_reaction = std::array::from_fn(|c| clock[2 + c]);
        Ok(self.stable_dt())
    }
}
