//! The case file's schema: what each key is, and its default. Closed sets of
//! choices are enums (serde names a bad value and lists the valid ones); the
//! paper's numbers come from `cosim_proto::paper`, named once there.
//! `docs` of each key: the field's comment.

use cosim_proto as pb;
use serde::Deserialize;

/// [x0, y0, x1, y1], m.
pub type R4 = [f64; 4];

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: Option<String>,
    pub description: Option<String>,
    #[serde(default = "default::gravity")]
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

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    pub end_time: f64,
    /// Probes are sampled every `probe_interval` s, VTK written every `output_interval` s.
    pub output_interval: f64,
    pub probe_interval: Option<f64>,
    #[serde(default = "default::yes")]
    pub vtk: bool,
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
    #[serde(default)]
    pub log_compression: LogCompression,
}

/// How the `.vtu` files hold their numbers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VtkFormat {
    /// Raw little-endian bytes appended after the XML (VTK's "appended raw"):
    /// exact, about three quarters of the ASCII size, and fast to write and to read.
    #[default]
    Binary,
    /// Decimal text (shortest round-trip form, so also exact), readable by eye.
    Ascii,
}

/// The MCAP log's chunk compression. lz4 takes about 3.5 times less CPU to
/// write than zstd for files about 13 % larger; the writer's CPU time comes
/// from the cores the solvers share.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LogCompression {
    #[default]
    Lz4,
    Zstd,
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

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tank {
    #[serde(default)]
    pub origin: [f64; 2],
    pub width: f64,
    pub height: f64,
    /// Wall particle layers (default: the fluid's own count to fill its kernel support).
    pub layers: Option<usize>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    pub amplitude: f64,
    pub period: f64,
    #[serde(default)]
    pub axis: Axis,
}

/// The axis a prescribed motion moves along: 0 (x) or 1 (y) in a case file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(try_from = "u32")]
pub enum Axis {
    #[default]
    X,
    Y,
}

impl TryFrom<u32> for Axis {
    type Error = String;
    fn try_from(a: u32) -> Result<Self, String> {
        match a {
            0 => Ok(Axis::X),
            1 => Ok(Axis::Y),
            _ => Err(format!("must be 0 (x) or 1 (y), got {a}")),
        }
    }
}

/// The SPH smoothing kernel (fluid section 2.2, solid section 3).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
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
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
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
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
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

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    pub dp: f64,
    #[serde(default = "default::h_factor")]
    pub h_factor: f64,
    #[serde(default = "default::rho_water")]
    pub rho0: f64,
    /// H of c_f = 10 sqrt(g H): the largest fluid depth.
    pub depth: f64,
    #[serde(default = "default::sound_speed_factor")]
    pub sound_speed_factor: f64,
    #[serde(default = "default::alpha")]
    pub alpha: f64,
    #[serde(default = "default::gamma")]
    pub gamma: f64,
    #[serde(default)]
    pub eos: Eos,
    #[serde(default)]
    pub kernel: Kernel,
    #[serde(default)]
    pub pair_sweep: PairSweep,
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
    #[serde(default = "default::cfl_fluid")]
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
    #[serde(default = "default::first_mode_kl")]
    pub kl: f64,
    pub v_tip: f64,
}

/// The solid's constitutive law (section 3).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StressModel {
    /// Hooke on the Euler-Almansi strain: the paper's.
    #[default]
    Paper,
    /// St Venant-Kirchhoff.
    Svk,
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

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solid {
    pub dp: f64,
    #[serde(default = "default::h_factor")]
    pub h_factor: f64,
    #[serde(default)]
    pub kernel: Kernel,
    #[serde(default = "default::alpha")]
    pub alpha: f64,
    #[serde(default = "default::cfl_solid")]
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
    #[serde(default)]
    pub stress_model: StressModel,
    #[serde(default)]
    pub damping: f64,
    pub bodies: Vec<Body>,
    #[serde(default)]
    pub clamps: Vec<R4>,
    #[serde(default)]
    pub loads: Vec<Load>,
    pub initial_velocity: Option<PlateMode>,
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
    #[serde(default = "default::fluid_substeps")]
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

/// A case without a `[coupling]` section gets the paper's coupling.
impl Default for Coupling {
    fn default() -> Self {
        Coupling { subcycle: false, fluid_substeps: default::fluid_substeps(), momentum_conserving: false, ignore_solid_acceleration: false, no_suction: false, penetration_warn_only: false }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Whitespace-separated file; `#` lines are comments. Relative to the case file.
    pub file: String,
    /// Column of the value (0 = time).
    #[serde(default = "default::value_column")]
    pub column: usize,
    /// Reference time = file time * time_scale; value = file value * value_scale.
    #[serde(default = "default::unit_scale")]
    pub time_scale: f64,
    #[serde(default = "default::unit_scale")]
    pub value_scale: f64,
    /// Label in plots.
    pub label: Option<String>,
}

/// Which solver answers a probe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Fluid,
    Solid,
}

/// What a probe measures. A new kind is a variant here (its solver, unit and
/// contract enum below) and its evaluation in the solver that answers it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProbeKind {
    SurfaceElevation,
    Pressure,
    FrontX,
    DisplacementX,
    DisplacementY,
    StressYy,
    VonMises,
    FluidForceX,
    FluidForceY,
    FluidMoment,
}

