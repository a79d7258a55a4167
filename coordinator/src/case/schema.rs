//! The case file's schema: what each key is, and its default. Closed sets of
//! choices are enums (serde names a bad value and lists the valid ones); the
//! paper's numbers come from `cosim_proto::paper`, named once there.
//! Each key's doc comment is its description in `docs/cases.md` (`keys.rs`
//! adds its unit, range and place in the paper).
//!
//! The probes' keys are in `probe.rs`, the regions (rectangles, circles,
//! polygons) in `geometry.rs`.

use cosim_proto as pb;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

pub use super::geometry::Region;
pub use super::probe::{ProbeKind, ProbeSpec, Reference, Side};

/// [x0, y0, x1, y1], m.
pub type R4 = [f64; 4];

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// The method the case starts from: "paper" (the paper's scheme, every
    /// default) or "validated" (the shipped coupled cases' settings); the
    /// case's own keys win over its preset's (`case/preset.rs` lists them).
    #[serde(default = "default::preset")]
    pub preset: super::Preset,
    /// Stem of every output file (NAME.mcap, NAME_probes.csv, ...); default: the case file's stem.
    pub name: Option<String>,
    /// Gravity [gx, gy], or [gx, gy, gz] in 3-D (default: 9.8 m/s^2 along
    /// -y in 2-D, along -z in 3-D).
    pub gravity: Option<Vec<f64>>,
    /// Domain [x0, y0, x1, y1], or [x0, y0, z0, x1, y1, z1] for a 3-D case
    /// (its six numbers make the case 3-D): a particle leaving it is a blow-up.
    pub domain: Vec<f64>,
    /// Axes along which the domain repeats: 0 (x), 1 (y), 2 (z, in 3-D). A
    /// particle leaving at one face comes back at the other, and particles
    /// meet across the faces (a channel, or a slab of a 2-D case a few
    /// particles thick). The domain's extent along each is a whole number of
    /// fluid.dp (and solid.dp where a body spans it: a solid slab, continuous
    /// across the faces); a tank has no sides along it. With a fluid, the
    /// vertical (y in 2-D, z in 3-D) only with fluid.pair_sweep = "gather"
    /// and no tank.
    #[serde(default)]
    pub periodic: Vec<Axis>,
    /// How long to run and what to write.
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

impl Case {
    /// 2 or 3: the domain's numbers over two (validated to be 4 or 6).
    pub fn dim(&self) -> usize {
        if self.domain.len() == 6 {
            3
        } else {
            2
        }
    }
    /// The domain's [x0, y0, x1, y1] (of a 2-D case).
    pub fn domain_rect(&self) -> R4 {
        let d = &self.domain;
        if d.len() == 6 {
            [d[0], d[1], d[3], d[4]]
        } else {
            std::array::from_fn(|k| d.get(k).copied().unwrap_or(f64::NAN))
        }
    }
    /// Whether each axis (x, y, z) is periodic.
    pub fn is_periodic(&self) -> [bool; 3] {
        std::array::from_fn(|a| self.periodic.iter().any(|&p| p as usize == a))
    }
    /// Gravity as three components (z = 0 in 2-D).
    pub fn gravity(&self) -> [f64; 3] {
        match (&self.gravity, self.dim()) {
            (Some(g), _) => std::array::from_fn(|k| g.get(k).copied().unwrap_or(0.0)),
            (None, 2) => [0.0, pb::paper::GRAVITY_Y, 0.0],
            (None, _) => [0.0, 0.0, pb::paper::GRAVITY_Y],
        }
    }
}

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Run {
    /// Simulated time to run to.
    pub end_time: f64,
    /// VTK outputs every `output_interval` (and the probes, unless `probe_interval`).
    pub output_interval: f64,
    /// Probe rows every `probe_interval` (default: `output_interval`).
    pub probe_interval: Option<f64>,
    /// Write VTK files (`.vtu` per output, a `.pvd` series per solver) for ParaView.
    #[serde(default = "default::yes")]
    pub vtk: bool,
    /// How the `.vtu` files hold their numbers.
    #[serde(default)]
    pub vtk_format: VtkFormat,
    /// Log every N-th coupled step to MCAP (0: no log).
    #[serde(default = "default::log_every")]
    pub log_every: u64,
    /// Deadline of each RPC, s.
    #[serde(default = "default::rpc_timeout")]
    pub rpc_timeout: f64,
    /// The coupled loop's Advance calls over one stream per solver
    /// (`AdvanceStream`); false: one unary call each.
    #[serde(default = "default::yes")]
    pub advance_stream: bool,
    /// The MCAP log's chunk compression.
    #[serde(default)]
    pub log_compression: LogCompression,
    /// Write a checkpoint (NAME.checkpoint: both solvers' state and the
    /// coordinator's) at the first probe time after every this much simulated
    /// time; `cosim run --resume OUT` goes on from the last one. Unset: none.
    pub checkpoint_interval: Option<f64>,
}

