//! Case files: the schema (`schema`), `--set` overrides and loading (here),
//! the checks with file, key and reason (`validate`), the walls a tank makes
//! and what is allowed but likely not meant (`geometry`), and the solvers'
//! Configure messages (`contract`).

pub mod capabilities;
pub mod contract;
#[cfg(test)]
mod fuzz;
pub mod geometry;
pub mod keys;
pub mod preset;
pub mod probe;
pub mod schema;
pub mod validate;
mod validate_3d;

pub use preset::Preset;
pub use schema::*;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
#[error("{file}: {key}: {reason}")]
pub struct CaseError {
    pub file: String,
    pub key: String,
    pub reason: String,
}

pub(crate) fn err(file: &Path, key: &str, reason: impl Into<String>) -> CaseError {
    CaseError { file: file.display().to_string(), key: key.into(), reason: reason.into() }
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

    /// The stem of every output file: the case's name, else its file's.
    pub fn stem(&self) -> String {
        self.case.name.clone().unwrap_or_else(|| self.path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "case".into()))
    }
}

/// Applies `KEY=VALUE` (dotted key, VALUE parsed as TOML, else taken as a
/// string; `name.N.key` reaches into entry N of an array of tables).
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

/// The first number that is NaN or infinite, with its dotted key (TOML
/// reads `nan` and `inf` as floats; no key of a case takes one).
fn first_non_finite(v: &toml::Value, at: String) -> Option<(String, f64)> {
    match v {
        toml::Value::Float(x) if !x.is_finite() => Some((at, *x)),
        toml::Value::Table(t) => t.iter().find_map(|(k, v)| first_non_finite(v, if at.is_empty() { k.clone() } else { format!("{at}.{k}") })),
        toml::Value::Array(a) => a.iter().enumerate().find_map(|(i, v)| first_non_finite(v, format!("{at}[{i}]"))),
        _ => None,
    }
}

/// Reads, overrides, parses and validates a case file.
pub fn load(path: &Path, overrides: &[String]) -> Result<LoadedCase, CaseError> {
    let text = crate::files::read_regular_text(path, crate::files::CASE_MAX_BYTES).map_err(|e| err(path, "-", format!("cannot read: {e}")))?;
    parse(path, text, overrides)
}

/// Overrides, parses and validates a case's text, read from `path` (a
/// checkpoint's copy: `cosim run --resume`).
pub fn parse(path: &Path, text: String, overrides: &[String]) -> Result<LoadedCase, CaseError> {
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| err(path, "-", e.to_string().trim().replace('\n', " ")))?;
    for o in overrides {
        apply_override(&mut table, o, path)?;
    }
    no_replaced_key(&table, path)?;
    // The preset's keys go under the case's (and its overrides'): theirs win.
    let preset = match table.get("preset") {
        None => Preset::default(),
        Some(v) => Preset::deserialize(v.clone()).map_err(|e| err(path, "preset", e.to_string().trim().replace('\n', " ")))?,
    };
    preset.apply(&mut table);
    if let Some((key, v)) = first_non_finite(&toml::Value::Table(table.clone()), String::new()) {
        return Err(err(path, &key, format!("must be a finite number, got {v}")));
    }
    // The dotted key of the offending field (serde's own error names only the
    // table it was found in).
    let case: Case = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let key = e.path().to_string();
        let key = if key.is_empty() || key == "." { "-".to_string() } else { key };
        err(path, &key, e.into_inner().to_string().trim().replace('\n', " "))
    })?;
    let mut lc = LoadedCase { path: path.to_path_buf(), text, overrides: overrides.to_vec(), case };
    read_motions(&mut lc)?;
    validate::validate(&lc)?;
    Ok(lc)
}

/// Each time-series motion's samples, from its file (read as a reference
/// curve is: inside the case's tree, numbers through its column).
fn read_motions(lc: &mut LoadedCase) -> Result<(), CaseError> {
    let dir = lc.dir().to_path_buf();
    let Some(f) = lc.case.fluid.as_mut() else { return Ok(()) };
    let tank = f.motion.as_mut().map(|m| ("fluid.motion".to_string(), m));
    let walls = f.moving_walls.iter_mut().enumerate().map(|(k, w)| (format!("fluid.moving_walls[{k}].motion"), &mut w.motion));
    for (key, m) in tank.into_iter().chain(walls) {
        if let (MotionKind::TimeSeries, Some(file)) = (m.kind, &m.file) {
            let r = Reference { file: file.clone(), column: m.column, time_scale: 1.0, value_scale: 1.0, label: None };
            m.samples = read_reference(&dir, &r).map_err(|e| err(&lc.path, &format!("{key}.file"), e))?;
        }
    }
    Ok(())
}

