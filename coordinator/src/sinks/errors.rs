//! A run's error measures: each probe against its references (RMS and peak,
//! the band) and against its analytical targets (`expect`,
//! `expect_period`, `expect_amplitude`).

use super::summary::{ProbeError, RunSummary};
use crate::case::LoadedCase;

/// The times a sampled series crosses zero between samples a, b where
/// `crosses(a, b)`, by linear interpolation.
fn zero_crossings(ts: &[f64], vs: &[f64], crosses: impl Fn(f64, f64) -> bool) -> Vec<f64> {
    (1..vs.len()).filter(|&m| crosses(vs[m - 1], vs[m])).map(|m| ts[m - 1] + (ts[m] - ts[m - 1]) * vs[m - 1] / (vs[m - 1] - vs[m])).collect()
}

fn err(measure: String, value: f64) -> ProbeError {
    ProbeError { measure, value }
}

/// Error measures of a run: per probe with references, the RMS difference over
/// the reference peak; then the probes' own targets ([`target_errors`]).
pub fn errors(lc: &LoadedCase, s: &RunSummary) -> Vec<ProbeError> {
    let mut out = Vec::new();
    for c in &s.probes.comparisons {
        out.push(err(format!("{} rms/peak vs {}", c.probe, c.reference), c.rms / c.peak_ref.abs().max(1e-300)));
        out.push(err(format!("{} peak err vs {}", c.probe, c.reference), (c.peak - c.peak_ref).abs() / c.peak_ref.abs().max(1e-300)));
    }
    for b in &s.probes.bands {
        out.push(err(format!("{} out of band", b.probe), (b.of - b.inside) as f64 / b.of.max(1) as f64));
    }
    out.extend(target_errors(lc, s));
    out
}

/// Per probe with `expect_period`, `expect_amplitude` or `expect`: the
/// relative error of the period (from upward zero crossings), of the largest
/// |value|, and of the mean over the last quarter of the run.
fn target_errors(lc: &LoadedCase, s: &RunSummary) -> Vec<ProbeError> {
    let mut out = Vec::new();
    for (k, p) in lc.case.probes.iter().enumerate() {
        let Some(series) = s.probes.series.get(k) else { continue };
        let ts: Vec<f64> = s.probes.times.iter().map(|t| t * p.time_scale).collect();
        if let Some(e) = p.expect_period {
            let ups = zero_crossings(&ts, series, |a, b| a < 0.0 && b >= 0.0);
            let cross = if ups.len() >= 2 { ups } else { zero_crossings(&ts, series, |a, b| a > 0.0 && b <= 0.0) };
            if cross.len() >= 2 {
                let period = (cross[cross.len() - 1] - cross[0]) / (cross.len() - 1) as f64;
                out.push(err(format!("{} period err vs {e}", p.name), (period - e).abs() / e));
            }
        }
        if let Some(e) = p.expect_amplitude {
            let a = series.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            out.push(err(format!("{} amplitude err vs {e}", p.name), (a - e).abs() / e.abs()));
        }
        if let Some(e) = p.expect {
            let n = series.len();
            let late = &series[n - n.div_ceil(4)..];
            let mean = late.iter().sum::<f64>() / late.len().max(1) as f64;
            out.push(err(format!("{} vs expected {e}", p.name), (mean - e).abs() / e.abs().max(1e-300)));
        }
    }
    out
}