/// How the `.vtu` files hold their numbers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum VtkFormat {
    /// Raw little-endian bytes appended after the XML (VTK's "appended raw"):
    /// exact, about three quarters of the ASCII size, and fast to write and to read.
    #[default]
    Binary,
    /// Decimal text (shortest round-trip form, so also exact), readable by eye.
    Ascii,
}

/// The MCAP log's chunk compression.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LogCompression {
    /// Fast to write; the default, as the writer shares the solvers' cores.
    #[default]
    Lz4,
    /// About 7 % smaller files for twice the writer's CPU time (the shipped
    /// plate: 259 MB against 280 MB, 4.9 s against 2.5 s of the writer's CPU).
    Zstd,
    /// Uncompressed chunks.
    None,
}

impl LogCompression {
    pub fn mcap(self) -> Option<mcap::Compression> {
        match self {
            LogCompression::Lz4 => Some(mcap::Compression::Lz4),
            LogCompression::Zstd => Some(mcap::Compression::Zstd),
            LogCompression::None => None,
        }
    }
}

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Tank {
    /// Lower left inner corner of the open tank ([x, y], or [x, y, z] in 3-D; default 0).
    #[serde(default)]
    pub origin: Vec<f64>,
    /// Inner width of the tank (along x).
    pub width: f64,
    /// 3-D: inner breadth of the tank (along y).
    pub breadth: Option<f64>,
    /// Inner height of the tank's side walls (along y, or z in 3-D).
    pub height: f64,
    /// Wall particle layers (default: the fluid's own count to fill its kernel support).
    pub layers: Option<usize>,
}

/// A prescribed wall motion: a displacement along one axis.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    /// The law of the displacement S(t).
    #[serde(default)]
    pub kind: MotionKind,
    /// `cosine`: A of S = A cos(2 pi t / T) - A.
    pub amplitude: Option<f64>,
    /// `cosine`: T of S = A cos(2 pi t / T) - A.
    pub period: Option<f64>,
    /// `time_series`: whitespace-separated file of time (column 0, s) and displacement (m); `#` lines are comments. Relative to the case file.
    pub file: Option<String>,
    /// `time_series`: the displacement's column.
    #[serde(default = "default::value_column")]
    pub column: usize,
    /// The axis the walls move along.
    #[serde(default)]
    pub axis: Axis,
    /// `time_series`: the file's samples (t, S), read when the case is loaded.
    #[serde(skip)]
    #[schemars(skip)]
    pub samples: Vec<(f64, f64)>,
}

/// The law of a prescribed displacement.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum MotionKind {
    /// S = A cos(2 pi t / T) - A (the sloshing tank, section 5.1).
    #[default]
    Cosine,
    /// S from a file of (t, S) samples starting at (0, 0), between them a cubic Hermite interpolation (continuous velocity), after the last the wall at rest (a gate's measured lift).
    TimeSeries,
}

/// A wall with a motion of its own (a gate), filled with dummy particles.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MovingWall {
    /// The wall's region (a rectangle [x0, y0, x1, y1], a circle or a polygon) at t = 0.
    pub shape: Region,
    /// How it moves.
    pub motion: Motion,
}

/// The axis a prescribed motion moves along: 0 (x), 1 (y) or, in 3-D, 2 (z) in a case file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(try_from = "u32", into = "u32")]
pub enum Axis {
    #[default]
    X,
    Y,
    Z,
}

impl From<Axis> for u32 {
    fn from(a: Axis) -> u32 {
        a as u32
    }
}

