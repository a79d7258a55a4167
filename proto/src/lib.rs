//! The `cosim.v1` wire contract: generated messages and services, the encoded
//! FileDescriptorSet (for reflection and the MCAP schema), and small helpers.

pub mod v1 {
    tonic::include_proto!("cosim.v1");
}

pub use v1::*;

pub mod solver;
pub use solver::{check_advance, past_deadline, Advancing, Checkpointed, Solid, Solver, Substepping};

/// The Foxglove schemas (vendored, `vendor/foxglove`) of the log's view topic.
pub mod foxglove {
    tonic::include_proto!("foxglove");
}

/// Encoded FileDescriptorSet of `foxglove.PointCloud` and its imports.
pub const FOXGLOVE_POINTCLOUD_DESCRIPTOR_SET: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/foxglove_pointcloud_descriptor.bin"));

/// Encoded `google.protobuf.FileDescriptorSet` of `cosim.proto`.
pub const FILE_DESCRIPTOR_SET: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/cosim_descriptor.bin"));

/// Contract version spoken by this build (major * 100 + minor).
pub const CONTRACT_VERSION: u32 = ContractVersion::Current as u32;

/// Largest message either side accepts (snapshots of a million particles).
pub const MAX_MESSAGE_BYTES: usize = 512 * 1024 * 1024;

/// Why a solver library refuses a call. Its server answers each with a
/// status (`cosim_serve::status`): Config and Request
/// INVALID_ARGUMENT, Deadline DEADLINE_EXCEEDED, State and Unsupported
/// FAILED_PRECONDITION.
#[derive(Debug, thiserror::Error)]
pub enum SolverError {
    #[error("invalid configuration: {0}")]
    Config(String),
    #[error("invalid request: {0}")]
    Request(String),
    /// The call's deadline passed between substeps: the step is abandoned
    /// half done, and the solver takes no further one.
    #[error("{0}")]
    Deadline(String),
    /// A state RestoreState cannot take (another format or configuration).
    #[error("{0}")]
    State(String),
    /// A contract version the solver does not speak.
    #[error("{0}")]
    Unsupported(String),
}

/// Retakes (contract 2.1, `Take`): a solver that keeps its whole state at a
/// step's start in memory and goes back to it, so the implicit coupling can
/// take a step again from other partner data. Both are copies into buffers
/// kept between steps (no allocation once the first step has sized them).
pub trait Retake {
    /// Keeps the state as it is now, replacing what was kept before.
    fn keep(&mut self);
    /// Puts the kept state back; false when nothing is kept.
    fn rewind(&mut self) -> bool;

    /// What an Advance's `take` asks before it advances.
    fn take(&mut self, take: i32) -> Result<(), SolverError> {
        match Take::try_from(take) {
            Ok(Take::Final) => Ok(()),
            Ok(Take::Tentative) => {
                self.keep();
                Ok(())
            }
            Ok(Take::Retake) if self.rewind() => Ok(()),
            Ok(Take::Retake) => Err(SolverError::State("TAKE_RETAKE: no tentative step to go back to (no TAKE_TENTATIVE since Configure)".into())),
            Err(_) => Err(SolverError::Request(format!("take = {take} is not a Take"))),
        }
    }
}

/// `clone_from` of each listed field of `$src` into `$dst`'s: a copy into
/// the buffers `$dst` already has (a `Retake`'s keep and rewind).
#[macro_export]
macro_rules! copy_fields {
    ($dst:expr, $src:expr; $($f:ident),* $(,)?) => { $( $dst.$f.clone_from(&$src.$f); )* };
}

