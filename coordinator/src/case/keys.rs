//! The reference of every case key, `docs/cases.md` (`cosim keys` prints
//! it). Each key's type, default and meaning come from the schema itself
//! (schemars reads the serde attributes and the doc comments of
//! `schema.rs`); its unit, range, place in the paper and role come from
//! `NOTES` below. A test holds the two to each other and the file to both,
//! so the reference cannot go stale.

use super::schema::Case;
use serde_json::Value;

/// What a key is to the method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The problem itself: geometry, material, loads, probes.
    Scene,
    /// A number of the paper's scheme; its default is the paper's.
    Paper,
    /// Beyond the paper; its default is the paper's scheme (off).
    Option,
    /// How the run is driven and what it writes; no physics.
    Run,
}

impl Role {
    fn text(self) -> &'static str {
        match self {
            Role::Scene => "scene",
            Role::Paper => "paper",
            Role::Option => "option",
            Role::Run => "run",
        }
    }
}

/// What the schema cannot say of a key.
pub struct Note {
    pub key: &'static str,
    pub unit: &'static str,
    /// The range `cosim check` enforces (`validate.rs`).
    pub range: &'static str,
    /// Where in the paper the key belongs (section or equation).
    pub paper: &'static str,
    pub role: Role,
}

const fn n(key: &'static str, unit: &'static str, range: &'static str, paper: &'static str, role: Role) -> Note {
    Note { key, unit, range, paper, role }
}

use Role::{Option as Opt, Paper, Run, Scene};

