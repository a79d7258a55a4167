//! `cosim log steps`: one row per logged step of what the solvers reported
//! and what passed between them, and the first step where a condition holds.

use super::read::{LogSteps, Step};
use cosim_proto as pb;

/// The columns of a step's row, in order.
pub const COLUMNS: [&str; 18] = [
    "step",
    "t",
    "dt",
    "fluid_substeps",
    "solid_substeps",
    "fluid_kinetic_energy",
    "solid_kinetic_energy",
    "fluid_momentum_x",
    "fluid_momentum_y",
    "fluid_v_max",
    "solid_v_max",
    "p_max",
    "load_max",
    "penetrations",
    "escaped",
    "nan",
    "take",
    "blow_up",
];

/// One step's row: the solvers' statistics and the extremes of what they exchanged.
#[derive(Debug, Clone)]
pub struct Row {
    /// `take`: the implicit scheme's sub-iteration of the step (0 otherwise).
    pub values: [f64; 17],
    /// The blow-up reported in this step, as "solver: reason (particle k)".
    pub blow_up: Option<String>,
}

impl Row {
    pub fn of(s: &Step) -> Row {
        let (f, so) = (s.fluid_stats.clone().unwrap_or_default(), s.solid_stats.clone().unwrap_or_default());
        let kin = s.kinematics().unwrap_or_default();
        let loads = s.fluid_loads().unwrap_or_default();
        // Largest of |a| over values, NaN if any is (f64::max would drop it).
        let max_abs = |it: &mut dyn Iterator<Item = f64>| it.fold(0.0f64, |m, v| if v.is_nan() || m.is_nan() { f64::NAN } else { m.max(v.abs()) });
        let solid_speed = max_abs(&mut kin.vx.iter().zip(&kin.vy).map(|(a, b)| a.hypot(*b)));
        let p_max = max_abs(&mut loads.pressure.iter().copied());
        let load_max = max_abs(&mut loads.force_x.iter().zip(&loads.force_y).map(|(a, b)| a.hypot(*b)));
        let nan = kin_nans(&kin) + loads.pressure.iter().chain(&loads.force_x).chain(&loads.force_y).filter(|v| !v.is_finite()).count();
        let both = |a: Option<&pb::StepStats>, b: Option<&pb::StepStats>, f: fn(&pb::StepStats) -> u64| (a.map_or(0, f) + b.map_or(0, f)) as f64;
        let (fs, ss) = (s.fluid_stats.as_ref(), s.solid_stats.as_ref());
        let blow_up =
            [("fluid", fs), ("solid", ss)].iter().find_map(|(who, st)| st.and_then(|st| st.blow_up.as_ref()).map(|b| format!("{who}: {} (particle {}, its step {})", b.reason, b.particle, b.step)));
        Row {
            values: [
                s.header.step as f64,
                s.header.t,
                s.header.dt,
                f.substeps as f64,
                so.substeps as f64,
                f.kinetic_energy,
                so.kinetic_energy,
                f.momentum_x,
                f.momentum_y,
                f.v_max,
                if kin.vx.is_empty() { so.v_max } else { solid_speed },
                p_max,
                load_max,
                both(fs, ss, |s| s.penetrations),
                both(fs, ss, |s| s.escaped),
                nan as f64,
                s.header.iteration as f64,
            ],
            blow_up,
        }
    }

    pub fn get(&self, column: &str) -> Option<f64> {
        COLUMNS.iter().position(|c| *c == column).and_then(|i| self.values.get(i).copied())
    }

    pub fn csv(&self) -> String {
        let mut s: Vec<String> = self.values.iter().map(|v| v.to_string()).collect();
        s.push(self.blow_up.clone().unwrap_or_default().replace(',', ";"));
        s.join(",")
    }

    pub fn text(&self) -> String {
        let v = &self.values;
        let mut s = format!("{:>7} {:>10.6} {:>9.3e} {:>3} {:>3}", v[0], v[1], v[2], v[3], v[4]);
        for x in &v[5..13] {
            s += &format!(" {x:>10.3e}");
        }
        s += &format!(" {:>4} {:>4} {:>4} {:>4}", v[13], v[14], v[15], v[16]);
        if let Some(b) = &self.blow_up {
            s += &format!("  {b}");
        }
        s
    }
}

