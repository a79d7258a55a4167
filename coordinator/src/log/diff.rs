//! `cosim log diff A B`: where two runs part. Both logs are read step by
//! step side by side; each step's exchanged arrays are compared value by
//! value. The first difference is named (step, topic, field, particle, both
//! values, their distance in ULPs and relative to the field's largest
//! magnitude), and the largest relative difference of each step is the
//! divergence curve (CSV, PNG).

use super::read::{LogSteps, Step};
use cosim_proto as pb;
use std::io::Write;
use std::path::Path;

/// The first value that differs.
#[derive(Debug, Clone)]
pub struct FirstDifference {
    pub step: u64,
    pub t: f64,
    pub topic: &'static str,
    pub field: &'static str,
    pub particle: usize,
    pub a: f64,
    pub b: f64,
    pub ulps: u64,
    pub relative: f64,
}

impl std::fmt::Display for FirstDifference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "step {} (t = {} s): {} {}[{}] = {:e} against {:e}: {} ULPs, {:.3e} of the field's largest magnitude",
            self.step, self.t, self.topic, self.field, self.particle, self.a, self.b, self.ulps, self.relative
        )
    }
}

/// One step of the divergence curve.
#[derive(Debug, Clone, Copy)]
pub struct Divergence {
    pub step: u64,
    pub t: f64,
    pub kinematics: f64,
    pub loads: f64,
}

pub struct Diff {
    pub first: Option<FirstDifference>,
    pub curve: Vec<Divergence>,
    pub steps_compared: u64,
    /// Steps one log has past the other's end, (a, b).
    pub extra: (u64, u64),
    /// Steps of one log before the other's first (a resumed run's log).
    pub skipped: u64,
}

/// Distance between two doubles in units in the last place (0 for equal
/// bits, the count of representable doubles between them otherwise; NaNs
/// compare by bits).
pub fn ulps(a: f64, b: f64) -> u64 {
    let ordered = |x: f64| {
        let i = x.to_bits() as i64;
        if i < 0 {
            i64::MIN.wrapping_sub(i)
        } else {
            i
        }
    };
    (ordered(a) as i128 - ordered(b) as i128).unsigned_abs().min(u64::MAX as u128) as u64
}