/// One line per key, in the order of `docs/cases.md`.
pub const NOTES: &[Note] = &[
    n("preset", "", "paper or validated", "sections 2-4 (paper)", Opt),
    n("name", "", "a file-name stem", "", Run),
    n("gravity", "m/s²", "2 numbers (3 in 3-D); finite, |g| <= 1e3", "Eq. 11, 8, 24", Scene),
    n("domain", "m", "4 numbers (2-D) or 6 (3-D); x1 > x0, y1 > y0 (z1 > z0)", "", Scene),
    n("periodic", "", "axes 0 (x), 1 (y), 2 (z), each once; the extent a whole number of fluid.dp (solid.dp for a body spanning it)", "", Scene),
    n("run.end_time", "s", "> 0", "", Run),
    n("run.output_interval", "s", "> 0; at most 1e5 VTK outputs", "", Run),
    n("run.probe_interval", "s", "> 0; at most 1e7 rows", "", Run),
    n("run.vtk", "", "", "", Run),
    n("run.vtk_format", "", "", "", Run),
    n("run.log_every", "steps", ">= 0", "", Run),
    n("run.log_compression", "", "", "", Run),
    n("run.rpc_timeout", "s", "> 0, <= 1e6", "", Run),
    n("run.advance_stream", "", "", "", Run),
    n("run.checkpoint_interval", "s", "> 0", "", Run),
    n("fluid.dp", "m", "> 0", "§2.2", Scene),
    n("fluid.h_factor", "dp", "0.5 to 4", "§5 (h = 1.33 dp)", Paper),
    n("fluid.rho0", "kg/m³", "1e-3 to 1e5", "Eq. 3", Scene),
    n("fluid.depth", "m", "1e-6 to 1e4", "Eq. 3, §2.2 (c_f = 10 sqrt(g H))", Scene),
    n("fluid.sound_speed_factor", "", "1 to 1e3", "§2.2 (c_f = 10 sqrt(g H))", Paper),
    n("fluid.alpha", "", "0 to 10", "Eq. 6", Paper),
    n("fluid.gamma", "", "1 to 20", "Eq. 3", Paper),
    n("fluid.eos", "", "", "Eq. 3", Paper),
    n("fluid.kernel", "", "", "§2.2", Paper),
    n("fluid.pair_sweep", "", "", "Eq. 4-5", Run),
    n("fluid.density_diffusion", "", "0 to 1", "Eq. 4 (delta-SPH term added)", Opt),
    n("fluid.wall.kind", "", "adami", "§2.2, Eq. 8-9", Paper),
    n("fluid.wall.pressure_floor", "", "", "Eq. 8", Opt),
    n("fluid.wall.no_penetration", "", "", "Eq. 8 (false)", Opt),
    n("fluid.wall.attraction", "", "", "Eq. 5, 8 (true)", Paper),
    n("fluid.remove_escaped", "", "", "", Opt),
    n("fluid.kernel_correction", "", "needs pair_sweep = symmetric", "Eq. 5", Opt),
    n("fluid.jitter", "dp", "0 to 0.25", "", Opt),
    n("fluid.seed", "", "", "", Opt),
    n("fluid.cfl", "", "1e-3 to 2", "Eq. 24 (0.25)", Paper),
    n("fluid.blocks", "m", "inside the domain and the tank", "", Scene),
    n("fluid.tank.origin", "m", "", "§2.2 (dummy walls)", Scene),
    n("fluid.tank.width", "m", "> 0", "§2.2 (dummy walls)", Scene),
    n("fluid.tank.breadth", "m", "> 0; 3-D only, needed there", "§2.2 (dummy walls)", Scene),
    n("fluid.tank.height", "m", "> 0", "§2.2 (dummy walls)", Scene),
    n("fluid.tank.layers", "", ">= 1", "§2.2 (dummy walls)", Scene),
    n("fluid.walls", "m", "x1 > x0, y1 > y0; r > 0; 3+ vertices", "§2.2 (dummy walls)", Scene),
    n("fluid.motion.kind", "", "cosine or time_series", "§5.1 (cosine)", Scene),
    n("fluid.motion.amplitude", "m", "with cosine", "§5.1", Scene),
    n("fluid.motion.period", "s", "> 0, with cosine", "§5.1", Scene),
    n("fluid.motion.file", "", "with time_series; from (0, 0), times increasing", "", Scene),
    n("fluid.motion.column", "", ">= 1", "", Scene),
    n("fluid.motion.axis", "", "0 or 1", "§5.1", Scene),
    n("fluid.moving_walls[].shape", "m", "x1 > x0, y1 > y0; r > 0; 3+ vertices; in the domain as it moves", "§2.2 (dummy walls)", Scene),
    n("fluid.moving_walls[].motion.kind", "", "cosine or time_series", "", Scene),
    n("fluid.moving_walls[].motion.amplitude", "m", "with cosine", "", Scene),
    n("fluid.moving_walls[].motion.period", "s", "> 0, with cosine", "", Scene),
    n("fluid.moving_walls[].motion.file", "", "with time_series; from (0, 0), times increasing", "", Scene),
    n("fluid.moving_walls[].motion.column", "", ">= 1", "", Scene),
    n("fluid.moving_walls[].motion.axis", "", "0 or 1", "", Scene),
    n("fluid.still_water_level", "m", "", "Eq. 3 (initial hydrostatic pressure)", Scene),
    n("solid.solver", "", "tlsph or fe", "§3 (TLSPH); fe: an independent check", Opt),
    n("solid.dp", "m", "> 0", "§3.2", Scene),
    n("solid.h_factor", "dp", "0.5 to 4", "§5 (h = 1.33 dp)", Paper),
    n("solid.kernel", "", "", "§3.2", Paper),
    n("solid.alpha", "", "0 to 10", "Eq. 21", Paper),
    n("solid.cfl", "", "1e-3 to 2", "Eq. 24 (0.8)", Paper),
    n("solid.gradient", "", "plain, bonet_lok or quadratic", "Eq. 14, 19 (plain)", Paper),
    n("solid.mirror_clamp", "", "", "§5.2-5.5 (clamps)", Opt),
    n("solid.interface_corners", "", "", "Eq. 22", Opt),
    n("solid.hourglass", "", "0 to 100", "Eq. 20", Opt),
    n("solid.stress_model", "", "", "Eq. 15-18", Paper),
    n("solid.damping", "1/s", "0 to 1e6", "Eq. 20", Opt),
    n("solid.bodies[].rect", "m", "inside the domain; 4 numbers (2-D) or a 6-number box (3-D)", "", Scene),
    n("solid.bodies[].circle", "m", "r > 0, inside the domain", "", Scene),
    n("solid.bodies[].polygon", "m", "3+ vertices, inside the domain", "", Scene),
    n("solid.bodies[].rho0", "kg/m³", "1e-3 to 1e5", "Eq. 12", Scene),
    n("solid.bodies[].youngs_modulus", "Pa", "1e-3 to 1e13", "Eq. 15-16", Scene),
    n("solid.bodies[].poisson_ratio", "", "(-1, 0.5)", "Eq. 15-16", Scene),
    n("solid.bodies[].plane_strain", "", "2-D only", "Eq. 15 (false), 16 (true)", Scene),
    n("solid.bodies[].thickness", "m", "> 0 in plane stress; 2-D only", "Eq. 15", Scene),
    n("solid.clamps", "m", "x1 > x0, y1 > y0; r > 0; 3+ vertices; 3-D: boxes", "", Scene),
    n("solid.loads[].rect", "m", "x1 > x0, y1 > y0 (z1 > z0: a 6-number box in 3-D)", "§5.3", Scene),
    n("solid.loads[].fx", "N/m", "", "§5.3", Scene),
    n("solid.loads[].fy", "N/m", "", "§5.3", Scene),
    n("solid.loads[].fz", "N", "3-D only", "§5.3", Scene),
    n("solid.loads[].ramp_time", "s", ">= 0", "§5.3", Scene),
    n("solid.initial_velocity.x_clamp", "m", "", "Eq. 25-26", Scene),
    n("solid.initial_velocity.length", "m", "", "Eq. 25-26", Scene),
    n("solid.initial_velocity.kl", "", "", "Eq. 25-26", Scene),
    n("solid.initial_velocity.v_tip", "m/s", "", "Eq. 25-26", Scene),
    n("coupling.subcycle", "", "", "Eq. 24", Opt),
    n("coupling.fluid_substeps", "", "1 to 1000", "§4 (1: one exchange per step)", Opt),
    n("coupling.interface_force.kind", "", "pressure or momentum_conserving", "Eq. 22 (pressure)", Paper),
    n("coupling.interface_force.solid_acceleration", "", "whole, normal (with pressure) or none", "Eq. 8, 22 (whole)", Paper),
    n("coupling.interface_force.suction", "", "", "Eq. 22 (true)", Paper),
    n("coupling.penetration_warn_only", "", "", "", Opt),
    n("coupling.scheme", "", "", "§4 (explicit)", Opt),
    n("coupling.implicit.acceleration", "", "", "", Opt),
    n("coupling.implicit.tolerance", "", "1e-12 to 0.5", "", Opt),
    n("coupling.implicit.max_iterations", "", "1 to 1000", "", Opt),
    n("coupling.implicit.initial_relaxation", "", "above 0, at most 1", "", Opt),
    n("coupling.implicit.reuse_steps", "", "0 to 100", "", Opt),
    n("probes[].name", "", "letters, digits, _ - .; unique", "", Scene),
    n("probes[].kind", "", "", "", Scene),
    n("probes[].x", "m", "", "", Scene),
    n("probes[].y", "m", "", "", Scene),
    n("probes[].z", "m", "3-D only", "", Scene),
    n("probes[].interpolate", "", "pressure, displacement and stress kinds", "", Scene),
    n("probes[].offset", "the kind's", "", "", Scene),
    n("probes[].scale", "", "", "", Scene),
    n("probes[].label", "", "no comma, quote or line break", "", Scene),
    n("probes[].time_scale", "", "", "", Scene),
    n("probes[].time_label", "", "no comma, quote or line break", "", Scene),
    n("probes[].reference[].file", "", "exists", "§5", Scene),
    n("probes[].reference[].column", "", ">= 1", "", Scene),
    n("probes[].reference[].time_scale", "", "", "", Scene),
    n("probes[].reference[].value_scale", "", "", "", Scene),
    n("probes[].reference[].label", "", "", "", Scene),
    n("probes[].expect", "the probe's", "", "", Scene),
    n("probes[].expect_period", "the probe's time", "", "", Scene),
    n("probes[].expect_amplitude", "the probe's", "", "", Scene),
    n("probes[].band", "the probe's", ">= 0; needs 2+ references", "", Scene),
    n("external.fluid.command", "", "", "", Run),
    n("external.fluid.address", "", "", "", Run),
    n("external.fluid.ca", "", "a PEM file; with address", "", Run),
    n("external.fluid.domain", "", "with ca", "", Run),
    n("external.fluid.name", "", "", "", Run),
    n("external.fluid.shutdown", "", "with address", "", Run),
    n("external.solid.command", "", "", "", Run),
    n("external.solid.address", "", "", "", Run),
    n("external.solid.ca", "", "a PEM file; with address", "", Run),
    n("external.solid.domain", "", "with ca", "", Run),
    n("external.solid.name", "", "", "", Run),
    n("external.solid.shutdown", "", "with address", "", Run),
];