impl TryFrom<u32> for Axis {
    type Error = String;
    fn try_from(a: u32) -> Result<Self, String> {
        match a {
            0 => Ok(Axis::X),
            1 => Ok(Axis::Y),
            2 => Ok(Axis::Z),
            _ => Err(format!("must be 0 (x), 1 (y) or, in 3-D, 2 (z), got {a}")),
        }
    }
}

/// The SPH smoothing kernel (fluid section 2.2, solid section 3).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Kernel {
    /// Truncated at 3h: the paper's.
    #[default]
    Gaussian,
    /// Support 2h (option: fewer neighbours).
    #[serde(alias = "wendland")]
    WendlandC2,
}

impl Kernel {
    pub fn pb(self) -> pb::Kernel {
        match self {
            Kernel::Gaussian => pb::Kernel::Gaussian,
            Kernel::WendlandC2 => pb::Kernel::WendlandC2,
        }
    }
}

/// The reference pressure p0 of Eq. 3.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Eos {
    /// p0 = rho0 c_f^2 / gamma, consistent with the sound speed.
    #[default]
    SoundSpeed,
    /// p0 = rho0 g H, as printed in the paper.
    Paper,
}

impl Eos {
    pub fn pb(self) -> pb::EosReference {
        match self {
            Eos::SoundSpeed => pb::EosReference::SoundSpeed,
            Eos::Paper => pb::EosReference::PaperRhoGH,
        }
    }
}

/// How the fluid's pair loops visit pairs: the same terms either way, sums
/// equal to round-off.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PairSweep {
    /// Each pair once.
    #[default]
    Symmetric,
    /// Each particle over all its neighbours.
    Gather,
}

impl PairSweep {
    pub fn pb(self) -> pb::PairSweep {
        match self {
            PairSweep::Symmetric => pb::PairSweep::Symmetric,
            PairSweep::Gather => pb::PairSweep::Gather,
        }
    }
}

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Initial particle spacing of the fluid and its walls.
    pub dp: f64,
    /// Smoothing length h = h_factor dp.
    #[serde(default = "default::h_factor")]
    pub h_factor: f64,
    /// Reference density rho_0 of Eq. 3.
    #[serde(default = "default::rho_water")]
    pub rho0: f64,
    /// H of c_f = 10 sqrt(g H): the largest fluid depth.
    pub depth: f64,
    /// c_f = sound_speed_factor sqrt(g H).
    #[serde(default = "default::sound_speed_factor")]
    pub sound_speed_factor: f64,
    /// Artificial viscosity coefficient of Eq. 6.
    #[serde(default = "default::alpha")]
    pub alpha: f64,
    /// Exponent of the Tait equation of state.
    #[serde(default = "default::gamma")]
    pub gamma: f64,
    /// The reference pressure p0 of Eq. 3.
    #[serde(default)]
    pub eos: Eos,
    /// The fluid's smoothing kernel.
    #[serde(default)]
    pub kernel: Kernel,
    /// How the fluid's pair loops visit pairs (the same sums to round-off).
    #[serde(default)]
    pub pair_sweep: PairSweep,
    /// delta-SPH density diffusion coefficient (Molteni-Colagrossi form; 0: off).
    #[serde(default)]
    pub density_diffusion: f64,
    /// The walls' and the solid's dummy particles (Eq. 8-9).
    #[serde(default)]
    pub wall: Wall,
    /// Remove fluid particles that leave the domain instead of stopping (option).
    #[serde(default)]
    pub remove_escaped: bool,
    /// Kernel-gradient correction of Eq. 5 (option, beyond the paper).
    #[serde(default)]
    pub kernel_correction: bool,
    /// Each fluid particle moved from its lattice point by up to this fraction of dp on each axis (uniform, from `seed`): a perturbed start for stability tests (option; 0: the paper's lattice).
    #[serde(default)]
    pub jitter: f64,
    /// The jitter's seed: the same seed, the same lattice.
    #[serde(default)]
    pub seed: u64,
    /// The fluid's factor in Eq. 24: dt_f = cfl h / (c_f + v_max).
    #[serde(default = "default::cfl_fluid")]
    pub cfl: f64,
    /// Rectangles of fluid [x0, y0, x1, y1], or boxes [x0, y0, z0, x1, y1, z1] in 3-D.
    pub blocks: Vec<Vec<f64>>,
    pub tank: Option<Tank>,
    /// Extra walls (rectangles, circles, polygons), filled with dummy particles.
    #[serde(default)]
    pub walls: Vec<Region>,
    /// The prescribed motion of every wall of the tank and of `walls` (probe points move with it).
    pub motion: Option<Motion>,
    /// Walls that move on their own (a gate), each with its motion.
    #[serde(default)]
    pub moving_walls: Vec<MovingWall>,
    /// Height of the free surface for the initial hydrostatic pressure (0: each block's top).
    #[serde(default)]
    pub still_water_level: f64,
}

