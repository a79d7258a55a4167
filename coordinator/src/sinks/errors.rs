//! A run's error measures: each probe against its references (RMS and peak,
//! the band) and against its analytical targets (`expect`,
//! `expect_period`, `expect_amplitude`).

use super::summary::{ProbeError, RunSummary};
use crate::case::LoadedCase;

fn err(measure: String, value: f64) -> ProbeError {
    ProbeError { measure, value }
}

/// Error measures of a run: per probe with references, the RMS difference over
/// the reference peak; then the probes' own targets ([`target_errors`]).
pub fn errors(lc: &LoadedCase, s: &RunSummary) -> Vec<ProbeError> {
    let mut out = Vec::new();
    for c in &s.comparisons {
        out.push(err(format!("{} rms/peak vs {}", c.probe, c.reference), c.rms / c.peak_ref.abs().max(1e-300)));
        out.push(err(format!("{} peak err vs {}", c.probe, c.reference), (c.peak - c.peak_ref).abs() / c.peak_ref.abs().max(1e-300)));
    }
    for b in &s.bands {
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
        let Some(series) = s.probe_series.get(k) else { continue };
        let ts: Vec<f64> = s.probe_times.iter().map(|t| t * p.time_scale).collect();
        if let Some(e) = p.expect_period {
            let mut ups = Vec::new();
            for m in 1..series.len() {
                if series[m - 1] < 0.0 && series[m] >= 0.0 {
                    ups.push(ts[m - 1] + (ts[m] - ts[m - 1]) * (-series[m - 1]) / (series[m] - series[m - 1]));
                }
            }
            let mut downs = Vec::new();
            for m in 1..series.len() {
                if series[m - 1] > 0.0 && series[m] <= 0.0 {
                    downs.push(ts[m - 1] + (ts[m] - ts[m - 1]) * series[m - 1] / (series[m - 1] - series[m]));
                }
            }
            let cross = if ups.len() >= 2 { ups } else { downs };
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