/// One key as the schema describes it.
#[derive(Debug)]
pub struct Key {
    pub key: String,
    pub ty: String,
    /// The default as TOML would spell it; "required" or "unset" without one.
    pub default: String,
    pub what: String,
}

/// Every leaf key of the schema, depth first.
pub fn schema_keys() -> Vec<Key> {
    let root = serde_json::to_value(schemars::schema_for!(Case)).expect("a schema is JSON");
    let mut out = Vec::new();
    walk(&root, &root, "", &mut out);
    out
}

fn definition<'a>(root: &'a Value, node: &'a Value) -> &'a Value {
    let r = node.get("$ref").or_else(|| node.get("anyOf").and_then(|a| a.as_array()?.iter().find_map(|x| x.get("$ref"))));
    match r.and_then(Value::as_str).and_then(|r| r.strip_prefix("#/$defs/")) {
        Some(name) => &root["$defs"][name],
        None => node,
    }
}

fn is_struct(v: &Value) -> bool {
    v.get("properties").is_some()
}

fn walk(root: &Value, node: &Value, prefix: &str, out: &mut Vec<Key>) {
    let required: Vec<&str> = node["required"].as_array().map(|a| a.iter().filter_map(Value::as_str).collect()).unwrap_or_default();
    let Some(props) = node["properties"].as_object() else { return };
    for (name, field) in props {
        let def = definition(root, field);
        let key = format!("{prefix}{name}");
        if is_struct(def) {
            walk(root, def, &format!("{key}."), out);
            continue;
        }
        if def["type"] == "array" && is_struct(definition(root, &def["items"])) {
            walk(root, definition(root, &def["items"]), &format!("{key}[]."), out);
            continue;
        }
        let default = match field.get("default") {
            Some(d) => toml_value(d),
            None if required.contains(&name.as_str()) => "required".into(),
            None => "unset".into(),
        };
        let mut what = text(field.get("description").or(def.get("description")));
        let values: Vec<String> = choices(def).into_iter().map(|(v, doc)| if doc.is_empty() { format!("`{v}`") } else { format!("`{v}`: {}", doc.trim_end_matches('.')) }).collect();
        if !values.is_empty() {
            what.push_str(&format!(" One of {}.", values.join("; ")));
        }
        out.push(Key { key, ty: type_name(root, def), default, what });
    }
}