impl Fluid {
    /// The blocks as rectangles (of a 2-D case, whose blocks have four numbers).
    pub fn rects(&self) -> Vec<R4> {
        self.blocks.iter().map(|b| std::array::from_fn(|k| b.get(k).copied().unwrap_or(f64::NAN))).collect()
    }
}

/// The fluid's boundary model: one table, its kind and that kind's settings.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    /// `adami`: dummy particles whose pressure is extrapolated from the fluid (Adami et al. 2012, Eq. 8-9): the paper's.
    #[serde(default)]
    pub kind: WallKind,
    /// Dummy pressures clamped at >= 0 (option, Hughes and Graham 2010).
    #[serde(default)]
    pub pressure_floor: bool,
    /// false: the fluid-dummy pressure terms floored at 0, so that no wall attracts the fluid (option; true: the paper's).
    #[serde(default = "default::yes")]
    pub attraction: bool,
    /// A fluid particle within dp / 2 of a dummy (wall or solid) and approaching it loses that part of its relative velocity before each drift (option: the walls hold the fluid out where Eq. 8's pressure lets it through; false: the paper's).
    #[serde(default)]
    pub no_penetration: bool,
}

/// A case without `fluid.wall` gets the paper's walls (as one with an
/// empty table does: the fields' defaults are these).
impl Default for Wall {
    fn default() -> Self {
        Wall { kind: WallKind::default(), pressure_floor: false, attraction: true, no_penetration: false }
    }
}

/// The fluid's boundary model.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum WallKind {
    /// Adami, Hu and Adams (2012): the paper's.
    #[default]
    Adami,
}

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// The body's rectangle [x0, y0, x1, y1], filled at solid.dp (or `circle`, or `polygon`); in 3-D its box [x0, y0, z0, x1, y1, z1].
    pub rect: Option<Vec<f64>>,
    /// A disk body [cx, cy, r] instead of `rect`.
    pub circle: Option<[f64; 3]>,
    /// A polygon body [[x, y], ...] (vertices in order) instead of `rect`.
    pub polygon: Option<Vec<[f64; 2]>>,
    /// Density in the reference configuration.
    pub rho0: f64,
    /// Young's modulus E.
    pub youngs_modulus: f64,
    /// Poisson's ratio nu.
    pub poisson_ratio: f64,
    /// Plane strain (Eq. 16) instead of plane stress (Eq. 15).
    #[serde(default)]
    pub plane_strain: bool,
    /// Out-of-plane thickness in plane stress: point loads in N become N/m.
    #[serde(default)]
    pub thickness: f64,
}

impl Body {
    /// The body's region: the one of `rect`, `circle`, `polygon` given
    /// (validation refuses none or several).
    pub fn region(&self) -> Region {
        match (&self.rect, &self.circle, &self.polygon) {
            (Some(r), _, _) => match <[f64; 6]>::try_from(r.as_slice()) {
                Ok(b) => Region::Box(b),
                Err(_) => Region::Rect(std::array::from_fn(|k| r.get(k).copied().unwrap_or(f64::NAN))),
            },
            (None, Some(c), _) => Region::Circle { circle: *c, z: None },
            (None, None, Some(p)) => Region::Polygon { polygon: p.clone(), z: None },
            (None, None, None) => Region::Rect([0.0; 4]),
        }
    }
}

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Load {
    /// The particles inside share the load equally: [x0, y0, x1, y1], or in 3-D the box [x0, y0, z0, x1, y1, z1].
    pub rect: Vec<f64>,
    /// Total force along x (divided by the thickness in plane stress).
    #[serde(default)]
    pub fx: f64,
    /// Total force along y (divided by the thickness in plane stress).
    #[serde(default)]
    pub fy: f64,
    /// Total force along z (3-D).
    #[serde(default)]
    pub fz: f64,
    /// The load rises linearly from 0 over this time (0: applied at once).
    #[serde(default)]
    pub ramp_time: f64,
}

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlateMode {
    /// x of the clamped end.
    pub x_clamp: f64,
    /// Free length L of the plate.
    pub length: f64,
    /// kL of the mode shape (1.875: the first mode of a clamped-free beam).
    #[serde(default = "default::first_mode_kl")]
    pub kl: f64,
    /// Initial vertical speed of the free end.
    pub v_tip: f64,
}

