//! Tait equation of state (Eq. 3) and its inverse (Eq. 9).

/// Eq. 3: p = p0 [(rho / rho0)^gamma - 1].
#[inline]
pub fn tait_pressure(rho: f64, rho0: f64, p0: f64, gamma: f64) -> f64 {
    p0 * ((rho / rho0).powf(gamma) - 1.0)
}

/// Eq. 9: rho = rho0 (p / p0 + 1)^(1 / gamma).
#[inline]
pub fn tait_density(p: f64, rho0: f64, p0: f64, gamma: f64) -> f64 {
    rho0 * (p / p0 + 1.0).max(1e-12).powf(1.0 / gamma)
}

/// The equation of state with its constants.
#[derive(Clone, Copy, Debug)]
pub struct Tait {
    pub rho0: f64,
    pub p0: f64,
    pub gamma: f64,
}

impl Tait {
    #[inline]
    pub fn pressure(&self, rho: f64) -> f64 {
        if self.gamma == 7.0 {
            // (rho/rho0)^7 by multiplication: powf is the costliest call of a step.
            let r = rho / self.rho0;
            let r2 = r * r;
            let r3 = r2 * r;
            self.p0 * (r3 * r3 * r - 1.0)
        } else {
            tait_pressure(rho, self.rho0, self.p0, self.gamma)
        }
    }
    #[inline]
    pub fn density(&self, p: f64) -> f64 {
        tait_density(p, self.rho0, self.p0, self.gamma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn inverse_round_trips() {
        let e = Tait { rho0: 1000.0, p0: 1000.0 * 24.0f64.powi(2) / 7.0, gamma: 7.0 };
        for rho in [990.0, 1000.0, 1010.0, 1050.0] {
            let p = e.pressure(rho);
            assert!((p - tait_pressure(rho, 1000.0, e.p0, 7.0)).abs() < 1e-9 * e.p0);
            assert!((e.density(p) - rho).abs() < 1e-9);
        }
    }
}
