//! A case's probes: what each measures, where, with which solver, and the
//! curves and targets it is compared with.
//!
//! A new probe kind is a variant of `ProbeKind` (its row in the table there:
//! name, solver, unit, contract value), the contract's `ProbeKind` in
//! `proto/cosim.proto`, and its evaluation in the solver that answers it
//! (`FluidSolver::probe` in `fluid-server/src/solver/observe.rs`,
//! `SolidSolver::probe` in `solid-server/src/solver.rs`).

use cosim_proto as pb;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Whitespace-separated file; `#` lines are comments. Relative to the case file.
    pub file: String,
    /// Column of the value (0 = time).
    #[serde(default = "crate::case::schema::default::value_column")]
    pub column: usize,
    /// Reference time = file time * time_scale.
    #[serde(default = "crate::case::schema::default::unit_scale")]
    pub time_scale: f64,
    /// Reference value = file value * value_scale.
    #[serde(default = "crate::case::schema::default::unit_scale")]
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

// A new kind is a variant here (its solver, unit and contract enum in the
// table below) and its evaluation in the solver that answers it.
/// What a probe measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ProbeKind {
    /// Height of the free surface above the probe's x (x, y in 3-D), m: a
    /// wave gauge standing at the probe's height (y in 2-D, z in 3-D; the
    /// floor), which it reads when dry.
    SurfaceElevation,
    /// Fluid pressure at the point (kernel interpolation), Pa.
    Pressure,
    /// The largest x of any fluid particle (a surge front), m.
    FrontX,
    /// Horizontal displacement of the solid particle nearest the point, m.
    DisplacementX,
    /// Vertical displacement (2-D) or displacement along y (3-D) of the solid particle nearest the point, m.
    DisplacementY,
    /// Displacement along z of the solid particle nearest the point (3-D), m.
    DisplacementZ,
    /// Cauchy stress sigma_yy of the solid particle nearest the point, Pa.
    StressYy,
    /// Von Mises stress of the solid particle nearest the point, Pa.
    VonMises,
    /// Total fluid load along x on the body nearest the point, N/m.
    FluidForceX,
    /// Total fluid load along y on the body nearest the point, N/m (N in 3-D).
    FluidForceY,
    /// Total fluid load along z on the body nearest the point (3-D), N.
    FluidForceZ,
    /// Moment about (x, y) of the fluid load on the body nearest that point, N m/m.
    FluidMoment,
    /// Smallest stretch |x_j - x_i| / |X_j - X_i| of the lattice-neighbour
    /// pairs of the body nearest the point (clumping, hourglass modes).
    PairStretchMin,
    /// Largest stretch of those pairs.
    PairStretchMax,
}