/// The solid's reference kernel gradient (Eq. 14, 19): one choice, one key.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SolidGradient {
    /// The kernel's own gradient: the paper's.
    #[default]
    Plain,
    /// Bonet and Lok's correction, exact for linear fields.
    BonetLok,
    /// A quadratic moving-least-squares fit, exact for quadratic fields.
    Quadratic,
}

impl SolidGradient {
    /// The case file's spelling.
    pub fn name(self) -> &'static str {
        match self {
            SolidGradient::Plain => "plain",
            SolidGradient::BonetLok => "bonet_lok",
            SolidGradient::Quadratic => "quadratic",
        }
    }
}

/// The solid's constitutive law (section 3).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum StressModel {
    /// Hooke on the Euler-Almansi strain: the paper's.
    #[default]
    Paper,
    /// St Venant-Kirchhoff: S = lambda tr(E) I + 2 mu E.
    Svk,
    /// Compressible neo-Hookean.
    NeoHookean,
}

impl StressModel {
    pub fn pb(self) -> pb::StressModel {
        match self {
            StressModel::Paper => pb::StressModel::PaperHookeAlmansi,
            StressModel::Svk => pb::StressModel::StVenantKirchhoff,
            StressModel::NeoHookean => pb::StressModel::NeoHookean,
        }
    }
}

/// A built-in solid solver.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SolidMethod {
    /// Total-Lagrangian SPH (paper section 3): `solid-server`.
    #[default]
    Tlsph,
    /// Total-Lagrangian Q4 finite elements, nodes on the particles' lattice: `fe-solid-server`.
    Fe,
}

impl SolidMethod {
    /// Its server's binary.
    pub fn binary(self) -> &'static str {
        match self {
            SolidMethod::Tlsph => "solid-server",
            SolidMethod::Fe => "fe-solid-server",
        }
    }
}

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Solid {
    /// The built-in solid solver: `tlsph` (solid-server, the paper's total-Lagrangian SPH) or `fe` (fe-solid-server, Q4 finite elements on the same lattice). An `[external.solid]` solver replaces either.
    #[serde(default)]
    pub solver: SolidMethod,
    /// Particle spacing of the bodies (the FE solver's node spacing).
    pub dp: f64,
    /// Smoothing length h = h_factor dp.
    #[serde(default = "default::h_factor")]
    pub h_factor: f64,
    /// The solid's smoothing kernel.
    #[serde(default)]
    pub kernel: Kernel,
    /// Artificial viscosity coefficient of Eq. 21 (with c_s = sqrt(E / rho0)).
    #[serde(default = "default::alpha")]
    pub alpha: f64,
    /// The solid's factor in Eq. 24: dt_s = cfl h / c_s.
    #[serde(default = "default::cfl_solid")]
    pub cfl: f64,
    /// The reference kernel gradient of Eq. 14 and 19: `plain` (the paper's), `bonet_lok` (option: corrected to be exact for linear fields) or `quadratic` (option: a quadratic moving-least-squares fit, exact for bending at the free surfaces; needs 3 particle rows).
    #[serde(default)]
    pub gradient: SolidGradient,
    /// Clamp by mirror ghosts (option): clamped particles take minus the
    /// displacement of their image across the clamp face.
    #[serde(default)]
    pub mirror_clamp: bool,
    /// Interface force at the body's corners (option; Eq. 23 leaves them out).
    #[serde(default)]
    pub interface_corners: bool,
    /// Hourglass control coefficient (option, Ganzenmueller 2015; 0: off).
    #[serde(default)]
    pub hourglass: f64,
    /// The solid's constitutive law.
    #[serde(default)]
    pub stress_model: StressModel,
    /// Velocity-proportional damping coefficient (option; 0: off).
    #[serde(default)]
    pub damping: f64,
    pub bodies: Vec<Body>,
    /// Regions (rectangles, circles, polygons) whose particles are held fixed.
    #[serde(default)]
    pub clamps: Vec<Region>,
    /// Loads on the bodies.
    #[serde(default)]
    pub loads: Vec<Load>,
    /// Initial velocity of a clamped plate in its bending mode (Eq. 25-26).
    pub initial_velocity: Option<PlateMode>,
}

