//! The walls' prescribed motion (the tank's and each moving wall's) and the
//! no-penetration option, which holds the fluid out of every dummy.

use super::*;
use crate::motion::wall_motion;

impl FluidSolver {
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
            let (axis, (s, v, a)) = (self.motions[g as usize].axis, self.moved[g as usize]);
            let along = |q: f64| if axis == 0 { (q, 0.0) } else { (0.0, q) };
            (p.vx[nf + k], p.vy[nf + k]) = along(v);
            if positions {
                let (ox, oy) = along(s);
                p.x[nf + k] = p.wall_x0[k] + ox;
                p.y[nf + k] = p.wall_y0[k] + oy;
                (p.dummy_ax[k], p.dummy_ay[k]) = along(a);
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
        let (x, y, grid) = (&p.x, &p.y, &self.grid);
        let (fvx, dvx) = p.vx.split_at_mut(nf);
        let (fvy, dvy) = p.vy.split_at_mut(nf);
        fvx.par_iter_mut().zip(fvy.par_iter_mut()).enumerate().with_min_len(1024).for_each(|(i, (vx, vy))| {
            grid.for_each_neighbour(x[i], y[i], reach2, x, y, |j, dx, dy, r2| {
                if j < nf || r2 == 0.0 {
                    return;
                }
                let (wx, wy) = (*vx - dvx[j - nf], *vy - dvy[j - nf]);
                let wn = (wx * dx + wy * dy) / r2;
                if wn < 0.0 {
                    *vx -= wn * dx;
                    *vy -= wn * dy;
                }
            });
        });
    }
}