fn kin_nans(k: &pb::SolidKinematics) -> usize {
    [&k.x, &k.y, &k.vx, &k.vy, &k.ax, &k.ay, &k.volume, &k.normal_x, &k.normal_y, &k.segment_length].iter().map(|a| a.iter().filter(|v| !v.is_finite()).count()).sum()
}

pub fn text_header() -> String {
    let mut s = format!("{:>7} {:>10} {:>9} {:>3} {:>3}", "step", "t [s]", "dt [s]", "fs", "ss");
    for c in ["KE_f [J]", "KE_s [J]", "Px_f", "Py_f", "vmax_f", "vmax_s", "p_max [Pa]", "F_max [N]"] {
        s += &format!(" {c:>10}");
    }
    s + &format!(" {:>4} {:>4} {:>4} {:>4}", "pen", "esc", "nan", "take")
}

/// A condition on a row: `nan`, `penetration`, `escape`, `blow-up`, or
/// `COLUMN>VALUE` / `COLUMN<VALUE`, VALUE a number or a multiple of the
/// fluid's sound speed (`0.1c_f`).
#[derive(Debug, Clone)]
pub enum Condition {
    Nan,
    Penetration,
    Escape,
    BlowUp,
    Above(usize, f64),
    Below(usize, f64),
}

impl Condition {
    pub fn parse(s: &str, sound_speed: Option<f64>) -> Result<Condition, String> {
        let named = |c: &str| COLUMNS.iter().position(|x| *x == c.trim()).filter(|&i| i < 16).ok_or_else(|| format!("--first {s}: no column {c:?} (the columns: {})", COLUMNS[..16].join(", ")));
        let value = |v: &str| -> Result<f64, String> {
            let v = v.trim();
            if let Some(k) = v.strip_suffix("c_f") {
                let c = sound_speed.ok_or_else(|| format!("--first {s}: the log has no fluid sound speed"))?;
                let k = k.trim_end_matches('*');
                return Ok(if k.is_empty() { 1.0 } else { k.parse::<f64>().map_err(|_| format!("--first {s}: {k:?} is not a number"))? } * c);
            }
            v.parse().map_err(|_| format!("--first {s}: {v:?} is not a number"))
        };
        Ok(match s.trim() {
            "nan" => Condition::Nan,
            "penetration" => Condition::Penetration,
            "escape" => Condition::Escape,
            "blow-up" | "blowup" => Condition::BlowUp,
            e => match e.split_once('>').map(|(a, b)| (a, b, true)).or_else(|| e.split_once('<').map(|(a, b)| (a, b, false))) {
                Some((c, v, true)) => Condition::Above(named(c)?, value(v)?),
                Some((c, v, false)) => Condition::Below(named(c)?, value(v)?),
                None => return Err(format!("--first {s}: expected nan, penetration, escape, blow-up or COLUMN>VALUE")),
            },
        })
    }

    pub fn holds(&self, r: &Row) -> bool {
        let v = &r.values;
        match *self {
            Condition::Nan => v[15] > 0.0 || v[5..13].iter().any(|x| x.is_nan()),
            Condition::Penetration => v[13] > 0.0,
            Condition::Escape => v[14] > 0.0,
            Condition::BlowUp => r.blow_up.is_some(),
            Condition::Above(i, x) => v[i] > x || v[i].is_nan(),
            Condition::Below(i, x) => v[i] < x,
        }
    }
}

/// The fluid's sound speed as the log's configuration records it.
pub fn sound_speed(steps: &LogSteps) -> Option<f64> {
    steps.config().fluid_configured.as_ref().map(|r| r.sound_speed)
}

/// Options of `cosim log steps`.
pub struct Select {
    pub from: f64,
    pub to: f64,
    pub first: Option<Condition>,
}

/// Reads the log and hands each selected row to `out`; with a condition,
/// only the first row where it holds. Returns the rows handed and the steps read.
pub fn rows(steps: &mut LogSteps, sel: &Select, mut out: impl FnMut(&Row) -> Result<(), String>) -> Result<(u64, u64), String> {
    let (mut shown, mut read) = (0, 0);
    while let Some(s) = steps.next_step()? {
        read += 1;
        if s.header.t + s.header.dt < sel.from || s.header.t > sel.to {
            continue;
        }
        let r = Row::of(&s);
        if let Some(c) = &sel.first {
            if c.holds(&r) {
                out(&r)?;
                return Ok((1, read));
            }
            continue;
        }
        out(&r)?;
        shown += 1;
    }
    Ok((shown, read))
}