#[derive(Debug, Clone, Deserialize, JsonSchema)]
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
    #[serde(default = "default::fluid_substeps")]
    pub fluid_substeps: u32,
    /// The force the fluid puts on the solid's interface.
    #[serde(default)]
    pub interface_force: InterfaceForce,
    /// Count fluid particles inside the solid instead of stopping the run.
    #[serde(default)]
    pub penetration_warn_only: bool,
    /// How a coupling step is solved: "explicit", the paper's staggered step (one exchange), or "implicit" (option), sub-iterated until the interface converges.
    #[serde(default)]
    pub scheme: CouplingKind,
    /// The implicit scheme's sub-iteration (only with scheme = "implicit").
    pub implicit: Option<Implicit>,
}

/// The interface force: one table, its kind and its settings.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InterfaceForce {
    /// `pressure`: Eq. 22, p Delta s n from the dummies' pressure (the paper's); `momentum_conserving` (option): the reaction of the fluid's own pair forces on the dummies.
    #[serde(default)]
    pub kind: InterfaceForceKind,
    /// How the solid's acceleration a_s enters the dummies' pressure (Eq. 8): `whole` (the paper's), `normal` (option, with kind pressure: its part along each interface particle's normal, (a_s . n) n, in Eq. 22's pressure) or `none` (option: left out).
    #[serde(default)]
    pub solid_acceleration: SolidAcceleration,
    /// false: Eq. 22 with max(p, 0), no suction on the structure (option; true: the paper's).
    #[serde(default = "default::yes")]
    pub suction: bool,
}

impl Default for InterfaceForce {
    fn default() -> Self {
        InterfaceForce { kind: InterfaceForceKind::default(), solid_acceleration: SolidAcceleration::default(), suction: true }
    }
}

/// What force the fluid puts on the solid.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum InterfaceForceKind {
    /// Eq. 22: p Delta s n, the paper's.
    #[default]
    Pressure,
    /// The reaction of the fluid's pair forces on the coupling dummies.
    MomentumConserving,
}

/// How the solid's acceleration enters the dummies' pressure (Eq. 8).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SolidAcceleration {
    /// a_s whole: the paper's.
    #[default]
    Whole,
    /// Its normal part (a_s . n) n in Eq. 22's pressure.
    Normal,
    /// Left out of Eq. 8.
    None,
}

/// A case without a `[coupling]` section gets the paper's coupling.
impl Default for Coupling {
    fn default() -> Self {
        Coupling {
            subcycle: false,
            fluid_substeps: default::fluid_substeps(),
            interface_force: InterfaceForce::default(),
            penetration_warn_only: false,
            scheme: CouplingKind::Explicit,
            implicit: None,
        }
    }
}

