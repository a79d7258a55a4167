//! Retakes (contract 2.1): the fluid's whole state at a step's start kept in
//! memory, and put back for the implicit coupling to take the step again.
//! Unlike RestoreState, which rebuilds the pair caches with an evaluation,
//! a rewind copies them back too: a retake costs two copies, no evaluation.

use super::Fluid;
use crate::forces::{BandPairs, ChunkPairs};
use crate::particles::Particles;
use cosim_proto::{BlowUp, FluidLoads, Retake};
use sph::CellGrid;

/// Everything an Advance changes (the rest is configuration).
pub(super) struct Kept<const D: usize> {
    parts: Particles<D>,
    grid: CellGrid<D>,
    t: f64,
    step: u64,
    iface: Vec<(usize, [f64; D], f64)>,
    iface_normal: Vec<Option<[f64; D]>>,
    loads: FluidLoads,
    pairs: Vec<ChunkPairs>,
    bands: Vec<BandPairs<D>>,
    correction: Vec<crate::correction::Sym>,
    wall_reaction: [f64; D],
    reaction: Vec<[f64; D]>,
    blow_up: Option<BlowUp>,
    solid_exchange: (f64, Vec<[[f64; D]; 3]>),
    mass_by_id: Vec<f64>,
    escaped_mass: f64,
}

/// `dst` becomes `src` element by element, in the buffers `dst` has.
fn copy_each<T: Default>(dst: &mut Vec<T>, src: &[T], copy: impl Fn(&mut T, &T)) {
    dst.truncate(src.len());
    dst.resize_with(src.len(), T::default);
    dst.iter_mut().zip(src).for_each(|(d, s)| copy(d, s));
}

impl<const D: usize> Kept<D> {
    fn of(s: &Fluid<D>) -> Kept<D> {
        Kept {
            parts: s.parts.clone(),
            grid: s.grid.clone(),
            t: s.t,
            step: s.step,
            iface: s.iface.clone(),
            iface_normal: s.iface_normal.clone(),
            loads: s.loads.clone(),
            pairs: s.pairs.clone(),
            bands: s.bands.clone(),
            correction: s.correction.clone(),
            wall_reaction: s.wall_reaction,
            reaction: s.reaction.clone(),
            blow_up: s.blow_up.clone(),
            solid_exchange: s.solid_exchange.clone(),
            mass_by_id: s.mass_by_id.clone(),
            escaped_mass: s.escaped_mass,
        }
    }
}

/// Copies the dynamic state from `s` to `d` (both ways, one list).
macro_rules! exchange_state {
    ($d:expr, $s:expr) => {{
        let (d, s) = ($d, $s);
        d.parts.copy_from(&s.parts);
        d.grid.copy_from(&s.grid);
        (d.t, d.step, d.wall_reaction, d.escaped_mass) = (s.t, s.step, s.wall_reaction, s.escaped_mass);
        d.iface.clone_from(&s.iface);
        d.iface_normal.clone_from(&s.iface_normal);
        d.loads.pressure.clone_from(&s.loads.pressure);
        d.loads.force_x.clone_from(&s.loads.force_x);
        d.loads.force_y.clone_from(&s.loads.force_y);
        d.loads.force_z.clone_from(&s.loads.force_z);
        copy_each(&mut d.pairs, &s.pairs, ChunkPairs::copy_from);
        copy_each(&mut d.bands, &s.bands, BandPairs::copy_from);
        d.correction.clone_from(&s.correction);
        d.reaction.clone_from(&s.reaction);
        d.blow_up.clone_from(&s.blow_up);
        d.solid_exchange.0 = s.solid_exchange.0;
        d.solid_exchange.1.clone_from(&s.solid_exchange.1);
        d.mass_by_id.clone_from(&s.mass_by_id);
    }};
}

impl<const D: usize> Retake for Fluid<D> {
    fn keep(&mut self) {
        match self.kept.take() {
            Some(mut k) => {
                exchange_state!(&mut *k, &*self);
                self.kept = Some(k);
            }
            None => self.kept = Some(Box::new(Kept::of(self))),
        }
    }

    fn rewind(&mut self) -> bool {
        let Some(k) = self.kept.take() else { return false };
        exchange_state!(&mut *self, &*k);
        self.kept = Some(k);
        true
    }
}