fn text(v: Option<&Value>) -> String {
    v.and_then(Value::as_str).unwrap_or("").split_whitespace().collect::<Vec<_>>().join(" ")
}

/// An enum's values with their doc comments.
fn choices(def: &Value) -> Vec<(String, String)> {
    match def.get("oneOf").or(def.get("enum")).and_then(Value::as_array) {
        Some(vs) => vs.iter().map(|v| (v.get("const").map(toml_value).unwrap_or_else(|| toml_value(v)), text(v.get("description")))).collect(),
        None => Vec::new(),
    }
}

fn type_name(root: &Value, def: &Value) -> String {
    if !choices(def).is_empty() {
        return "choice".into();
    }
    // An optional key's type is ["T", "null"]: T is its type.
    let ty = def["type"].as_str().or_else(|| def["type"].as_array()?.iter().filter_map(Value::as_str).find(|t| *t != "null")).unwrap_or_default();
    match ty {
        "array" => {
            let inner = type_name(root, definition(root, &def["items"]));
            match def["maxItems"].as_u64() {
                Some(n) if def["minItems"].as_u64() == Some(n) => format!("[{inner}; {n}]"),
                _ => format!("list of {inner}"),
            }
        }
        "number" => "float".into(),
        t => t.into(),
    }
}

fn toml_value(v: &Value) -> String {
    match v {
        Value::String(s) => format!("\"{s}\""),
        Value::Number(x) => x.to_string(),
        Value::Array(a) => format!("[{}]", a.iter().map(toml_value).collect::<Vec<_>>().join(", ")),
        other => other.to_string(),
    }
}

