//! Case files: the TOML schema, `--set` overrides, validation with file, key
//! and reason, and the translation to the solvers' Configure messages.

use cosim_proto as pb;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
#[error("{file}: {key}: {reason}")]
pub struct CaseError {
    pub file: String,
    pub key: String,
    pub reason: String,
}

type R4 = [f64; 4];

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: Option<String>,
    #[allow(dead_code)]
    pub description: Option<String>,
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 2],
    /// Domain [x0, y0, x1, y1]: a particle leaving it is a blow-up.
    pub domain: R4,
    pub run: Run,
    pub fluid: Option<Fluid>,
    pub solid: Option<Solid>,
    #[serde(default)]
    pub coupling: Coupling,
    #[serde(default)]
    pub probes: Vec<ProbeSpec>,
    #[serde(default)]
    pub external: External,
}

fn default_gravity() -> [f64; 2] {
    [0.0, -9.8]
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    pub end_time: f64,
    /// Probes are sampled every `probe_interval` s, VTK written every `output_interval` s.
    pub output_interval: f64,
    pub probe_interval: Option<f64>,
    #[serde(default = "yes")]
    pub vtk: bool,
    /// The VTK files' numbers: "binary" (appended raw bytes, the default) or
    /// "ascii" (text). Both are exact.
    #[serde(default = "binary")]
    pub vtk_format: String,
    /// Log every N-th coupled step to MCAP (0: no log).
    #[serde(default = "one")]
    pub log_every: u64,
    /// Deadline of each RPC, s.
    #[serde(default = "default_timeout")]
    pub rpc_timeout: f64,
    /// The coupled loop's Advance calls over one stream per solver
    /// (`AdvanceStream`); false: one unary call each.
    #[serde(default = "yes")]
    pub advance_stream: bool,
    /// The MCAP log's chunk compression: "lz4" (the default: about 3.5 times
    /// less CPU to write than zstd, files about 13 % larger), "zstd"
    /// (smallest files) or "none". The writer's CPU time is taken from the
    /// cores the solvers share.
    #[serde(default = "lz4")]
    pub log_compression: String,
}

