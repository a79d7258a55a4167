//! A probe against its references: peak and RMS difference against each
//! curve, and the band of two or more curves (probe key `band`).

/// Linear interpolation of a sampled series at t (clamped at the ends).
pub fn interp(ts: &[f64], vs: &[f64], t: f64) -> f64 {
    if ts.is_empty() {
        return f64::NAN;
    }
    if t <= ts[0] {
        return vs[0];
    }
    for k in 1..ts.len() {
        if ts[k] >= t {
            let w = (t - ts[k - 1]) / (ts[k] - ts[k - 1]).max(1e-300);
            return vs[k - 1] + w * (vs[k] - vs[k - 1]);
        }
    }
    *vs.last().unwrap()
}

/// How a probe compares with a reference curve.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Comparison {
    pub probe: String,
    pub reference: String,
    /// The reference's largest |value| over its time span, and ours at the
    /// same extremum: the largest value of the same sign within the lobe
    /// around the reference's (the times, between sign changes of the
    /// reference, at which it keeps that sign), so that a crest is compared
    /// with the same crest, not with one a cycle away.
    pub peak: f64,
    pub peak_ref: f64,
    pub t_peak: f64,
    pub t_peak_ref: f64,
    /// The lobe searched for ours.
    pub window: (f64, f64),
    /// RMS of (ours - reference) at the reference's times within our run.
    pub rms: f64,
}

pub fn compare(probe: &str, label: &str, ts: &[f64], vs: &[f64], reference: &[(f64, f64)]) -> Option<Comparison> {
    let t_end = *ts.last()?;
    let refs: Vec<(f64, f64)> = reference.iter().copied().filter(|(t, _)| *t >= ts[0] && *t <= t_end).collect();
    if refs.is_empty() {
        return None;
    }
    let mut kp = 0;
    for (k, &(_, v)) in refs.iter().enumerate() {
        if v.abs() > refs[kp].1.abs() {
            kp = k;
        }
    }
    let (t_peak_ref, peak_ref) = refs[kp];
    let sign = if peak_ref < 0.0 { -1.0 } else { 1.0 };
    // The lobe: out to the first reference sample on either side that has
    // left the peak's sign (or the reference's ends).
    let a = refs[..kp].iter().rposition(|&(_, v)| v * sign <= 0.0).unwrap_or(0);
    let b = refs[kp..].iter().position(|&(_, v)| v * sign <= 0.0).map_or(refs.len() - 1, |k| kp + k);
    let window = (refs[a].0, refs[b].0);
    let (mut peak, mut t_peak) = (f64::NAN, f64::NAN);
    for (t, v) in ts.iter().zip(vs) {
        if *t >= window.0 && *t <= window.1 && (peak.is_nan() || v * sign > peak * sign) {
            peak = *v;
            t_peak = *t;
        }
    }
    if peak.is_nan() {
        // No sample of ours in the lobe (a coarse probe interval): ours at the reference's peak.
        (peak, t_peak) = (interp(ts, vs, t_peak_ref), t_peak_ref);
    }
    let rms = (refs.iter().map(|&(t, v)| (interp(ts, vs, t) - v).powi(2)).sum::<f64>() / refs.len() as f64).sqrt();
    Some(Comparison { probe: probe.into(), reference: label.into(), peak, peak_ref, t_peak, t_peak_ref, window, rms })
}

/// Where a probe lies against the band of two or more reference curves
/// (probe key `band`): at each time of the first reference up to the peak of
/// the references' mean, is ours within [min - tolerance, max + tolerance] of
/// the references there? Issue 5's goal for the obstacle (paper 5.5).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct BandCheck {
    pub probe: String,
    pub references: usize,
    pub tolerance: f64,
    /// The peak of the references' mean: its time and value.
    pub t_peak_ref: f64,
    pub peak_ref: f64,
    /// Reference times from our start up to that peak, and how many of them
    /// ours lies in the band at; those after our last time (a run that
    /// stopped early) count against it, as `unreached`.
    pub of: usize,
    pub inside: usize,
    pub unreached: usize,
    /// Each miss: the reference time, and the shift of our curve in time that
    /// brings it into the band there (positive: ours gets there later), or
    /// None beyond 20 ms.
    pub misses: Vec<(f64, Option<f64>)>,
    /// The band at those times: (t, min - tolerance, max + tolerance), for the plot.
    pub envelope: Vec<(f64, f64, f64)>,
}