/// `Retake` for `$solver` by copies of the listed fields into and out of
/// `self.kept: Option<$kept>`, `$kept` a `Default` struct of the same
/// fields: the whole state an Advance changes. A solver generic over its
/// dimension: `retake_by_copy!(const D; Solver<D>; ...)`.
#[macro_export]
macro_rules! retake_by_copy {
    ($solver:ty; $($f:ident),* $(,)?) => {
        $crate::retake_by_copy!(@impl [] $solver; $($f),*);
    };
    (const $d:ident; $solver:ty; $($f:ident),* $(,)?) => {
        $crate::retake_by_copy!(@impl [const $d: usize] $solver; $($f),*);
    };
    (@impl [$($g:tt)*] $solver:ty; $($f:ident),*) => {
        impl<$($g)*> $crate::Retake for $solver {
            fn keep(&mut self) {
                let mut k = self.kept.take().unwrap_or_default();
                $crate::copy_fields!(k, self; $($f),*);
                self.kept = Some(k);
            }

            fn rewind(&mut self) -> bool {
                let Some(k) = self.kept.take() else { return false };
                $crate::copy_fields!(self, k; $($f),*);
                self.kept = Some(k);
                true
            }
        }
    };
}

/// When an Advance in progress must stop between two substeps: its call's
/// deadline has passed, or its caller has gone (the call or its stream
/// cancelled: the server sets `cancelled`), so that neither a huge dt nor a
/// client that hangs up can hold a solver past its caller.
#[derive(Clone, Debug, Default)]
pub struct StopWhen {
    pub deadline: Option<std::time::Instant>,
    pub cancelled: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
}

/// The deadline a gRPC call carries in its `grpc-timeout` header ("100m",
/// "30S": an integer of at most 8 digits and a unit H, M, S, m, u or n).
pub fn grpc_deadline(header: Option<&str>) -> Option<std::time::Instant> {
    let h = header?;
    let (n, unit) = h.split_at(h.len().checked_sub(1)?);
    let n: u64 = n.parse().ok().filter(|_| n.len() <= 8)?;
    let d = match unit {
        "H" => std::time::Duration::from_secs(n * 3600),
        "M" => std::time::Duration::from_secs(n * 60),
        "S" => std::time::Duration::from_secs(n),
        "m" => std::time::Duration::from_millis(n),
        "u" => std::time::Duration::from_micros(n),
        "n" => std::time::Duration::from_nanos(n),
        _ => return None,
    };
    std::time::Instant::now().checked_add(d)
}

impl SolidDescription {
    /// A 2-D solid's description that serves the three stress models in
    /// plane stress and in plane strain, with its `options` and probe kinds.
    pub fn every_model(name: &str, version: &str, method: &str, options: &[&str], probe_kinds: impl IntoIterator<Item = ProbeKind>) -> Self {
        SolidDescription {
            name: name.into(),
            version: version.into(),
            method: method.into(),
            options: options.iter().map(|o| o.to_string()).collect(),
            probe_kinds: probe_kinds.into_iter().map(|k| k as i32).collect(),
            stress_models: [StressModel::PaperHookeAlmansi, StressModel::StVenantKirchhoff, StressModel::NeoHookean].map(|m| m as i32).to_vec(),
            plane_stress: true,
            plane_strain: true,
            dimensions: vec![2],
        }
    }
}

impl ProbeKind {
    /// The kinds a solid solver answers.
    pub const SOLID: [ProbeKind; 7] = [
        ProbeKind::ProbeDisplacementX,
        ProbeKind::ProbeDisplacementY,
        ProbeKind::ProbeStressYy,
        ProbeKind::ProbeVonMises,
        ProbeKind::ProbeFluidForceX,
        ProbeKind::ProbeFluidForceY,
        ProbeKind::ProbeFluidMoment,
    ];
    /// The kinds a fluid solver answers.
    pub const FLUID: [ProbeKind; 3] = [ProbeKind::ProbeSurfaceElevation, ProbeKind::ProbePressure, ProbeKind::ProbeFrontX];