/// Keys that were one choice split over booleans, and the key and value
/// that now make each choice.
pub const REPLACED: &[(&str, &str)] = &[
    ("solid.kernel_correction", "solid.gradient = \"bonet_lok\" (false: \"plain\")"),
    ("solid.second_order_gradient", "solid.gradient = \"quadratic\" (false: \"plain\")"),
    ("fluid.wall_pressure_floor", "fluid.wall = { pressure_floor = true }"),
    ("fluid.no_wall_attraction", "fluid.wall = { attraction = false }"),
    ("coupling.momentum_conserving", "coupling.interface_force = { kind = \"momentum_conserving\" }"),
    ("coupling.ignore_solid_acceleration", "coupling.interface_force = { solid_acceleration = \"none\" }"),
    ("coupling.normal_solid_acceleration", "coupling.interface_force = { solid_acceleration = \"normal\" }"),
    ("coupling.no_suction", "coupling.interface_force = { suction = false }"),
];

/// A case (or an override) that sets a replaced key is refused with the
/// spelling that replaces it.
fn no_replaced_key(table: &toml::Table, path: &Path) -> Result<(), CaseError> {
    for (old, new) in REPLACED {
        let (section, key) = old.split_once('.').expect("section.key");
        if table.get(section).and_then(|v| v.as_table()).is_some_and(|t| t.contains_key(key)) {
            return Err(err(path, old, format!("is no longer a key: the choice it made is {new}")));
        }
    }
    Ok(())
}

/// The largest reference file read, bytes (the digitised curves are a few kB).
pub const REFERENCE_MAX_BYTES: u64 = 16 << 20;

/// A reference curve: (t, value) from the file's first column and
/// `column`, each scaled. The file must lie inside the case's directory tree
/// (no `..` or absolute path out of it), be a regular file of at most
/// `REFERENCE_MAX_BYTES`, and every line not blank or `#` must hold numbers
/// through `column`: anything else is an error naming the file and line.
pub fn read_reference(dir: &Path, r: &Reference) -> Result<Vec<(f64, f64)>, String> {
    let path = dir.join(&r.file);
    let shown = path.display();
    let outside = || format!("{shown}: outside the case's directory {} (a reference must lie in its tree)", dir.display());
    // By its name first (an absolute path, or `..` above the case's
    // directory, whether or not it exists), then as resolved (a symlink out).
    let mut depth = 0i32;
    for c in std::path::Path::new(&r.file).components() {
        match c {
            std::path::Component::Normal(_) => depth += 1,
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir if depth > 0 => depth -= 1,
            _ => return Err(outside()),
        }
    }
    let real = path.canonicalize().map_err(|e| format!("{shown}: {e}"))?;
    let root = dir.canonicalize().map_err(|e| format!("{}: {e}", dir.display()))?;
    if !real.starts_with(&root) {
        return Err(outside());
    }
    let meta = std::fs::metadata(&real).map_err(|e| format!("{shown}: {e}"))?;
    if !meta.is_file() {
        return Err(format!("{shown}: not a regular file"));
    }
    if meta.len() > REFERENCE_MAX_BYTES {
        return Err(format!("{shown}: {} bytes, more than the {REFERENCE_MAX_BYTES} a reference may have", meta.len()));
    }
    let text = std::fs::read_to_string(&real).map_err(|e| format!("{shown}: {e}"))?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = l.split_whitespace().collect();
        let num = |i: usize| -> Result<f64, String> {
            let v = fields.get(i).ok_or_else(|| format!("{shown}: line {}: no column {i} ({} columns)", n + 1, fields.len()))?;
            v.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| format!("{shown}: line {}: column {i} is {v:?}, not a finite number", n + 1))
        };
        out.push((num(0)? * r.time_scale, num(r.column)? * r.value_scale));
    }
    if out.is_empty() {
        return Err(format!("{shown}: no data lines"));
    }
    Ok(out)
}

/// What the case tests share: the shipped case files, and the error a case
/// with overrides is refused with.
#[cfg(test)]
pub(crate) mod testing {
    use std::path::{Path, PathBuf};