pub fn band(probe: &str, ts: &[f64], vs: &[f64], refs: &[&[(f64, f64)]], tolerance: f64) -> Option<BandCheck> {
    let (t0, t_end) = (*ts.first()?, *ts.last()?);
    let curves: Vec<(Vec<f64>, Vec<f64>)> = refs.iter().map(|r| r.iter().copied().unzip()).collect();
    // The references at the first one's times, within every curve's span.
    let lo = curves.iter().map(|c| c.0.first().copied().unwrap_or(f64::MAX)).fold(f64::MIN, f64::max);
    let hi = curves.iter().map(|c| c.0.last().copied().unwrap_or(f64::MIN)).fold(f64::MAX, f64::min);
    let at: Vec<(f64, Vec<f64>)> = curves.first()?.0.iter().filter(|&&t| t >= lo && t <= hi).map(|&t| (t, curves.iter().map(|(rt, rv)| interp(rt, rv, t)).collect())).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let mut kp = 0;
    for (k, (_, v)) in at.iter().enumerate() {
        if mean(v) > mean(&at[kp].1) {
            kp = k;
        }
    }
    let (t_peak_ref, peak_ref) = (at.get(kp)?.0, mean(&at[kp].1));
    let (mut inside, mut of, mut unreached, mut misses, mut envelope) = (0, 0, 0, Vec::new(), Vec::new());
    for (t, v) in at.iter().filter(|(t, _)| *t <= t_peak_ref && *t >= t0) {
        of += 1;
        if *t > t_end + 1e-12 {
            unreached += 1;
            continue;
        }
        let lo = v.iter().cloned().fold(f64::MAX, f64::min) - tolerance;
        let hi = v.iter().cloned().fold(f64::MIN, f64::max) + tolerance;
        envelope.push((*t, lo, hi));
        let within = |s: f64| (lo..=hi).contains(&interp(ts, vs, s));
        if within(*t) {
            inside += 1;
        } else {
            // The smallest shift, in steps of 0.1 ms, that brings ours into the band.
            let lag = (1..=200).flat_map(|k| [k as f64 * 1e-4, -(k as f64) * 1e-4]).find(|d| within(t + d));
            misses.push((*t, lag));
        }
    }
    Some(BandCheck { probe: probe.into(), references: refs.len(), tolerance, t_peak_ref, peak_ref, of, inside, unreached, misses, envelope })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wave whose largest crest is the second (t = 3.5) in the reference
    /// but the first (t = 1.5) in ours: the comparison pairs the reference's
    /// crest with ours in the same lobe (between the zero crossings at 3 and
    /// 4), not with our larger crest a cycle earlier.
    #[test]
    fn peak_is_compared_with_the_same_crest() {
        // -sin(pi t): crests at t = 1.5 (height a1) and 3.5 (a2), troughs of 0.5.
        let wave = |t: f64, a1: f64, a2: f64| {
            let s = -(std::f64::consts::PI * t).sin();
            if s > 0.0 {
                s * if t < 2.5 { a1 } else { a2 }
            } else {
                0.5 * s
            }
        };
        let ts: Vec<f64> = (0..=400).map(|k| k as f64 * 0.01).collect();
        let reference: Vec<(f64, f64)> = ts.iter().step_by(5).map(|&t| (t, wave(t, 1.0, 1.2))).collect();
        let ours: Vec<f64> = ts.iter().map(|&t| wave(t, 1.5, 1.1)).collect();
        let c = compare("eta", "r", &ts, &ours, &reference).unwrap();
        assert!((c.t_peak_ref - 3.5).abs() < 1e-9 && (c.peak_ref - 1.2).abs() < 1e-9, "{c:?}");
        assert!((c.t_peak - 3.5).abs() < 1e-9 && (c.peak - 1.1).abs() < 1e-9, "{c:?}");
        // The lobe ends at the samples next to the crossings (a sample exactly at one may round to either sign).
        assert!((c.window.0 - 3.0).abs() <= 0.051 && (c.window.1 - 4.0).abs() <= 0.051, "{c:?}");
    }

    /// Two references, 0 and 2 u / ms, to a peak of their mean 3 at t = 3 ms
    /// (then falling), tolerance 0.5: a curve at their mean is in the band at
    /// all four times to the peak; one that rises 1 ms late misses at t = 0,
    /// where it is in the band only 0.75 ms later.
    #[test]
    fn band_counts_the_reference_times_to_the_peak_of_their_mean() {
        let ms = 1e-3;
        let a: Vec<(f64, f64)> = (0..6).map(|k| (k as f64 * ms, if k <= 3 { 0.0 } else { -1.0 })).collect();
        let b: Vec<(f64, f64)> = (0..6).map(|k| (k as f64 * ms, if k <= 3 { 2.0 * k as f64 } else { 0.0 })).collect();
        let ts: Vec<f64> = (0..=500).map(|k| k as f64 * 0.01 * ms).collect();
        let on: Vec<f64> = ts.iter().map(|&t| (t / ms).min(3.0)).collect();
        let c = band("u", &ts, &on, &[&a, &b], 0.5).unwrap();
        assert_eq!((c.inside, c.of, c.t_peak_ref, c.peak_ref), (4, 4, 3.0 * ms, 3.0));
        assert!(c.misses.is_empty());
        let late: Vec<f64> = ts.iter().map(|&t| (2.0 * (t / ms - 1.0)).clamp(-1.0, 6.0)).collect();
        let c = band("u", &ts, &late, &[&a, &b], 0.5).unwrap();
        assert_eq!((c.inside, c.of), (3, 4));
        assert_eq!(c.misses.len(), 1);
        let (t, lag) = c.misses[0];
        assert_eq!(t, 0.0);
        assert!((lag.unwrap() - 0.75 * ms).abs() <= 0.1 * ms, "{lag:?}"); // found in steps of 0.1 ms
                                                                          // A run that stopped at 1.5 ms (a blow-up) is in the band where it
                                                                          // ran, and the times after are counted against it.
        let n = ts.iter().position(|&t| t > 1.5 * ms).unwrap();
        let c = band("u", &ts[..n], &on[..n], &[&a, &b], 0.5).unwrap();
        assert_eq!((c.inside, c.of, c.unreached), (2, 4, 2));
    }
}
