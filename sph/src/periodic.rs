//! Periodic boundaries: along a periodic axis the domain [lo, hi) repeats
//! with period L = hi - lo, a particle that leaves it at one face comes back
//! at the other, and a pair is taken at its nearest image. The cell grid
//! finds pairs across the faces (`CellGrid::with_periods`); a pass that
//! recomputes a cached pair's separation from the positions takes it from
//! `Periods::separation`, which gives the grid's bits.

/// The period of each axis (0: the axis is not periodic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Periods<const D: usize> {
    pub lo: [f64; D],
    pub period: [f64; D],
    /// Some axis is periodic (the common case, none, costs one predicted branch).
    pub any: bool,
}

impl<const D: usize> Default for Periods<D> {
    fn default() -> Self {
        Periods { lo: [0.0; D], period: [0.0; D], any: false }
    }
}

impl<const D: usize> Periods<D> {
    /// The axes flagged in `periodic` repeat over [lo, hi).
    pub fn new(lo: [f64; D], hi: [f64; D], periodic: [bool; D]) -> Self {
        let period = std::array::from_fn(|k| if periodic[k] { hi[k] - lo[k] } else { 0.0 });
        Periods { lo, period, any: periodic.iter().any(|&p| p) }
    }

    pub fn is_periodic(&self, axis: usize) -> bool {
        self.period[axis] > 0.0
    }

    /// a - b at b's nearest image: along a periodic axis a difference of
    /// more than half a period is taken as (a -+ L) - b, the expression the
    /// cell grid evaluates for a pair across the face (the point shifted,
    /// then the difference), so a cached pair's separation is the grid's to
    /// the bit. Without periodic axes, a - b.
    #[inline(always)]
    pub fn separation(&self, a: &[f64; D], b: &[f64; D]) -> [f64; D] {
        let mut d: [f64; D] = std::array::from_fn(|k| a[k] - b[k]);
        if self.any {
            for k in 0..D {
                let l = self.period[k];
                if l > 0.0 {
                    if d[k] > 0.5 * l {
                        d[k] = (a[k] - l) - b[k];
                    } else if d[k] < -0.5 * l {
                        d[k] = (a[k] + l) - b[k];
                    }
                }
            }
        }
        d
    }

    /// Coordinate x of `axis` brought back into [lo, lo + L) after a move of
    /// less than a period (a non-periodic axis: x as it is).
    #[inline(always)]
    pub fn wrap(&self, axis: usize, x: f64) -> f64 {
        let l = self.period[axis];
        if l > 0.0 {
            if x >= self.lo[axis] + l {
                return x - l;
            } else if x < self.lo[axis] {
                return x + l;
            }
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_image_and_wrap() {
        let p = Periods::new([0.0, 0.0], [1.0, 2.0], [true, false]);
        assert_eq!(p.separation(&[0.95, 1.0], &[0.05, 0.2]), [(0.95 - 1.0) - 0.05, 0.8]);
        assert_eq!(p.separation(&[0.05, 0.0], &[0.95, 1.9]), [(0.05 + 1.0) - 0.95, -1.9]);
        assert_eq!(p.separation(&[0.3, 0.0], &[0.6, 0.0]), [0.3 - 0.6, 0.0]);
        assert_eq!((p.wrap(0, 1.01), p.wrap(0, -0.01), p.wrap(0, 0.5), p.wrap(1, 2.5)), (1.01 - 1.0, -0.01 + 1.0, 0.5, 2.5));
        let none = Periods::<2>::default();
        assert_eq!(none.separation(&[-0.0, 3.0], &[0.0, 1.0]), [-0.0 - 0.0, 2.0]);
    }
}