    pub fn cases_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases")
    }

    pub fn refused(name: &str, sets: &[&str]) -> super::CaseError {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        match super::load(&cases_dir().join(name), &sets) {
            Ok(_) => panic!("{name} with {sets:?} loads"),
            Err(e) => e,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::testing::{cases_dir, refused};
    use super::*;

    #[test]
    fn every_shipped_case_loads_and_validates() {
        let mut n = 0;
        for e in std::fs::read_dir(cases_dir()).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                load(&p, &[]).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                n += 1;
            }
        }
        assert!(n >= 10, "found {n} cases");
    }

    #[test]
    fn a_case_without_coupling_gets_the_papers_coupling() {
        let lc = load(&cases_dir().join("sloshing_tank.toml"), &[]).unwrap();
        assert_eq!(lc.case.coupling.fluid_substeps, 1);
        assert!(!lc.case.coupling.subcycle && lc.case.coupling.interface_force == crate::case::InterfaceForce::default());
        let e = refused("elastic_gate.toml", &["coupling.fluid_substeps=0"]);
        assert_eq!(e.key, "coupling.fluid_substeps");
        assert!(e.file.ends_with("elastic_gate.toml"), "{e}");
    }

    /// The implicit scheme's settings are checked by key, and it refuses
    /// what it cannot run.
    #[test]
    fn the_implicit_scheme_is_checked_by_key() {
        let imp = "coupling.scheme=\"implicit\"";
        for (sets, key) in [
            (vec!["coupling.implicit.tolerance=1e-3"], "coupling.implicit"),
            (vec![imp, "coupling.implicit.tolerance=0"], "coupling.implicit.tolerance"),
            (vec![imp, "coupling.implicit.max_iterations=0"], "coupling.implicit.max_iterations"),
            (vec![imp, "coupling.implicit.initial_relaxation=1.5"], "coupling.implicit.initial_relaxation"),
            (vec![imp, "coupling.implicit.reuse_steps=101"], "coupling.implicit.reuse_steps"),
            (vec![imp, "coupling.fluid_substeps=3"], "coupling.fluid_substeps"),
            (vec![imp, "run.checkpoint_interval=0.1"], "run.checkpoint_interval"),
            (vec![imp, "coupling.implicit.acceleration=\"broyden\""], "coupling.implicit.acceleration"),
        ] {
            assert_eq!(refused("elastic_gate.toml", &sets).key, key, "{sets:?}");
        }
        let e = refused("sloshing_tank.toml", &[imp]);
        assert!(e.key == "coupling.scheme" && e.to_string().contains("needs a fluid and a solid"), "{e}");
        let lc = load(&cases_dir().join("elastic_gate.toml"), &[imp.to_string(), "coupling.implicit.acceleration=\"aitken\"".to_string()]).unwrap();
        assert_eq!(lc.case.coupling.implicit().map(|i| i.acceleration), Some(Acceleration::Aitken));
    }

    #[test]
    fn an_unknown_or_mistyped_key_is_named_with_its_table() {
        for (set, key) in [("fluid.kernl=\"wendland_c2\"", "fluid.kernl"), ("fluid.dp=\"fine\"", "fluid.dp"), ("probes.0.x=\"left\"", "probes[0].x")] {
            assert_eq!(refused("sloshing_tank.toml", &[set]).key, key, "{set}");
        }
    }

    /// A bad choice is named with its key, and the error lists the valid ones.
    #[test]
    fn a_bad_choice_lists_the_valid_ones() {
        let f = cases_dir().join("elastic_gate.toml");
        for (set, key, valid) in [
            ("fluid.kernel=\"cubic\"", "fluid.kernel", ["gaussian", "wendland_c2"].as_slice()),
            ("fluid.eos=\"ideal\"", "fluid.eos", &["sound_speed", "paper"]),
            ("fluid.pair_sweep=\"both\"", "fluid.pair_sweep", &["symmetric", "gather"]),
            ("solid.stress_model=\"mooney\"", "solid.stress_model", &["paper", "svk", "neo_hookean"]),
            ("probes.0.kind=\"speed\"", "probes[0].kind", &["surface_elevation", "fluid_moment"]),
            ("run.vtk_format=\"hdf5\"", "run.vtk_format", &["binary", "ascii"]),
            ("run.log_compression=\"gzip\"", "run.log_compression", &["lz4", "zstd", "none"]),
        ] {
            let e = refused("elastic_gate.toml", &[set]);
            assert_eq!(e.key, key, "{e}");
            for v in valid {
                assert!(e.reason.contains(&format!("`{v}`")), "{set}: {e}");
            }
        }
        assert_eq!(load(&f, &["fluid.kernel=\"wendland\"".into()]).unwrap().case.fluid.unwrap().kernel, Kernel::WendlandC2);
    }

    #[test]
    fn every_probe_kind_has_its_name_side_and_contract_value() {
        for (k, name, side, _, pbk) in ProbeKind::TABLE {
            assert_eq!(k.name(), name);
            assert_eq!(k.side(), side);
            assert_eq!(pbk.as_str_name().trim_start_matches("PROBE_").to_lowercase(), name);
        }
    }
}