fn yes() -> bool {
    true
}
fn one() -> u64 {
    1
}
fn binary() -> String {
    "binary".into()
}
fn lz4() -> String {
    "lz4".into()
}
fn default_timeout() -> f64 {
    600.0
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tank {
    #[serde(default)]
    pub origin: [f64; 2],
    pub width: f64,
    pub height: f64,
    /// Wall particle layers (default: enough to fill the kernel support).
    pub layers: Option<usize>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    pub amplitude: f64,
    pub period: f64,
    #[serde(default)]
    pub axis: u32,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    pub dp: f64,
    #[serde(default = "h133")]
    pub h_factor: f64,
    #[serde(default = "rho_w")]
    pub rho0: f64,
    /// H of c_f = 10 sqrt(g H): the largest fluid depth.
    pub depth: f64,
    #[serde(default = "ten")]
    pub sound_speed_factor: f64,
    #[serde(default = "alpha01")]
    pub alpha: f64,
    #[serde(default = "seven")]
    pub gamma: f64,
    /// "sound_speed" (p0 = rho0 c^2 / gamma) or "paper" (p0 = rho0 g H).
    #[serde(default = "eos_default")]
    pub eos: String,
    #[serde(default = "gauss")]
    pub kernel: String,
    /// "symmetric" (each pair once; default) or "gather" (each particle over
    /// all its neighbours): the same terms, sums equal to round-off.
    #[serde(default = "symmetric")]
    pub pair_sweep: String,
    #[serde(default)]
    pub density_diffusion: f64,
    /// Dummy pressures clamped at >= 0 (option, Hughes and Graham 2010).
    #[serde(default)]
    pub wall_pressure_floor: bool,
    /// Remove fluid particles that leave the domain instead of stopping (option).
    #[serde(default)]
    pub remove_escaped: bool,
    /// Fluid-dummy pressure terms floored at 0: no attraction to walls (option).
    #[serde(default)]
    pub no_wall_attraction: bool,
    /// Kernel-gradient correction of Eq. 5 (option, beyond the paper).
    #[serde(default)]
    pub kernel_correction: bool,
    #[serde(default = "cfl_f")]
    pub cfl: f64,
    /// Rectangles of fluid [x0, y0, x1, y1].
    pub blocks: Vec<R4>,
    pub tank: Option<Tank>,
    /// Extra wall rectangles.
    #[serde(default)]
    pub walls: Vec<R4>,
    pub motion: Option<Motion>,
    #[serde(default)]
    pub still_water_level: f64,
}

fn h133() -> f64 {
    1.33
}
fn rho_w() -> f64 {
    1000.0
}
fn ten() -> f64 {
    10.0
}
fn alpha01() -> f64 {
    0.1
}
fn seven() -> f64 {
    7.0
}
fn eos_default() -> String {
    "sound_speed".into()
}
fn symmetric() -> String {
    "symmetric".into()
}
fn gauss() -> String {
    "gaussian".into()
}
fn cfl_f() -> f64 {
    0.25
}
fn cfl_s() -> f64 {
    0.8
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    pub rect: R4,
    pub rho0: f64,
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    #[serde(default)]
    pub plane_strain: bool,
    #[serde(default)]
    pub thickness: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Load {
    pub rect: R4,
    #[serde(default)]
    pub fx: f64,
    #[serde(default)]
    pub fy: f64,
    #[serde(default)]
    pub ramp_time: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateMode {
    pub x_clamp: f64,
    pub length: f64,
    #[serde(default = "kl1")]
    pub kl: f64,
    pub v_tip: f64,
}
fn kl1() -> f64 {
    1.875
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solid {
    pub dp: f64,
    #[serde(default = "h133")]
    pub h_factor: f64,
    #[serde(default = "gauss")]
    pub kernel: String,
    #[serde(default = "alpha01")]
    pub alpha: f64,
    #[serde(default = "cfl_s")]
    pub cfl: f64,
    #[serde(default)]
    pub kernel_correction: bool,
    /// Quadratic moving-least-squares reference gradient (option; replaces
    /// kernel_correction): exact for bending at the free surfaces.
    #[serde(default)]
    pub second_order_gradient: bool,
    /// Clamp by mirror ghosts (option): clamped particles take minus the
    /// displacement of their image across the clamp face.
    #[serde(default)]
    pub mirror_clamp: bool,
    /// Interface force at the body's corners (option; Eq. 23 leaves them out).
    #[serde(default)]
    pub interface_corners: bool,
    #[serde(default)]
    pub hourglass: f64,
    /// "paper" (Hooke on Euler-Almansi) or "svk" (St Venant-Kirchhoff).
    #[serde(default = "paper")]
    pub stress_model: String,
    #[serde(default)]
    pub damping: f64,
    pub bodies: Vec<Body>,
    #[serde(default)]
    pub clamps: Vec<R4>,
    #[serde(default)]
    pub loads: Vec<Load>,
    pub initial_velocity: Option<PlateMode>,
}
fn paper() -> String {
    "paper".into()
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coupling {
    /// Let the solid sub-cycle inside the fluid's step instead of taking the
    /// minimum of both stable steps (Eq. 24) for everyone.
    #[serde(default)]
    pub subcycle: bool,
    /// Multi-rate option: the fluid takes this many of its stable steps per
    /// exchange (1: the paper's, one exchange per fluid step). Between
    /// exchanges the solid's coupling particles move as extrapolated from the
    /// exchange (x + v tau + a tau^2 / 2) and the loads are those of the
    /// fluid's last step; the solid takes the whole interval at its own step.
    #[serde(default = "one_u32")]
    pub fluid_substeps: u32,
    /// Momentum-conserving interface force instead of Eq. 22.
    #[serde(default)]
    pub momentum_conserving: bool,
    /// Leave the solid's acceleration out of Eq. 8 (option; the paper keeps it).
    #[serde(default)]
    pub ignore_solid_acceleration: bool,
    /// Eq. 22 with max(p, 0): no suction on the structure (option).
    #[serde(default)]
    pub no_suction: bool,
    /// Count fluid particles inside the solid instead of stopping the run.
    #[serde(default)]
    pub penetration_warn_only: bool,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Whitespace-separated file; `#` lines are comments. Relative to the case file.
    pub file: String,
    /// Column of the value (0 = time).
    #[serde(default = "one_usize")]
    pub column: usize,
    /// Reference time = file time * time_scale; value = file value * value_scale.
    #[serde(default = "onef")]
    pub time_scale: f64,
    #[serde(default = "onef")]
    pub value_scale: f64,
    /// Label in plots.
    pub label: Option<String>,
}
fn one_usize() -> usize {
    1
}
fn one_u32() -> u32 {
    1
}

/// A case without a `[coupling]` section: the paper's coupling.
impl Default for Coupling {
    fn default() -> Self {
        Coupling { subcycle: false, fluid_substeps: 1, momentum_conserving: false, ignore_solid_acceleration: false, no_suction: false, penetration_warn_only: false }
    }
}
fn onef() -> f64 {
    1.0
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSpec {
    pub name: String,
    /// surface_elevation, pressure, front_x, displacement_x, displacement_y, stress_yy, von_mises,
    /// fluid_force_x, fluid_force_y, fluid_moment
    pub kind: String,
    #[serde(default)]
    pub x: f64,
    #[serde(default)]
    pub y: f64,
    /// Subtracted from the solver's value (e.g. the still-water level for an elevation).
    #[serde(default)]
    pub offset: f64,
    /// The written value is (raw - offset) * scale.
    #[serde(default = "onef")]
    pub scale: f64,
    /// Time axis of the CSV/plot column is t * time_scale.
    #[serde(default = "onef")]
    pub time_scale: f64,
    #[serde(default)]
    pub reference: Vec<Reference>,
    /// Analytical value the probe should settle to (the sweep's error is the
    /// relative difference of the mean over the last quarter of the run).
    pub expect: Option<f64>,
    /// Analytical period of the probe's oscillation, in the probe's time units
    /// (the sweep measures it from upward zero crossings).
    pub expect_period: Option<f64>,
    /// Analytical amplitude (largest |value|).
    pub expect_amplitude: Option<f64>,
    /// With two or more references: the tolerance of their band, in the
    /// probe's unit. The run counts the first reference's times, up to the
    /// peak of the references' mean, at which ours lies within
    /// [min - band, max + band] of them (`output::band`).
    pub band: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct External {
    pub fluid: Option<ExternalSolver>,
    pub solid: Option<ExternalSolver>,
}

/// An alternative solver: a command to launch (it must print `LISTENING host:port`
/// on stdout, like the built-in servers) or the address of a running one.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalSolver {
    pub command: Option<Vec<String>>,
    pub address: Option<String>,
}

/// A case as loaded: parsed, overridden, validated.
#[derive(Debug, Clone)]
pub struct LoadedCase {
    pub path: PathBuf,
    pub text: String,
    pub overrides: Vec<String>,
    pub case: Case,
}

impl LoadedCase {
    pub fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }
}

fn err(file: &Path, key: &str, reason: impl Into<String>) -> CaseError {
    CaseError { file: file.display().to_string(), key: key.into(), reason: reason.into() }
}

/// Applies `KEY=VALUE` (dotted key, VALUE parsed as TOML, else taken as a string).
pub fn apply_override(table: &mut toml::Table, spec: &str, file: &Path) -> Result<(), CaseError> {
    let (key, val) = spec.split_once('=').ok_or_else(|| err(file, spec, "--set needs KEY=VALUE"))?;
    let key = key.trim();
    let value: toml::Value = match format!("v = {}", val.trim()).parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap(),
        Err(_) => toml::Value::String(val.trim().to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = table;
    for (k, p) in parts.iter().enumerate() {
        if k + 1 == parts.len() {
            cur.insert((*p).to_string(), value);
            return Ok(());
        }
        // Array index: name.N
        let next = cur.entry((*p).to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match next {
            toml::Value::Table(t) => t,
            toml::Value::Array(a) => {
                let idx: usize = parts[k + 1].parse().map_err(|_| err(file, key, format!("{p} is an array: give an index")))?;
                let rest = parts[k + 2..].join(".");
                let item = a.get_mut(idx).ok_or_else(|| err(file, key, format!("{p} has no entry {idx}")))?;
                let t = item.as_table_mut().ok_or_else(|| err(file, key, format!("{p}.{idx} is not a table")))?;
                if rest.is_empty() {
                    return Err(err(file, key, "cannot replace an array entry"));
                }
                return apply_override(t, &format!("{rest}={}", val.trim()), file);
            }
            _ => return Err(err(file, key, format!("{p} is not a table"))),
        };
    }
    Ok(())
}

pub fn load(path: &Path, overrides: &[String]) -> Result<LoadedCase, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|e| err(path, "-", format!("cannot read: {e}")))?;
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| err(path, "-", e.to_string().trim().replace('\n', " ")))?;
    for o in overrides {
        apply_override(&mut table, o, path)?;
    }
    // The dotted key of the offending field (serde's own error names only the
    // table it was found in).
    let case: Case = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let key = e.path().to_string();
        let key = if key.is_empty() || key == "." { "-".to_string() } else { key };
        err(path, &key, e.into_inner().to_string().trim().replace('\n', " "))
    })?;
    let lc = LoadedCase { path: path.to_path_buf(), text, overrides: overrides.to_vec(), case };
    validate(&lc)?;
    Ok(lc)
}

fn rect_ok(r: &R4) -> bool {
    r.iter().all(|v| v.is_finite()) && r[2] > r[0] && r[3] > r[1]
}

fn inside(r: &R4, d: &R4) -> bool {
    r[0] >= d[0] && r[1] >= d[1] && r[2] <= d[2] && r[3] <= d[3]
}

/// What is allowed but likely not meant, one line each (printed by `cosim run`
/// and `cosim check`): a wall rectangle thinner than the fluid kernel's
/// support, so that fluid beside it sums over a truncated dummy layer (the
/// wall pushes back less than a full one; a `tank` gets its layers from the
/// support itself).
pub fn warnings(lc: &LoadedCase) -> Vec<String> {
    let Some(fl) = &lc.case.fluid else { return Vec::new() };
    let support = lc.case.fluid_support();
    fl.walls
        .iter()
        .enumerate()
        .filter_map(|(k, w)| {
            let thick = (w[2] - w[0]).min(w[3] - w[1]);
            (thick < support * (1.0 - 1e-6)).then(|| {
                format!(
                    "{}: fluid.walls[{k}] is {thick:.4} m thick, under the fluid kernel's support {support:.4} m ({:.1} of the {:.1} layers it reaches at dp {}): fluid beside it feels a truncated wall",
                    lc.path.display(),
                    thick / fl.dp,
                    support / fl.dp,
                    fl.dp
                )
            })
        })
        .collect()
}

pub fn validate(lc: &LoadedCase) -> Result<(), CaseError> {
    let f = &lc.path;
    let c = &lc.case;
    let pos = |key: &str, v: f64| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(err(f, key, format!("must be > 0, got {v}"))) };
    let nonneg = |key: &str, v: f64| if v.is_finite() && v >= 0.0 { Ok(()) } else { Err(err(f, key, format!("must be >= 0, got {v}"))) };
    if !rect_ok(&c.domain) {
        return Err(err(f, "domain", "must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0"));
    }
    pos("run.end_time", c.run.end_time)?;
    pos("run.output_interval", c.run.output_interval)?;
    if let Some(p) = c.run.probe_interval {
        pos("run.probe_interval", p)?;
    }
    pos("run.rpc_timeout", c.run.rpc_timeout)?;
    // Outputs and probe rows a run would write: bounded, so that a slip of
    // the exponent does not fill the disk (or run for ever) one file at a time.
    let count = |key: &str, interval: f64, most: f64, what: &str| {
        let n = c.run.end_time / interval;
        if n <= most {
            Ok(())
        } else {
            Err(err(f, key, format!("{interval} s gives {n:.3e} {what} over run.end_time = {} s (at most {most:.0e})", c.run.end_time)))
        }
    };
    // (Each output time also ends a step, VTK or not.)
    count("run.output_interval", c.run.output_interval, if c.run.vtk { 1e5 } else { 1e7 }, if c.run.vtk { "VTK outputs" } else { "output times" })?;
    count("run.probe_interval", c.run.probe_interval.unwrap_or(c.run.output_interval), 1e7, "probe rows")?;
    log_compression(&c.run.log_compression).map_err(|r| err(f, "run.log_compression", r))?;
    vtk_format(&c.run.vtk_format).map_err(|r| err(f, "run.vtk_format", r))?;
    if !(1..=1000).contains(&c.coupling.fluid_substeps) {
        return Err(err(f, "coupling.fluid_substeps", format!("must be 1 to 1000, got {}", c.coupling.fluid_substeps)));
    }
    if c.fluid.is_none() && c.solid.is_none() {
        return Err(err(f, "fluid/solid", "a case needs a [fluid] or a [solid] section"));
    }
    if let Some(fl) = &c.fluid {
        pos("fluid.dp", fl.dp)?;
        pos("fluid.h_factor", fl.h_factor)?;
        pos("fluid.rho0", fl.rho0)?;
        pos("fluid.depth", fl.depth)?;
        pos("fluid.sound_speed_factor", fl.sound_speed_factor)?;
        pos("fluid.gamma", fl.gamma)?;
        pos("fluid.cfl", fl.cfl)?;
        nonneg("fluid.alpha", fl.alpha)?;
        nonneg("fluid.density_diffusion", fl.density_diffusion)?;
        kernel(&fl.kernel).map_err(|r| err(f, "fluid.kernel", r))?;
        let sweep = pair_sweep(&fl.pair_sweep).map_err(|r| err(f, "fluid.pair_sweep", r))?;
        if fl.kernel_correction && sweep != pb::PairSweep::Symmetric {
            return Err(err(f, "fluid.kernel_correction", "needs fluid.pair_sweep = \"symmetric\" (the gather has no pass for the correction matrices)"));
        }
        eos(&fl.eos).map_err(|r| err(f, "fluid.eos", r))?;
        if fl.blocks.is_empty() {
            return Err(err(f, "fluid.blocks", "needs at least one fluid rectangle"));
        }
        for (k, b) in fl.blocks.iter().enumerate() {
            if !rect_ok(b) {
                return Err(err(f, &format!("fluid.blocks[{k}]"), "must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0"));
            }
            if !inside(b, &c.domain) {
                return Err(err(f, &format!("fluid.blocks[{k}]"), format!("{b:?} lies outside the domain {:?}", c.domain)));
            }
            if let Some(t) = &fl.tank {
                let tr = [t.origin[0], t.origin[1], t.origin[0] + t.width, t.origin[1] + t.height];
                if !inside(b, &tr) {
                    return Err(err(f, &format!("fluid.blocks[{k}]"), format!("{b:?} lies outside the tank {tr:?}")));
                }
            }
        }
        for (k, b) in fl.walls.iter().enumerate() {
            if !rect_ok(b) {
                return Err(err(f, &format!("fluid.walls[{k}]"), "must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0"));
            }
        }
        if let Some(t) = &fl.tank {
            pos("fluid.tank.width", t.width)?;
            pos("fluid.tank.height", t.height)?;
        }
        if let Some(m) = &fl.motion {
            pos("fluid.motion.period", m.period)?;
            if m.axis > 1 {
                return Err(err(f, "fluid.motion.axis", "must be 0 (x) or 1 (y)"));
            }
        }
    }
    if let Some(s) = &c.solid {
        pos("solid.dp", s.dp)?;
        pos("solid.h_factor", s.h_factor)?;
        pos("solid.cfl", s.cfl)?;
        nonneg("solid.alpha", s.alpha)?;
        nonneg("solid.hourglass", s.hourglass)?;
        nonneg("solid.damping", s.damping)?;
        kernel(&s.kernel).map_err(|r| err(f, "solid.kernel", r))?;
        stress_model(&s.stress_model).map_err(|r| err(f, "solid.stress_model", r))?;
        if s.bodies.is_empty() {
            return Err(err(f, "solid.bodies", "needs at least one body"));
        }
        for (k, b) in s.bodies.iter().enumerate() {
            let key = |n: &str| format!("solid.bodies[{k}].{n}");
            if !rect_ok(&b.rect) {
                return Err(err(f, &key("rect"), "must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0"));
            }
            if !inside(&b.rect, &c.domain) {
                return Err(err(f, &key("rect"), format!("{:?} lies outside the domain {:?}", b.rect, c.domain)));
            }
            pos(&key("rho0"), b.rho0)?;
            pos(&key("youngs_modulus"), b.youngs_modulus)?;
            if !(b.poisson_ratio > -1.0 && b.poisson_ratio < 0.5) {
                return Err(err(f, &key("poisson_ratio"), format!("must lie in (-1, 0.5), got {}", b.poisson_ratio)));
            }
            if !b.plane_strain {
                pos(&key("thickness"), b.thickness).map_err(|e| CaseError { reason: format!("{} (plane stress needs the thickness)", e.reason), ..e })?;
            }
        }
        for (k, r) in s.clamps.iter().enumerate() {
            if !rect_ok(r) {
                return Err(err(f, &format!("solid.clamps[{k}]"), "must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0"));
            }
        }
        for (k, l) in s.loads.iter().enumerate() {
            if !rect_ok(&l.rect) {
                return Err(err(f, &format!("solid.loads[{k}].rect"), "must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0"));
            }
            nonneg(&format!("solid.loads[{k}].ramp_time"), l.ramp_time)?;
        }
    }
    for (k, p) in c.probes.iter().enumerate() {
        // A probe's name heads its CSV column and names its PNG.
        if p.name.trim().is_empty() {
            return Err(err(f, &format!("probes[{k}].name"), "must not be empty"));
        }
        if let Some(first) = c.probes[..k].iter().position(|q| q.name == p.name) {
            return Err(err(f, &format!("probes[{k}].name"), format!("{:?} is already the name of probes[{first}] (names head the CSV columns and name the plots)", p.name)));
        }
        let kind = probe_kind(&p.kind).map_err(|r| err(f, &format!("probes[{k}].kind"), r))?;
        let fluid_kind = matches!(kind, pb::ProbeKind::ProbeSurfaceElevation | pb::ProbeKind::ProbePressure | pb::ProbeKind::ProbeFrontX);
        if fluid_kind && c.fluid.is_none() {
            return Err(err(f, &format!("probes[{k}].kind"), format!("{} needs a [fluid] section", p.kind)));
        }
        if !fluid_kind && c.solid.is_none() {
            return Err(err(f, &format!("probes[{k}].kind"), format!("{} needs a [solid] section", p.kind)));
        }
        if let Some(b) = p.band {
            if !(b.is_finite() && b >= 0.0) {
                return Err(err(f, &format!("probes[{k}].band"), format!("must be a finite tolerance >= 0, not {b}")));
            }
            if p.reference.len() < 2 {
                return Err(err(f, &format!("probes[{k}].band"), format!("needs two or more references to make a band; the probe has {}", p.reference.len())));
            }
        }
        for (r, rf) in p.reference.iter().enumerate() {
            let path = lc.dir().join(&rf.file);
            if !path.exists() {
                return Err(err(f, &format!("probes[{k}].reference[{r}].file"), format!("{} does not exist", path.display())));
            }
        }
    }
    Ok(())
}

fn kernel(s: &str) -> Result<pb::Kernel, String> {
    match s {
        "gaussian" => Ok(pb::Kernel::Gaussian),
        "wendland_c2" | "wendland" => Ok(pb::Kernel::WendlandC2),
        _ => Err(format!("unknown kernel {s:?} (gaussian, wendland_c2)")),
    }
}
/// The VTK file format named by `run.vtk_format`.
pub fn vtk_format(s: &str) -> Result<crate::output::VtkFormat, String> {
    match s {
        "binary" => Ok(crate::output::VtkFormat::Binary),
        "ascii" => Ok(crate::output::VtkFormat::Ascii),
        _ => Err(format!("unknown VTK format {s:?} (binary, ascii)")),
    }
}

/// The MCAP chunk compression named by `run.log_compression`.
pub fn log_compression(s: &str) -> Result<Option<mcap::Compression>, String> {
    match s {
        "zstd" => Ok(Some(mcap::Compression::Zstd)),
        "lz4" => Ok(Some(mcap::Compression::Lz4)),
        "none" => Ok(None),
        _ => Err(format!("unknown log compression {s:?} (zstd, lz4, none)")),
    }
}
fn pair_sweep(s: &str) -> Result<pb::PairSweep, String> {
    match s {
        "symmetric" => Ok(pb::PairSweep::Symmetric),
        "gather" => Ok(pb::PairSweep::Gather),
        _ => Err(format!("unknown pair sweep {s:?} (symmetric, gather)")),
    }
}

fn eos(s: &str) -> Result<pb::EosReference, String> {
    match s {
        "sound_speed" => Ok(pb::EosReference::SoundSpeed),
        "paper" => Ok(pb::EosReference::PaperRhoGH),
        _ => Err(format!("unknown eos {s:?} (sound_speed, paper)")),
    }
}
fn stress_model(s: &str) -> Result<pb::StressModel, String> {
    match s {
        "paper" => Ok(pb::StressModel::PaperHookeAlmansi),
        "svk" => Ok(pb::StressModel::StVenantKirchhoff),
        "neo_hookean" => Ok(pb::StressModel::NeoHookean),
        _ => Err(format!("unknown stress_model {s:?} (paper, svk, neo_hookean)")),
    }
}
pub fn probe_kind(s: &str) -> Result<pb::ProbeKind, String> {
    use pb::ProbeKind::*;
    Ok(match s {
        "surface_elevation" => ProbeSurfaceElevation,
        "pressure" => ProbePressure,
        "front_x" => ProbeFrontX,
        "displacement_x" => ProbeDisplacementX,
        "displacement_y" => ProbeDisplacementY,
        "stress_yy" => ProbeStressYy,
        "von_mises" => ProbeVonMises,
        "fluid_force_x" => ProbeFluidForceX,
        "fluid_force_y" => ProbeFluidForceY,
        "fluid_moment" => ProbeFluidMoment,
        _ => return Err(format!("unknown probe kind {s:?}")),
    })
}

pub fn is_fluid_probe(p: &ProbeSpec) -> bool {
    matches!(probe_kind(&p.kind), Ok(pb::ProbeKind::ProbeSurfaceElevation | pb::ProbeKind::ProbePressure | pb::ProbeKind::ProbeFrontX))
}

fn prect(r: &R4) -> pb::Rect {
    pb::Rect { x0: r[0], y0: r[1], x1: r[2], y1: r[3] }
}

fn support(kernel_name: &str, h: f64) -> f64 {
    match kernel(kernel_name) {
        Ok(pb::Kernel::WendlandC2) => 2.0 * h,
        _ => 3.0 * h,
    }
}

impl Case {
    /// The fluid's kernel support radius (the reach of its dummy particles).
    pub fn fluid_support(&self) -> f64 {
        self.fluid.as_ref().map(|f| support(&f.kernel, f.h_factor * f.dp)).unwrap_or(0.0)
    }

    pub fn fluid_config(&self) -> Option<pb::FluidConfig> {
        let f = self.fluid.as_ref()?;
        let mut walls: Vec<pb::Rect> = f.walls.iter().map(prect).collect();
        if let Some(t) = &f.tank {
            let layers = t.layers.unwrap_or_else(|| sph_layers(self.fluid_support(), f.dp));
            let lt = layers as f64 * f.dp;
            let (x0, y0) = (t.origin[0], t.origin[1]);
            walls.push(pb::Rect { x0: x0 - lt, y0: y0 - lt, x1: x0, y1: y0 + t.height });
            walls.push(pb::Rect { x0: x0 + t.width, y0: y0 - lt, x1: x0 + t.width + lt, y1: y0 + t.height });
            walls.push(pb::Rect { x0, y0: y0 - lt, x1: x0 + t.width, y1: y0 });
        }
        Some(pb::FluidConfig {
            contract_version: pb::CONTRACT_VERSION,
            dp: f.dp,
            h_factor: f.h_factor,
            rho0: f.rho0,
            gravity_x: self.gravity[0],
            gravity_y: self.gravity[1],
            depth: f.depth,
            sound_speed_factor: f.sound_speed_factor,
            alpha: f.alpha,
            gamma: f.gamma,
            eos_reference: eos(&f.eos).unwrap() as i32,
            kernel: kernel(&f.kernel).unwrap() as i32,
            density_diffusion: f.density_diffusion,
            wall_pressure_floor: f.wall_pressure_floor,
            remove_escaped: f.remove_escaped,
            no_wall_attraction: f.no_wall_attraction,
            kernel_correction: f.kernel_correction,
            pair_sweep: pair_sweep(&f.pair_sweep).unwrap() as i32,
            cfl: f.cfl,
            fluid_blocks: f.blocks.iter().map(prect).collect(),
            wall_blocks: walls,
            wall_motion: f.motion.as_ref().map(|m| pb::WallMotion { amplitude: m.amplitude, period: m.period, axis: m.axis }),
            domain: Some(prect(&self.domain)),
            probes: self.probes.iter().filter(|p| is_fluid_probe(p)).map(to_probe).collect(),
            solid: None,
            momentum_conserving_interface: self.coupling.momentum_conserving,
            still_water_level: f.still_water_level,
            ignore_solid_acceleration: self.coupling.ignore_solid_acceleration,
            no_interface_suction: self.coupling.no_suction,
            penetration_warn_only: self.coupling.penetration_warn_only,
        })
    }

    pub fn solid_config(&self) -> Option<pb::SolidConfig> {
        let s = self.solid.as_ref()?;
        Some(pb::SolidConfig {
            contract_version: pb::CONTRACT_VERSION,
            dp: s.dp,
            h_factor: s.h_factor,
            kernel: kernel(&s.kernel).unwrap() as i32,
            gravity_x: self.gravity[0],
            gravity_y: self.gravity[1],
            bodies: s
                .bodies
                .iter()
                .map(|b| pb::SolidBody {
                    rect: Some(prect(&b.rect)),
                    material: Some(pb::SolidMaterial { rho0: b.rho0, youngs_modulus: b.youngs_modulus, poisson_ratio: b.poisson_ratio }),
                    plane_strain: b.plane_strain,
                    thickness: b.thickness,
                })
                .collect(),
            clamps: s.clamps.iter().map(|r| pb::Clamp { region: Some(prect(r)) }).collect(),
            loads: s.loads.iter().map(|l| pb::Load { region: Some(prect(&l.rect)), fx: l.fx, fy: l.fy, ramp_time: l.ramp_time }).collect(),
            initial_velocity: s.initial_velocity.as_ref().map(|p| pb::PlateModeVelocity { x_clamp: p.x_clamp, length: p.length, kl: p.kl, v_tip: p.v_tip }),
            alpha: s.alpha,
            cfl: s.cfl,
            kernel_correction: s.kernel_correction,
            second_order_gradient: s.second_order_gradient,
            mirror_clamp: s.mirror_clamp,
            interface_corners: s.interface_corners,
            hourglass: s.hourglass,
            stress_model: stress_model(&s.stress_model).unwrap() as i32,
            damping: s.damping,
            coupling_reach: if self.fluid.is_some() { self.fluid_support() } else { 0.0 },
            probes: self.probes.iter().filter(|p| !is_fluid_probe(p)).map(to_probe).collect(),
            domain: Some(prect(&self.domain)),
        })
    }
}

fn sph_layers(support: f64, dp: f64) -> usize {
    ((support / dp - 1e-9).ceil() as usize).max(3)
}

fn to_probe(p: &ProbeSpec) -> pb::Probe {
    pb::Probe { name: p.name.clone(), kind: probe_kind(&p.kind).unwrap() as i32, x: p.x, y: p.y }
}

/// Reads a reference curve: (time, value) pairs, scaled.
pub fn read_reference(dir: &Path, r: &Reference) -> Result<Vec<(f64, f64)>, String> {
    let path = dir.join(&r.file);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = Vec::new();
    for line in text.lines() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let cols: Vec<f64> = l.split_whitespace().filter_map(|v| v.parse().ok()).collect();
        if cols.len() > r.column {
            out.push((cols[0] * r.time_scale, cols[r.column] * r.value_scale));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cases_dir() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases")
    }

    #[test]
    fn every_shipped_case_loads_and_validates_without_warnings() {
        let mut n = 0;
        for e in std::fs::read_dir(cases_dir()).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                let lc = load(&p, &[]).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                let w = warnings(&lc);
                assert!(w.is_empty(), "{}: {w:?}", p.display());
                n += 1;
            }
        }
        assert!(n >= 10, "found {n} cases");
    }

    #[test]
    fn a_case_without_coupling_gets_the_papers_coupling() {
        let lc = load(&cases_dir().join("sloshing_tank.toml"), &[]).unwrap();
        assert_eq!(lc.case.coupling.fluid_substeps, 1);
        assert!(!lc.case.coupling.subcycle && !lc.case.coupling.momentum_conserving);
        let e = load(&cases_dir().join("elastic_gate.toml"), &["coupling.fluid_substeps=0".into()]).unwrap_err().to_string();
        assert!(e.contains("coupling.fluid_substeps") && e.contains("elastic_gate.toml"), "{e}");
    }

    #[test]
    fn an_unknown_or_mistyped_key_is_named_with_its_table() {
        let f = cases_dir().join("sloshing_tank.toml");
        let e = load(&f, &["fluid.kernl=\"wendland_c2\"".into()]).unwrap_err();
        assert_eq!(e.key, "fluid.kernl", "{e}");
        assert!(e.reason.contains("unknown field"), "{e}");
        let e = load(&f, &["fluid.dp=\"fine\"".into()]).unwrap_err();
        assert_eq!(e.key, "fluid.dp", "{e}");
        let e = load(&f, &["probes.0.x=\"left\"".into()]).unwrap_err();
        assert_eq!(e.key, "probes[0].x", "{e}");
    }

    #[test]
    fn a_wall_thinner_than_the_kernel_support_is_warned_of() {
        // (No shipped case at its own dp warns: the test above.) The gate's walls are 4 mm: 4 layers at its dp 0.001, 2 of the 4 the
        // support reaches at dp 0.002.
        let f = cases_dir().join("elastic_gate.toml");
        let w = warnings(&load(&f, &["fluid.dp=0.002".into()]).unwrap());
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(w[0].contains("elastic_gate.toml") && w[0].contains("fluid.walls[0]") && w[0].contains("2.0 of the 4.0 layers"), "{w:?}");
    }

    #[test]
    fn two_probes_with_one_name_are_refused() {
        let f = cases_dir().join("dam_break_elastic_obstacle.toml");
        let e = load(&f, &["probes.1.name=\"ux_top_right\"".into()]).unwrap_err();
        assert_eq!(e.key, "probes[1].name", "{e}");
        assert!(e.reason.contains("probes[0]"), "{e}");
    }

    #[test]
    fn a_band_needs_two_references_and_a_tolerance() {
        let f = cases_dir().join("dam_break_elastic_obstacle.toml");
        assert_eq!(load(&f, &[]).unwrap().case.probes[0].band, Some(0.001));
        let e = load(&f, &["probes.1.band=0.001".into()]).unwrap_err();
        assert_eq!(e.key, "probes[1].band", "{e}");
        assert!(e.reason.contains("two or more references"), "{e}");
        let e = load(&f, &["probes.0.band=-1".into()]).unwrap_err();
        assert_eq!(e.key, "probes[0].band", "{e}");
    }
}