fn kin_fields(k: &pb::SolidKinematics) -> [(&'static str, &[f64]); 10] {
    [
        ("x", &k.x),
        ("y", &k.y),
        ("vx", &k.vx),
        ("vy", &k.vy),
        ("ax", &k.ax),
        ("ay", &k.ay),
        ("volume", &k.volume),
        ("normal_x", &k.normal_x),
        ("normal_y", &k.normal_y),
        ("segment_length", &k.segment_length),
    ]
}

fn load_fields(l: &pb::FluidLoads) -> [(&'static str, &[f64]); 3] {
    [("pressure", &l.pressure), ("force_x", &l.force_x), ("force_y", &l.force_y)]
}

/// The largest relative difference over the fields, and the first
/// differing value as (field, particle, a, b, relative).
fn compare(a: &[(&'static str, &[f64])], b: &[(&'static str, &[f64])]) -> (f64, Option<(&'static str, usize, f64, f64, f64)>) {
    let (mut worst, mut first) = (0.0f64, None);
    for ((name, x), (_, y)) in a.iter().zip(b) {
        if x.len() != y.len() {
            first = first.or(Some((*name, x.len().min(y.len()), x.len() as f64, y.len() as f64, f64::INFINITY)));
            worst = f64::INFINITY;
            continue;
        }
        let scale = x.iter().chain(y.iter()).fold(0.0f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE);
        for (i, (&u, &v)) in x.iter().zip(y.iter()).enumerate() {
            if u.to_bits() != v.to_bits() {
                let rel = if u.is_finite() && v.is_finite() { (u - v).abs() / scale } else { f64::INFINITY };
                worst = worst.max(rel);
                first = first.or(Some((*name, i, u, v, rel)));
            }
        }
    }
    (worst, first)
}

/// The first value where two encodings of the same exchanged message
/// differ, told as "field[particle] = a against b (N ULPs)"; for `replay`.
pub fn first_value_difference(kinematics: bool, a: &[u8], b: &[u8]) -> Option<String> {
    use prost::Message;
    let (_, first) = if kinematics {
        let (x, y) = (pb::SolidKinematics::decode(a).ok()?, pb::SolidKinematics::decode(b).ok()?);
        compare(&kin_fields(&x), &kin_fields(&y))
    } else {
        let (x, y) = (pb::FluidLoads::decode(a).ok()?, pb::FluidLoads::decode(b).ok()?);
        compare(&load_fields(&x), &load_fields(&y))
    };
    first.map(|(field, i, u, v, _)| format!("{field}[{i}] = {u:e} in the log, {v:e} replayed ({} ULPs)", ulps(u, v)))
}

fn step_diff(a: &Step, b: &Step) -> (Divergence, Option<FirstDifference>) {
    let h = &a.header;
    let (ka, kb) = (a.kinematics().unwrap_or_default(), b.kinematics().unwrap_or_default());
    let (la, lb) = (a.fluid_loads().unwrap_or_default(), b.fluid_loads().unwrap_or_default());
    let (dk, fk) = compare(&kin_fields(&ka), &kin_fields(&kb));
    let (dl, fl) = compare(&load_fields(&la), &load_fields(&lb));
    let mut first = None;
    if a.header.t.to_bits() != b.header.t.to_bits() || a.header.dt.to_bits() != b.header.dt.to_bits() {
        let (field, x, y) = if a.header.t.to_bits() != b.header.t.to_bits() { ("t", a.header.t, b.header.t) } else { ("dt", a.header.dt, b.header.dt) };
        first = Some(FirstDifference { step: h.step, t: h.t, topic: "/coupling/step", field, particle: 0, a: x, b: y, ulps: ulps(x, y), relative: (x - y).abs() / x.abs().max(y.abs()) });
    }
    // Kinematics first: the fluid receives them before it sends its loads.
    for (topic, f) in [("/solid_to_fluid/kinematics", fk), ("/fluid_to_solid/loads", fl)] {
        if first.is_none() {
            first = f.map(|(field, particle, x, y, rel)| FirstDifference { step: h.step, t: h.t, topic, field, particle, a: x, b: y, ulps: ulps(x, y), relative: rel });
        }
    }
    (Divergence { step: h.step, t: h.t, kinematics: dk, loads: dl }, first)
}

/// Compares two logs step by step. A log that starts later (a resumed
/// run's, NAME.from_step_K.mcap) is met at its first step: the other's
/// steps before it are skipped (`skipped`).
pub fn diff(a: &Path, b: &Path) -> Result<Diff, String> {
    let (mut la, mut lb) = (LogSteps::open(a)?, LogSteps::open(b)?);
    let mut d = Diff { first: None, curve: Vec::new(), steps_compared: 0, extra: (0, 0), skipped: 0 };
    let (mut x, mut y) = (la.next_step()?, lb.next_step()?);
    loop {
        match (&x, &y) {
            (Some(p), Some(q)) if d.steps_compared == 0 && p.header.step != q.header.step => {
                if p.header.step < q.header.step {
                    x = la.next_step()?;
                } else {
                    y = lb.next_step()?;
                }
                d.skipped += 1;
                continue;
            }
            _ => {}
        }
        let (cur_x, cur_y) = (x.take(), y.take());
        (x, y) = (la.next_step()?, lb.next_step()?);
        match (cur_x, cur_y) {
            (Some(x), Some(y)) => {
                if x.header.step != y.header.step {
                    return Err(format!("step {} of {} meets step {} of {}: the logs keep different steps (run.log_every)", x.header.step, a.display(), y.header.step, b.display()));
                }
                let (div, first) = step_diff(&x, &y);
                d.first = d.first.or(first);
                d.curve.push(div);
                d.steps_compared += 1;
            }
            (Some(_), None) => d.extra.0 += 1,
            (None, Some(_)) => d.extra.1 += 1,
            (None, None) => break,
        }
    }
    Ok(d)
}

pub fn write_csv(path: &Path, curve: &[Divergence]) -> Result<(), String> {
    let err = |e: std::io::Error| format!("{}: {e}", path.display());
    let mut f = std::io::BufWriter::new(crate::files::create(path)?);
    writeln!(f, "t [s],step,kinematics max relative difference,loads max relative difference").map_err(err)?;
    for c in curve {
        writeln!(f, "{},{},{},{}", c.t, c.step, c.kinematics, c.loads).map_err(err)?;
    }
    f.flush().map_err(err)
}

/// The divergence curve on a log axis (steps without difference are left out).
pub fn plot(path: &Path, title: &str, curve: &[Divergence]) -> Result<(), String> {
    use plotters::prelude::*;
    crate::sinks::plot::ensure_font()?;
    let pts = |f: fn(&Divergence) -> f64| curve.iter().filter(|c| f(c) > 0.0 && f(c).is_finite()).map(|c| (c.t, f(c))).collect::<Vec<_>>();
    let (k, l) = (pts(|c| c.kinematics), pts(|c| c.loads));
    let (tmin, tmax) = (curve.first().map_or(0.0, |c| c.t), curve.last().map_or(1.0, |c| c.t));
    let (lo, hi) = k.iter().chain(&l).fold((1e-16f64, 1e-15f64), |(a, b), p| (a.min(p.1), b.max(p.1)));
    crate::files::check_output(path)?;
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(tmin..tmax.max(tmin + 1e-12), (lo / 2.0..hi * 2.0).log_scale())
        .map_err(|e| e.to_string())?;
    chart.configure_mesh().x_desc("t [s]").y_desc("max |a - b| / max |a| over a field").draw().map_err(|e| e.to_string())?;
    for (pts, colour, label) in [(k, BLUE, "solid -> fluid kinematics"), (l, RED, "fluid -> solid loads")] {
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 2, colour.filled()))).map_err(|e| e.to_string())?.label(label).legend(move |(x, y)| Circle::new((x + 10, y), 3, colour.filled()));
    }
    chart.configure_series_labels().position(SeriesLabelPosition::UpperLeft).background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use prost::Message;

    #[test]
    fn ulps_count_the_doubles_between() {
        assert_eq!(ulps(1.0, 1.0), 0);
        assert_eq!(ulps(1.0, f64::from_bits(1.0f64.to_bits() + 3)), 3);
        assert_eq!(ulps(-0.0, 0.0), 0);
        assert_eq!(ulps(f64::MIN_POSITIVE, -f64::MIN_POSITIVE), 2 * f64::MIN_POSITIVE.to_bits());
    }

    #[test]
    fn the_first_differing_value_is_named() {
        let a = pb::FluidLoads { pressure: vec![1.0, 2.0, 3.0], force_x: vec![0.0; 3], force_y: vec![0.0; 3], ..Default::default() };
        let mut b = a.clone();
        b.pressure[2] = f64::from_bits(3.0f64.to_bits() + 1);
        b.force_y[0] = 1.0;
        let told = first_value_difference(false, &a.encode_to_vec(), &b.encode_to_vec()).unwrap();
        assert!(told.starts_with("pressure[2] = 3e0 in the log") && told.ends_with("(1 ULPs)"), "{told}");
        assert_eq!(first_value_difference(false, &a.encode_to_vec(), &a.encode_to_vec()), None);
    }
}