impl ProbeKind {
    /// (kind, its name in case files, the solver that answers it, unit, contract enum).
    pub(crate) const TABLE: [(ProbeKind, &'static str, Side, &'static str, pb::ProbeKind); 14] = [
        (ProbeKind::SurfaceElevation, "surface_elevation", Side::Fluid, "m", pb::ProbeKind::ProbeSurfaceElevation),
        (ProbeKind::Pressure, "pressure", Side::Fluid, "Pa", pb::ProbeKind::ProbePressure),
        (ProbeKind::FrontX, "front_x", Side::Fluid, "m", pb::ProbeKind::ProbeFrontX),
        (ProbeKind::DisplacementX, "displacement_x", Side::Solid, "m", pb::ProbeKind::ProbeDisplacementX),
        (ProbeKind::DisplacementY, "displacement_y", Side::Solid, "m", pb::ProbeKind::ProbeDisplacementY),
        (ProbeKind::DisplacementZ, "displacement_z", Side::Solid, "m", pb::ProbeKind::ProbeDisplacementZ),
        (ProbeKind::StressYy, "stress_yy", Side::Solid, "Pa", pb::ProbeKind::ProbeStressYy),
        (ProbeKind::VonMises, "von_mises", Side::Solid, "Pa", pb::ProbeKind::ProbeVonMises),
        (ProbeKind::FluidForceX, "fluid_force_x", Side::Solid, "N/m", pb::ProbeKind::ProbeFluidForceX),
        (ProbeKind::FluidForceY, "fluid_force_y", Side::Solid, "N/m", pb::ProbeKind::ProbeFluidForceY),
        (ProbeKind::FluidForceZ, "fluid_force_z", Side::Solid, "N", pb::ProbeKind::ProbeFluidForceZ),
        (ProbeKind::FluidMoment, "fluid_moment", Side::Solid, "N m/m", pb::ProbeKind::ProbeFluidMoment),
        (ProbeKind::PairStretchMin, "pair_stretch_min", Side::Solid, "-", pb::ProbeKind::ProbePairStretchMin),
        (ProbeKind::PairStretchMax, "pair_stretch_max", Side::Solid, "-", pb::ProbeKind::ProbePairStretchMax),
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

#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProbeSpec {
    /// Heads the probe's CSV column and names its plot, NAME_PROBE.png.
    pub name: String,
    pub kind: ProbeKind,
    /// x of the probe point (for a fluid force or moment: of the moment's centre).
    #[serde(default)]
    pub x: f64,
    /// y of the probe point.
    #[serde(default)]
    pub y: f64,
    /// z of the probe point (3-D).
    #[serde(default)]
    pub z: f64,
    /// Read the field at the point itself by a linear moving-least-squares
    /// fit over the particles within the kernel's support, exact for a
    /// linear field: for the solid's displacement and stress at the material
    /// point (reference coordinates, on a surface or between rows, at any
    /// spacing); for the fluid's pressure from the fluid particles (next to
    /// a wall extrapolated from the fluid side, the dummies left out).
    /// false: the nearest particle (solid), the Shepard average (pressure).
    #[serde(default)]
    pub interpolate: bool,
    /// Subtracted from the solver's value (e.g. the still-water level for an elevation).
    #[serde(default)]
    pub offset: f64,
    /// The written value is (raw - offset) * scale.
    #[serde(default = "crate::case::schema::default::unit_scale")]
    pub scale: f64,
    /// What the written value is, with its unit, for the CSV header and the
    /// plot's axis (e.g. "Z = x / a [-]"); needed when scale is not 1.
    pub label: Option<String>,
    /// The plot's and the comparisons' time is t * time_scale (the CSV keeps t in s).
    #[serde(default = "crate::case::schema::default::unit_scale")]
    pub time_scale: f64,
    /// The plot's time axis, with its unit (e.g. "T = t sqrt(2 g / a) [-]"); needed when time_scale is not 1.
    pub time_label: Option<String>,
    /// Curves to compare with (digitized experiments, published solutions).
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
    /// What the written value is, with its unit: the `label`, or the kind
    /// (less its offset) in the kind's unit.
    pub fn quantity(&self) -> String {
        match &self.label {
            Some(l) => l.clone(),
            None if self.offset != 0.0 => format!("{} - {} [{}]", self.kind.name(), self.offset, self.kind.unit()),
            None => format!("{} [{}]", self.kind.name(), self.kind.unit()),
        }
    }
    /// The plot's time axis.
    pub fn time_quantity(&self) -> String {
        self.time_label.clone().unwrap_or_else(|| "t [s]".into())
    }
    /// The CSV column header: name, quantity, place and unit, with no comma
    /// (validation keeps commas and quotes out of names and labels), so that
    /// any CSV reader splits it as the data.
    pub fn header(&self) -> String {
        // (A 2-D probe's z is 0, as validation holds it: its header is as it was.)
        let z = if self.z != 0.0 { format!(" z={}", self.z) } else { String::new() };
        format!("{}: {} at x={} y={}{z}", self.name, self.quantity(), self.x, self.y)
    }
}