    /// Configure's check of a probe's kind against the kinds a solver
    /// answers (`kinds`): an unknown or another solver's kind would read NaN.
    pub fn answered(kind: i32, kinds: &[ProbeKind], k: usize) -> Result<(), String> {
        match ProbeKind::try_from(kind) {
            Ok(p) if kinds.contains(&p) => Ok(()),
            Ok(p) => Err(format!("probes[{k}]: {} is not a kind this solver answers ({})", p.as_str_name(), kinds.iter().map(|k| k.as_str_name()).collect::<Vec<_>>().join(", "))),
            Err(_) => Err(format!("probes[{k}]: unknown probe kind {kind}")),
        }
    }
    /// The lattice-pair stretches (2.1), which the TLSPH solid answers.
    pub const PAIR_STRETCH: [ProbeKind; 2] = [ProbeKind::ProbePairStretchMin, ProbeKind::ProbePairStretchMax];
    /// The 3-D solid's own kind (3.2).
    pub const SOLID_3D: [ProbeKind; 2] = [ProbeKind::ProbeDisplacementZ, ProbeKind::ProbeFluidForceZ];
}

impl SolidKinematics {
    /// Number of coupling particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Checks array lengths agree, indices are in range and every value is finite.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.x.len();
        for (name, a) in [("y", &self.y), ("vx", &self.vx), ("vy", &self.vy), ("volume", &self.volume)] {
            if a.len() != n {
                return Err(format!("SolidKinematics.{name} has {} entries, x has {n}", a.len()));
            }
        }
        // Both accelerations, or neither (SolidConfig.omit_acceleration).
        if !(self.ax.is_empty() && self.ay.is_empty()) {
            for (name, a) in [("ax", &self.ax), ("ay", &self.ay)] {
                if a.len() != n {
                    return Err(format!("SolidKinematics.{name} has {} entries, x has {n} (send both accelerations or neither)", a.len()));
                }
            }
        }
        let k = self.interface_index.len();
        for (name, a) in [("normal_x", &self.normal_x), ("normal_y", &self.normal_y), ("segment_length", &self.segment_length)] {
            if a.len() != k {
                return Err(format!("SolidKinematics.{name} has {} entries, interface_index has {k}", a.len()));
            }
        }
        if let Some(&i) = self.interface_index.iter().find(|&&i| i as usize >= n) {
            return Err(format!("SolidKinematics.interface_index {i} out of range (n = {n})"));
        }
        if let Some(&i) = self.corner_index.iter().find(|&&i| i as usize >= n) {
            return Err(format!("SolidKinematics.corner_index {i} out of range (n = {n})"));
        }
        for (name, a) in [
            ("x", &self.x),
            ("y", &self.y),
            ("vx", &self.vx),
            ("vy", &self.vy),
            ("ax", &self.ax),
            ("ay", &self.ay),
            ("volume", &self.volume),
            ("normal_x", &self.normal_x),
            ("normal_y", &self.normal_y),
            ("segment_length", &self.segment_length),
        ] {
            if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                return Err(format!("SolidKinematics.{name}[{i}] is not finite"));
            }
        }
        Ok(())
    }
}

impl FluidLoads {
    pub fn validate(&self, n: usize) -> Result<(), String> {
        for (name, a) in [("pressure", &self.pressure), ("force_x", &self.force_x), ("force_y", &self.force_y)] {
            if a.len() != n {
                return Err(format!("FluidLoads.{name} has {} entries, expected {n} (coupling particles)", a.len()));
            }
            if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                return Err(format!("FluidLoads.{name}[{i}] is not finite"));
            }
        }
        Ok(())
    }
}

/// The paper's scheme, its numbers named once: the case files' defaults
/// (`cosim` case schema) and the solvers' paper configurations below take
/// them from here.
pub mod paper {
    /// Smoothing length h = 1.33 dp (section 5).
    pub const H_FACTOR: f64 = 1.33;
    /// Artificial viscosity alpha of Eq. 6 (fluid) and Eq. 17 (solid).
    pub const ALPHA: f64 = 0.1;
    /// Tait exponent gamma of Eq. 3.
    pub const GAMMA: f64 = 7.0;
    /// c_f = 10 sqrt(g H) (section 2.1).
    pub const SOUND_SPEED_FACTOR: f64 = 10.0;
    /// Water's reference density, kg/m^3.
    pub const RHO_WATER: f64 = 1000.0;
    /// Gravity, m/s^2, along -y.
    pub const GRAVITY_Y: f64 = -9.8;
    /// Courant numbers of Eq. 24: dt_f = 0.25 h / c_f, dt_s = 0.8 h / c_s.
    pub const CFL_FLUID: f64 = 0.25;
    pub const CFL_SOLID: f64 = 0.8;
}