/// `docs/cases.md`: one table per section, a row per key.
pub fn markdown() -> String {
    let keys = schema_keys();
    let mut s = String::from(
        "# Case keys\n\n\
         Generated by `cosim keys` from the case schema (`coordinator/src/case/schema.rs`, its doc comments and defaults)\n\
         and the notes of `coordinator/src/case/keys.rs`; a test fails when this file differs from what `cosim keys` prints.\n\n\
         A key `a.b[].c` is `c` in each entry of the list `b` of section `a`; `--set` names an entry by its index (`--set solid.bodies.0.youngs_modulus=2e6`).\n\
         Role: *paper* is a number of the paper's scheme (its default is the paper's), *option* goes beyond the paper (its default is the paper's scheme),\n\
         *scene* describes the problem, *run* drives the run and its outputs without changing the physics.\n\
         Ranges are those `cosim check` enforces; `required` keys have no default, `unset` ones are optional without one.\n",
    );
    let section = |k: &str| if k.contains('.') { k.split(['.', '[']).next().unwrap_or("").to_string() } else { String::new() };
    let mut current = None;
    for note in NOTES {
        let Some(k) = keys.iter().find(|k| k.key == note.key) else { continue };
        let sec = section(&k.key);
        if current.as_ref() != Some(&sec) {
            s.push_str(&format!("\n## {}\n\n", if sec.is_empty() { "Top level".to_string() } else { format!("`[{sec}]`") }));
            s.push_str("| key | type | default | unit | range | paper | role | what |\n|---|---|---|---|---|---|---|---|\n");
            current = Some(sec);
        }
        let cell = |t: &str| t.replace('|', "\\|");
        s.push_str(&format!("| `{}` | {} | {} | {} | {} | {} | {} | {} |\n", k.key, k.ty, cell(&k.default), note.unit, cell(note.range), note.paper, note.role.text(), cell(&k.what)));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every key of the schema has its note and its description, and every
    /// note is a key.
    #[test]
    fn every_key_has_a_note_and_every_note_a_key() {
        let keys = schema_keys();
        for k in &keys {
            assert!(NOTES.iter().any(|n| n.key == k.key), "{} has no note in keys.rs", k.key);
            assert!(!k.what.is_empty(), "{} has no doc comment in schema.rs", k.key);
        }
        for n in NOTES {
            assert!(keys.iter().any(|k| k.key == n.key), "the note {} names no key of the schema", n.key);
        }
        assert_eq!(keys.len(), NOTES.len());
    }

    #[test]
    fn docs_cases_md_is_what_cosim_keys_prints() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/cases.md");
        let file = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(file == markdown(), "{} is stale: regenerate it with `cosim keys > docs/cases.md`", path.display());
    }
}
