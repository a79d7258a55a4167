//! The walls' prescribed motion (the tank's and each moving wall's) and the
//! no-penetration option, which holds the fluid out of every dummy.

use super::*;
use crate::motion::wall_motion;
use sph::math::dot;

impl<const D: usize> Fluid<D> {
    /// Each motion's (S, v, a) at time t, into `moved`.
    fn motions_at(&mut self, t: f64) {
        for (now, m) in self.moved.iter_mut().zip(&self.motions) {
            *now = wall_motion(m, t);
        }
    }

    /// The tank's motion, which the probe points follow.
    pub(super) fn tank_motion(&self) -> Option<&WallMotion> {
        self.tank_moves.then(|| &self.motions[0])
    }

    /// Moves the wall dummies to their prescribed position at time t.
    pub(super) fn move_walls(&mut self, t: f64) {
        self.drive_walls(t, true);
    }

    /// The moving walls' velocities at time t, their positions left where
    /// they are (the continuity pass at mid-step).
    pub(super) fn walls_at_velocity(&mut self, t: f64) {
        self.drive_walls(t, false);
    }

    /// Each moving wall dummy's velocity at time t along its motion's axis
    /// (zero across it), and with `positions` its displacement and its
    /// acceleration (Eq. 8's a_d) too.
    fn drive_walls(&mut self, t: f64, positions: bool) {
        if self.motions.is_empty() {
            return;
        }
        self.motions_at(t);
        let p = &mut self.parts;
        let nf = p.n_fluid;
        for (k, &g) in self.mover.iter().enumerate() {
            if g == FIXED {
                continue;
            }
            let (axis, (s, v, a)) = (self.motions[g as usize].axis as usize, self.moved[g as usize]);
            let along = |q: f64, c: usize| if c == axis { q } else { 0.0 };
            for c in 0..D {
                p.v[c][nf + k] = along(v, c);
            }
            if positions {
                for c in 0..D {
                    p.x[c][nf + k] = p.wall_x0[c][k] + along(s, c);
                    p.dummy_a[c][k] = along(a, c);
                }
            }
        }
    }

    /// Option `wall_no_penetration`: each fluid particle within dp / 2 of a
    /// dummy (wall or solid) and approaching it loses the approaching part
    /// of its velocity relative to that dummy, w.n n with n the unit vector
    /// from the dummy to it, dummy by dummy in the grid's order (a gather:
    /// each particle writes only its own velocity). Momentum is not passed
    /// on to the solid: the correction acts where Eq. 8's pressure has
    /// failed, on a few particles of an impact.
    pub(super) fn hold_out(&mut self) {
        let p = &mut self.parts;
        let nf = p.n_fluid;
        let reach2 = 0.25 * self.cfg.dp * self.cfg.dp;
        let (x, grid) = (slices(&p.x), &self.grid);
        // The fluid's velocities into rows, corrected, and back.
        let rows = &mut self.rows;
        rows.resize(nf, [0.0; D]);
        let v = slices(&p.v);
        rows.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, vi)| {
            *vi = std::array::from_fn(|c| v[c][i]);
            grid.for_each_neighbour(std::array::from_fn(|c| x[c][i]), reach2, x, |j, d, r2| {
                if j < nf || r2 == 0.0 {
                    return;
                }
                let w: [f64; D] = std::array::from_fn(|c| vi[c] - v[c][j]);
                let wn = dot(&w, &d) / r2;
                if wn < 0.0 {
                    for c in 0..D {
                        vi[c] -= wn * d[c];
                    }
                }
            });
        });
        let rows = &self.rows;
        for (c, v) in p.v.iter_mut().enumerate() {
            v[..nf].par_iter_mut().zip(rows.par_iter()).with_min_len(4096).for_each(|(v, r)| *v = r[c]);
        }
    }
}