impl ProbeKind {
    /// (kind, its name in case files, the solver that answers it, unit, contract enum).
    pub(crate) const TABLE: [(ProbeKind, &'static str, Side, &'static str, pb::ProbeKind); 10] = [
        (ProbeKind::SurfaceElevation, "surface_elevation", Side::Fluid, "m", pb::ProbeKind::ProbeSurfaceElevation),
        (ProbeKind::Pressure, "pressure", Side::Fluid, "Pa", pb::ProbeKind::ProbePressure),
        (ProbeKind::FrontX, "front_x", Side::Fluid, "m", pb::ProbeKind::ProbeFrontX),
        (ProbeKind::DisplacementX, "displacement_x", Side::Solid, "m", pb::ProbeKind::ProbeDisplacementX),
        (ProbeKind::DisplacementY, "displacement_y", Side::Solid, "m", pb::ProbeKind::ProbeDisplacementY),
        (ProbeKind::StressYy, "stress_yy", Side::Solid, "Pa", pb::ProbeKind::ProbeStressYy),
        (ProbeKind::VonMises, "von_mises", Side::Solid, "Pa", pb::ProbeKind::ProbeVonMises),
        (ProbeKind::FluidForceX, "fluid_force_x", Side::Solid, "N/m", pb::ProbeKind::ProbeFluidForceX),
        (ProbeKind::FluidForceY, "fluid_force_y", Side::Solid, "N/m", pb::ProbeKind::ProbeFluidForceY),
        (ProbeKind::FluidMoment, "fluid_moment", Side::Solid, "N m/m", pb::ProbeKind::ProbeFluidMoment),
    ];

    fn row(self) -> &'static (ProbeKind, &'static str, Side, &'static str, pb::ProbeKind) {
        Self::TABLE.iter().find(|r| r.0 == self).expect("every kind is in the table")
    }
    pub fn name(self) -> &'static str {
        self.row().1
    }
    pub fn side(self) -> Side {
        self.row().2
    }
    pub fn unit(self) -> &'static str {
        self.row().3
    }
    pub fn pb(self) -> pb::ProbeKind {
        self.row().4
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSpec {
    pub name: String,
    pub kind: ProbeKind,
    #[serde(default)]
    pub x: f64,
    #[serde(default)]
    pub y: f64,
    /// Subtracted from the solver's value (e.g. the still-water level for an elevation).
    #[serde(default)]
    pub offset: f64,
    /// The written value is (raw - offset) * scale.
    #[serde(default = "default::unit_scale")]
    pub scale: f64,
    /// Time axis of the CSV/plot column is t * time_scale.
    #[serde(default = "default::unit_scale")]
    pub time_scale: f64,
    #[serde(default)]
    pub reference: Vec<Reference>,
    /// Analytical value the probe should settle to (the error is the
    /// relative difference of the mean over the last quarter of the run).
    pub expect: Option<f64>,
    /// Analytical period of the probe's oscillation, in the probe's time units
    /// (measured from upward zero crossings).
    pub expect_period: Option<f64>,
    /// Analytical amplitude (largest |value|).
    pub expect_amplitude: Option<f64>,
    /// With two or more references: the tolerance of their band, in the
    /// probe's unit. The run counts the first reference's times, up to the
    /// peak of the references' mean, at which ours lies within
    /// [min - band, max + band] of them (`sinks::compare::band`).
    pub band: Option<f64>,
}

impl ProbeSpec {
    /// The CSV column header: name, kind, place and unit.
    pub fn header(&self) -> String {
        format!("{} {} at ({},{}) [{}]", self.name, self.kind.name(), self.x, self.y, self.kind.unit())
    }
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

/// Each default of a key, in one place (the paper's from `cosim_proto::paper`).
mod default {
    use cosim_proto::paper;
    pub fn gravity() -> [f64; 2] {
        [0.0, paper::GRAVITY_Y]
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