impl FluidConfig {
    /// The paper's fluid scheme at spacing dp for water `depth` deep
    /// (Gaussian, Eq. 3 with p0 from c_f, Eq. 6, Eq. 24); the caller adds
    /// blocks, walls and the domain.
    pub fn paper(dp: f64, depth: f64) -> Self {
        use paper::*;
        FluidConfig {
            contract_version: CONTRACT_VERSION,
            dp,
            h_factor: H_FACTOR,
            rho0: RHO_WATER,
            gravity_y: GRAVITY_Y,
            depth,
            sound_speed_factor: SOUND_SPEED_FACTOR,
            alpha: ALPHA,
            gamma: GAMMA,
            cfl: CFL_FLUID,
            ..Default::default()
        }
    }
}

impl SolidConfig {
    /// The paper's solid scheme at spacing dp (Gaussian, Eq. 17, Eq. 24), no
    /// gravity; the caller adds bodies, clamps and the domain.
    pub fn paper(dp: f64) -> Self {
        use paper::*;
        let tlsph = Some(TlsphOptions { h_factor: H_FACTOR, alpha: ALPHA, ..Default::default() });
        SolidConfig { contract_version: CONTRACT_VERSION, dp, cfl: CFL_SOLID, tlsph, ..Default::default() }
    }

    /// The TLSPH options as sent (zeros if absent).
    pub fn tlsph_options(&self) -> TlsphOptions {
        self.tlsph.unwrap_or_default()
    }

    /// The TLSPH options, set (to zeros) if absent.
    pub fn tlsph_mut(&mut self) -> &mut TlsphOptions {
        self.tlsph.get_or_insert_with(Default::default)
    }
}

