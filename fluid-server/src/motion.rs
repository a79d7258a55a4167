//! Prescribed wall motion: the sloshing tank's cosine (section 5.1) and a
//! displacement read from a time series (a gate lifted out of the water).

use cosim_proto::WallMotion;

/// Displacement S(t), velocity and acceleration of a prescribed motion
/// along its axis (the contract's `WallMotion`).
pub fn wall_motion(m: &WallMotion, t: f64) -> (f64, f64, f64) {
    if m.times.is_empty() {
        cosine(m.amplitude, m.period, t)
    } else {
        series(&m.times, &m.displacements, t)
    }
}

/// S(t) - S(0) = A cos(2 pi t / T) - A, with its exact velocity and
/// acceleration.
fn cosine(amplitude: f64, period: f64, t: f64) -> (f64, f64, f64) {
    let w = 2.0 * std::f64::consts::PI / period;
    let (s, c) = (w * t).sin_cos();
    (amplitude * (c - 1.0), -amplitude * w * s, -amplitude * w * w * c)
}

/// The cubic Hermite interpolation of samples (t_k, s_k) with the slopes of
/// three-point differences: the displacement through
/// every sample, the velocity continuous, the acceleration finite (Eq. 8
/// takes it). Before the first sample and after the last the wall rests.
fn series(t: &[f64], s: &[f64], at: f64) -> (f64, f64, f64) {
    let n = t.len();
    if n == 1 || at <= t[0] {
        return (s[0], 0.0, 0.0);
    }
    if at >= t[n - 1] {
        return (s[n - 1], 0.0, 0.0);
    }
    let k = t.partition_point(|&tk| tk <= at) - 1;
    // The slope at sample k: the derivative there of the parabola through
    // three neighbouring samples (k's and its neighbours; at an end the
    // three nearest), the centred difference on a uniform grid.
    let slope = |k: usize| {
        if n == 2 {
            return (s[1] - s[0]) / (t[1] - t[0]);
        }
        let a = k.saturating_sub(1).min(n - 3);
        let (t0, t1, t2, x) = (t[a], t[a + 1], t[a + 2], t[k]);
        s[a] * (2.0 * x - t1 - t2) / ((t0 - t1) * (t0 - t2)) + s[a + 1] * (2.0 * x - t0 - t2) / ((t1 - t0) * (t1 - t2)) + s[a + 2] * (2.0 * x - t0 - t1) / ((t2 - t0) * (t2 - t1))
    };
    let h = t[k + 1] - t[k];
    let u = (at - t[k]) / h;
    let (p0, p1, m0, m1) = (s[k], s[k + 1], slope(k) * h, slope(k + 1) * h);
    // Hermite basis and its derivatives in u.
    let (u2, u3) = (u * u, u * u * u);
    let pos = (2.0 * u3 - 3.0 * u2 + 1.0) * p0 + (u3 - 2.0 * u2 + u) * m0 + (-2.0 * u3 + 3.0 * u2) * p1 + (u3 - u2) * m1;
    let vel = (6.0 * u2 - 6.0 * u) * p0 + (3.0 * u2 - 4.0 * u + 1.0) * m0 + (-6.0 * u2 + 6.0 * u) * p1 + (3.0 * u2 - 2.0 * u) * m1;
    let acc = (12.0 * u - 6.0) * p0 + (6.0 * u - 4.0) * m0 + (-12.0 * u + 6.0) * p1 + (6.0 * u - 2.0) * m1;
    (pos, vel / h, acc / (h * h))
}

/// The smallest and largest displacement the motion reaches (a moving wall
/// must stay inside the domain over all of them).
pub fn reach(m: &WallMotion) -> (f64, f64) {
    if m.times.is_empty() {
        let a = m.amplitude.abs();
        // A cos - A spans [-2A, 0] for A > 0 and [0, 2|A|] for A < 0.
        if m.amplitude >= 0.0 {
            (-2.0 * a, 0.0)
        } else {
            (0.0, 2.0 * a)
        }
    } else {
        // A Hermite segment can overshoot its samples; its extremes are
        // sampled finely enough for a domain check.
        let (t0, t1) = (m.times[0], *m.times.last().unwrap());
        let n = 64 * m.times.len();
        (0..=n).map(|i| series(&m.times, &m.displacements, t0 + (t1 - t0) * i as f64 / n as f64).0).fold((0.0f64, 0.0f64), |(lo, hi), s| (lo.min(s), hi.max(s)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series_of(f: impl Fn(f64) -> f64, n: usize, tmax: f64) -> WallMotion {
        let times: Vec<f64> = (0..=n).map(|k| tmax * k as f64 / n as f64).collect();
        WallMotion { axis: 1, displacements: times.iter().map(|&t| f(t)).collect(), times, ..Default::default() }
    }

    /// Through every sample, and second-order accurate between them: a cubic
    /// lift sampled at 1.5 ms is interpolated within 1e-6 m in position and
    /// 1e-3 m/s in velocity, the acceleration within 2 % of its scale.
    #[test]
    fn a_sampled_cubic_is_interpolated_to_second_order() {
        let s = |t: f64| 0.1463 * t + 72.305 * t * t - 285.115 * t * t * t;
        let v = |t: f64| 0.1463 + 2.0 * 72.305 * t - 3.0 * 285.115 * t * t;
        let a = |t: f64| 2.0 * 72.305 - 6.0 * 285.115 * t;
        let m = series_of(s, 80, 0.12);
        assert!(m.invalid().is_none());
        for i in 0..=1000 {
            let t = 0.12 * i as f64 / 1000.0;
            let (x, u, acc) = wall_motion(&m, t);
            assert!((x - s(t)).abs() < 1e-6, "t {t}: {x} against {}", s(t));
            if t > 0.003 && t < 0.117 {
                assert!((u - v(t)).abs() < 1e-3, "t {t}: v {u} against {}", v(t));
                assert!((acc - a(t)).abs() < 0.02 * 145.0, "t {t}: a {acc} against {}", a(t));
            }
        }
        assert_eq!(wall_motion(&m, 0.2), (s(0.12), 0.0, 0.0));
        assert_eq!(wall_motion(&m, -1.0).0, 0.0);
    }

    #[test]
    fn bad_series_are_named() {
        let mut m = series_of(|t| t, 4, 1.0);
        m.times[2] = m.times[1];
        assert!(m.invalid().unwrap().contains("times[2]"));
        let mut m = series_of(|t| t + 1.0, 4, 1.0);
        assert!(m.invalid().unwrap().contains("starts at t = 0"));
        m.displacements.pop();
        assert!(m.invalid().unwrap().contains("5 times but 4"));
    }
}