impl Coupling {
    /// The implicit scheme's settings, if the case runs it.
    pub fn implicit(&self) -> Option<Implicit> {
        (self.scheme == CouplingKind::Implicit).then(|| self.implicit.clone().unwrap_or_default())
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CouplingKind {
    /// The paper's section 4: the fluid with the solid's step-n particles, then the solid with the fluid's loads.
    #[default]
    Explicit,
    /// Each step taken again from its start (both solvers' `Take`) until the solid's coupling particles and the fluid's loads change by less than the tolerance.
    Implicit,
}

/// How the implicit scheme turns the solid's answer into the next take's kinematics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum Acceleration {
    /// Interface quasi-Newton with an inverse Jacobian from least squares (Degroote et al. 2009), columns reused over past steps.
    #[default]
    IqnIls,
    /// Aitken's dynamic under-relaxation.
    Aitken,
}

#[derive(Debug, Clone, Deserialize, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Implicit {
    #[serde(default)]
    pub acceleration: Acceleration,
    /// Converged when the take changed the coupling particles' displacement and velocity by at most this fraction of the largest each has been in the run, and the fluid's forces by at most this fraction of their size.
    #[serde(default = "default::implicit_tolerance")]
    pub tolerance: f64,
    /// Takes of a step at most; a step not converged by then is accepted and counted.
    #[serde(default = "default::implicit_max_iterations")]
    pub max_iterations: u32,
    /// The under-relaxation of the first take's correction (and Aitken's start in each step).
    #[serde(default = "default::implicit_relaxation")]
    pub initial_relaxation: f64,
    /// IQN-ILS: the past steps whose iterations stay in the least-squares model.
    #[serde(default = "default::implicit_reuse_steps")]
    pub reuse_steps: u32,
}

impl Default for Implicit {
    fn default() -> Self {
        Implicit {
            acceleration: Acceleration::IqnIls,
            tolerance: default::implicit_tolerance(),
            max_iterations: default::implicit_max_iterations(),
            initial_relaxation: default::implicit_relaxation(),
            reuse_steps: default::implicit_reuse_steps(),
        }
    }
}

#[derive(Debug, Clone, Default, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct External {
    /// Another fluid solver in place of the built-in one.
    pub fluid: Option<ExternalSolver>,
    /// Another solid solver in place of the built-in one.
    pub solid: Option<ExternalSolver>,
}

/// An alternative solver: a command to launch (it must print `LISTENING host:port`
/// on stdout, like the built-in servers) or the address of a running one.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExternalSolver {
    /// Program and arguments to launch; it must print `LISTENING host:port`. A case file that has one runs it: trust it like a script.
    pub command: Option<Vec<String>>,
    /// host:port of a solver already running.
    pub address: Option<String>,
    /// With `address`: the CA certificate (PEM file, relative to the case's directory) that signed the solver's TLS certificate; the connection is then TLS.
    pub ca: Option<String>,
    /// With `ca`: the name the solver's certificate was issued for (default: the address's host).
    pub domain: Option<String>,
    /// The name messages give the solver (default: the launched program's, after an interpreter such as python3; for an address, "solid solver at ADDR").
    pub name: Option<String>,
    /// With `address`: send the solver Shutdown at the end of the run (default: leave it serving, for the next run).
    #[serde(default)]
    pub shutdown: bool,
}

/// Each default of a key, in one place (the paper's from `cosim_proto::paper`).
pub(crate) mod default {
    use cosim_proto::paper;
    pub fn preset() -> super::super::Preset {
        super::super::Preset::Paper
    }
    pub fn yes() -> bool {
        true
    }
    pub fn log_every() -> u64 {
        1
    }
    pub fn rpc_timeout() -> f64 {
        600.0
    }
    pub fn h_factor() -> f64 {
        paper::H_FACTOR
    }
    pub fn rho_water() -> f64 {
        paper::RHO_WATER
    }
    pub fn sound_speed_factor() -> f64 {
        paper::SOUND_SPEED_FACTOR
    }
    pub fn alpha() -> f64 {
        paper::ALPHA
    }
    pub fn gamma() -> f64 {
        paper::GAMMA
    }
    pub fn cfl_fluid() -> f64 {
        paper::CFL_FLUID
    }
    pub fn cfl_solid() -> f64 {
        paper::CFL_SOLID
    }
    /// kL of a clamped-free beam's first mode.
    pub fn first_mode_kl() -> f64 {
        1.875
    }
    /// The paper's coupling: one exchange per fluid step.
    pub fn implicit_tolerance() -> f64 {
        1e-3
    }
    pub fn implicit_max_iterations() -> u32 {
        20
    }
    pub fn implicit_relaxation() -> f64 {
        0.5
    }
    pub fn implicit_reuse_steps() -> u32 {
        8
    }
    pub fn fluid_substeps() -> u32 {
        1
    }
    pub fn value_column() -> usize {
        1
    }
    pub fn unit_scale() -> f64 {
        1.0
    }
}