impl FluidConfig {
    /// Each bounded number of the configuration, its name and its range
    /// (`bounds`): what the built-in fluid takes, and `cosim check` holds
    /// the case keys of the same names to.
    pub fn ranges(&self) -> [(&'static str, f64, bounds::Range); 9] {
        use bounds::*;
        [
            ("jitter", self.jitter, JITTER),
            ("h_factor", self.h_factor, H_FACTOR),
            ("rho0", self.rho0, DENSITY),
            ("depth", self.depth, DEPTH),
            ("sound_speed_factor", self.sound_speed_factor, SOUND_SPEED_FACTOR),
            ("alpha", self.alpha, ALPHA),
            ("gamma", self.gamma, GAMMA),
            ("density_diffusion", self.density_diffusion, DENSITY_DIFFUSION),
            ("cfl", self.cfl, CFL),
        ]
    }
}

impl SolidConfig {
    /// As `FluidConfig::ranges`, for the solid.
    pub fn ranges(&self) -> [(&'static str, f64, bounds::Range); 3] {
        use bounds::*;
        [("cfl", self.cfl, CFL), ("damping", self.damping, DAMPING), ("coupling_reach", self.coupling_reach, 0.0..=LENGTH)]
    }
}

impl TlsphOptions {
    /// As `SolidConfig::ranges`, for the TLSPH options.
    pub fn ranges(&self) -> [(&'static str, f64, bounds::Range); 3] {
        use bounds::*;
        [("h_factor", self.h_factor, H_FACTOR), ("alpha", self.alpha, ALPHA), ("hourglass", self.hourglass, HOURGLASS)]
    }
}

/// A 64-bit FNV-1a digest of a message's encoding: `SolverState.config_digest`.
pub fn digest(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

impl StateArrays {
    /// Adds an array of doubles.
    pub fn put(&mut self, name: &str, values: impl IntoIterator<Item = f64>) -> &mut Self {
        self.arrays.push(NamedArray { name: name.into(), values: values.into_iter().collect(), integers: Vec::new() });
        self
    }

    /// Adds an array of integers.
    pub fn put_integers(&mut self, name: &str, integers: impl IntoIterator<Item = u64>) -> &mut Self {
        self.arrays.push(NamedArray { name: name.into(), values: Vec::new(), integers: integers.into_iter().collect() });
        self
    }

    fn named(&self, name: &str) -> Result<&NamedArray, String> {
        self.arrays.iter().find(|a| a.name == name).ok_or_else(|| format!("the state has no array `{name}`"))
    }

    /// The doubles named `name`; `len`: the length they must have.
    pub fn values(&self, name: &str, len: Option<usize>) -> Result<&[f64], String> {
        let v = &self.named(name)?.values;
        match len {
            Some(n) if v.len() != n => Err(format!("the state's `{name}` has {} values, {n} expected", v.len())),
            _ => Ok(v),
        }
    }

    /// The integers named `name`; `len` as for `values`.
    pub fn integers(&self, name: &str, len: Option<usize>) -> Result<&[u64], String> {
        let v = &self.named(name)?.integers;
        match len {
            Some(n) if v.len() != n => Err(format!("the state's `{name}` has {} integers, {n} expected", v.len())),
            _ => Ok(v),
        }
    }

    /// The one double named `name`.
    pub fn scalar(&self, name: &str) -> Result<f64, String> {
        Ok(self.values(name, Some(1))?[0])
    }
}

impl SolverState {
    /// A built-in solver's state: its arrays encoded, with their digest.
    pub fn of_arrays(format: &str, version: u32, t: f64, step: u64, config_digest: u64, arrays: &StateArrays) -> SolverState {
        use prost::Message;
        let data = arrays.encode_to_vec();
        SolverState { format: format.into(), version, t, step, config_digest, data_digest: digest(&data), data }
    }

    /// Checks a state is of `format` at `version`, saved under the
    /// configuration of digest `config`, and decodes its arrays.
    pub fn arrays(&self, format: &str, version: u32, config: u64) -> Result<StateArrays, String> {
        use prost::Message;
        if self.format != format || self.version != version {
            return Err(format!("state of format `{}` version {}; this solver reads `{format}` version {version}", self.format, self.version));
        }
        if self.data_digest != digest(&self.data) {
            return Err(format!("the state's data ({} bytes) do not match its digest: it is damaged", self.data.len()));
        }
        if self.config_digest != config {
            return Err("the state was saved under another configuration (Configure must be sent as for the run that saved it)".into());
        }
        StateArrays::decode(self.data.as_slice()).map_err(|e| format!("the state does not decode: {e}"))
    }
}

/// The ranges the built-in solvers accept in Configure (a value outside is
/// INVALID_ARGUMENT naming the field): physical and generous, and closed so
/// that no value makes a run that never ends or fills the memory (a step
/// factor of 1e-300, a sound speed of 1e300 m/s). `cosim check` holds the
/// case keys that set these fields to the same ranges.
pub mod bounds {
    pub type Range = std::ops::RangeInclusive<f64>;
    /// |g|, m/s^2.
    pub const GRAVITY: f64 = 1e3;
    /// h / dp.
    pub const H_FACTOR: Range = 0.5..=4.0;
    /// rho0 of the fluid and of a solid body, kg/m^3.
    pub const DENSITY: Range = 1e-3..=1e5;
    /// The fluid's reference depth H of c_f = k sqrt(g H), m.
    pub const DEPTH: Range = 1e-6..=1e4;
    /// k of c_f = k sqrt(g H).
    pub const SOUND_SPEED_FACTOR: Range = 1.0..=1e3;
    /// Artificial viscosity alpha (Eq. 6, 17).
    pub const ALPHA: Range = 0.0..=10.0;
    /// Tait's gamma (Eq. 3).
    pub const GAMMA: Range = 1.0..=20.0;
    /// delta-SPH's delta.
    pub const DENSITY_DIFFUSION: Range = 0.0..=1.0;
    /// The step factors of Eq. 24.
    pub const CFL: Range = 1e-3..=2.0;
    /// The fluid lattice's jitter, of dp.
    pub const JITTER: Range = 0.0..=0.25;
    /// The most bodies, clamps, loads, wall shapes or probes a configuration
    /// lists (each is checked and laid one by one: 30 000 bodies kept a
    /// Configure busy for a minute past its deadline).
    pub const MAX_ITEMS: usize = 1000;

    /// `name` lists at most [`MAX_ITEMS`].
    pub fn items(name: &str, n: usize) -> Result<(), String> {
        if n <= MAX_ITEMS {
            Ok(())
        } else {
            Err(format!("{name} lists {n} entries, more than the {MAX_ITEMS} a configuration may have"))
        }
    }
    /// Young's modulus, Pa.
    pub const YOUNGS_MODULUS: Range = 1e-3..=1e13;
    /// The solid's hourglass coefficient.
    pub const HOURGLASS: Range = 0.0..=100.0;
    /// The solid's damping rate, 1/s.
    pub const DAMPING: Range = 0.0..=1e6;
    /// Any coordinate or length, m (a plane-stress thickness, a coupling reach).
    pub const LENGTH: f64 = 1e6;

    /// `v` finite and in `r`, or why not, naming `name`.
    pub fn check(name: &str, v: f64, r: Range) -> Result<(), String> {
        if v.is_finite() && r.contains(&v) {
            Ok(())
        } else {
            Err(format!("{name} must be in [{}, {}], got {}", shown(*r.start()), shown(*r.end()), shown(v)))
        }
    }

    /// A number as a person writes it: 0.25, 1e-300, 1e13.
    pub fn shown(v: f64) -> String {
        if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&v.abs()) {
            format!("{v}")
        } else {
            format!("{v:e}")
        }
    }

    /// `v` finite with |v| <= LENGTH.
    pub fn length(name: &str, v: f64) -> Result<(), String> {
        check(name, v, -LENGTH..=LENGTH)
    }

    /// |(gx, gy)| finite and at most GRAVITY.
    pub fn gravity(gx: f64, gy: f64) -> Result<(), String> {
        let n = gx.hypot(gy);
        if n.is_finite() && n <= GRAVITY {
            Ok(())
        } else {
            Err(format!("gravity ({gx}, {gy}) must be finite with |g| <= {GRAVITY:e} m/s^2"))
        }
    }
}

impl WallMotion {
    /// Why a motion cannot be run, if it cannot: a cosine needs a positive
    /// period, a time series increasing times from 0, as many finite
    /// displacements from 0; an axis 0, 1 or 2.
    pub fn invalid(&self) -> Option<String> {
        let m = self;
        if m.axis > 2 {
            return Some(format!("axis must be 0, 1 or 2 (z, 3-D only), got {}", m.axis));
        }
        if m.times.is_empty() {
            if !(m.period > 0.0 && m.period.is_finite() && m.amplitude.is_finite()) {
                return Some("a cosine motion needs period > 0 and a finite amplitude".into());
            }
            return None;
        }
        if m.times.len() != m.displacements.len() {
            return Some(format!("{} times but {} displacements", m.times.len(), m.displacements.len()));
        }
        if m.times[0] != 0.0 || m.displacements[0] != 0.0 {
            return Some(format!("a time series starts at t = 0 with displacement 0, got ({}, {})", m.times[0], m.displacements[0]));
        }
        if let Some(k) = (1..m.times.len()).find(|&k| !(m.times[k] > m.times[k - 1] && m.times[k].is_finite())) {
            return Some(format!("times must increase: times[{k}] = {} after {}", m.times[k], m.times[k - 1]));
        }
        if let Some(k) = m.displacements.iter().position(|d| !d.is_finite()) {
            return Some(format!("displacements[{k}] is not finite"));
        }
        None
    }
}
