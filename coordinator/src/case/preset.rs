//! Presets: the method a case starts from, named in one key (`preset`), so
//! that a case file lists only what differs from it. A preset is a set of
//! keys laid under the case's own: a key the case (or a `--set`) gives wins.
//! Its `[fluid]` and `[solid]` keys go into those sections when the case has
//! them (a preset never adds a solver), its `[coupling]` keys into a coupled
//! case.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The method a case starts from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// The paper's scheme as printed (sections 2-4): every default of the
    /// schema is the paper's.
    #[default]
    Paper,
    /// The settings the shipped coupled cases are validated with (RESULTS.md):
    /// the solid sub-cycled within the fluid's step, Eq. 8 without the
    /// solid's acceleration (with it the explicit step blows up on added
    /// mass), the wall pressure floored at zero, the solid's quadratic MLS
    /// gradient and the mirror clamp.
    Validated,
}

impl Preset {
    /// The keys the preset sets, as a case file would.
    pub fn keys(self) -> &'static str {
        match self {
            Preset::Paper => "",
            Preset::Validated => {
                r#"
[coupling]
subcycle = true
interface_force = { solid_acceleration = "none" }
[fluid]
wall = { pressure_floor = true }
[solid]
gradient = "quadratic"
mirror_clamp = true
"#
            }
        }
    }

    /// The case's table with the preset's keys laid under it.
    pub fn apply(self, table: &mut toml::Table) {
        let keys: toml::Table = self.keys().parse().expect("a preset is valid TOML");
        let coupled = table.contains_key("fluid") && table.contains_key("solid");
        for (section, values) in keys {
            let present = match section.as_str() {
                "coupling" => coupled,
                _ => table.contains_key(&section),
            };
            if !present {
                continue;
            }
            let into = table.entry(section).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            under(into, values);
        }
    }
}

/// `preset` laid under `case`: each key `case` lacks is taken from it,
/// tables merged key by key.
fn under(case: &mut toml::Value, preset: toml::Value) {
    match (case, preset) {
        (toml::Value::Table(c), toml::Value::Table(p)) => {
            for (k, v) in p {
                match c.get_mut(&k) {
                    Some(existing) => under(existing, v),
                    None => {
                        c.insert(k, v);
                    }
                }
            }
        }
        // The case's own value (not a table, or another type) wins.
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_case_key_wins_and_no_solver_is_added() {
        let mut t: toml::Table = "[fluid]\ndp = 0.01\nwall = { attraction = false }\n[coupling]\nsubcycle = false\n".parse().unwrap();
        Preset::Validated.apply(&mut t);
        let fluid = t["fluid"].as_table().unwrap();
        assert_eq!(fluid["wall"]["pressure_floor"].as_bool(), Some(true));
        assert_eq!(fluid["wall"]["attraction"].as_bool(), Some(false));
        assert!(!t.contains_key("solid"), "a preset adds no solver");
        // Not coupled: the coupling keys are not laid.
        assert_eq!(t["coupling"]["subcycle"].as_bool(), Some(false));
        assert!(t["coupling"].get("interface_force").is_none());
    }
}
