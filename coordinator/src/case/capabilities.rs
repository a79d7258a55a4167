//! A case against what its solid solver says it takes (`SolidDescription`,
//! the solver's Describe): what the case needs and the solver lacks refuses
//! the run, naming the key; TLSPH numerics a solver of another method does
//! not take are left out of its Configure, with a warning for each the case
//! sets away from its default.

use super::{default, Case, Kernel, Side};
use cosim_proto as pb;

/// What the solid is sent, and what the case author is told.
#[derive(Debug, Default)]
pub struct Negotiated {
    /// Send SolidConfig.tlsph.
    pub tlsph: bool,
    /// Send SolidConfig.omit_acceleration.
    pub omit_acceleration: bool,
    pub warnings: Vec<String>,
}

/// `d`: the solver's description, None when it does not answer Describe
/// (then everything is sent, unchecked). `name`: the solver's, for messages.
/// Err: (case key, reason).
pub fn negotiate(case: &Case, d: Option<&pb::SolidDescription>, name: &str) -> Result<Negotiated, (String, String)> {
    let Some(s) = &case.solid else { return Ok(Negotiated::default()) };
    let Some(d) = d else {
        let warning = format!("{name} does not answer Describe: what it takes is unknown, so the case was not checked against it and every option is sent");
        return Ok(Negotiated { tlsph: true, omit_acceleration: true, warnings: vec![warning] });
    };
    if !serves(&d.dimensions, case.dim()) {
        let key = if case.external.solid.is_some() { "external.solid" } else { "solid.solver" };
        return Err((key.into(), format!("{name} serves {} only (its Describe lists the dimensions {:?}); this case is {}-D (its domain has {} numbers)", shown_dims(&d.dimensions), d.dimensions, case.dim(), case.domain.len())));
    }
    let takes = |o: &str| d.options.iter().any(|x| x == o);
    let lacks = |key: &str, what: &str| (key.to_string(), format!("{name} does not take {what} (its Describe lists the options [{}])", d.options.join(", ")));
    let needs: [(bool, &str, &str, &str); 7] = [
        (!case.periodic.is_empty(), "periodic", "periodic", "periodic axes"),
        (!s.loads.is_empty(), "loads", "solid.loads", "loads"),
        (s.initial_velocity.is_some(), "initial_velocity", "solid.initial_velocity", "an initial velocity"),
        (s.damping != 0.0, "damping", "solid.damping", "damping"),
        (s.interface_corners, "interface_corners", "solid.interface_corners", "the interface force at corners"),
        (s.bodies.iter().any(|b| b.region().rect().is_none() && b.region().boxed().is_none()) || s.clamps.iter().any(|c| c.rect().is_none() && c.boxed().is_none()), "shapes", "solid.bodies", "bodies or clamps other than rectangles"),
        (case.probes.iter().any(|p| p.kind.side() == Side::Solid && p.interpolate), "interpolate", "probes", "probes at a material point (interpolate)"),
    ];
    if let Some((_, _, key, what)) = needs.iter().find(|(needed, option, ..)| *needed && !takes(option)) {
        return Err(lacks(key, what));
    }
    if case.run.checkpoint_interval.is_some() && !takes("save_state") {
        return Err(lacks("run.checkpoint_interval", "checkpoints (SaveState)"));
    }
    if case.coupling.implicit().is_some() && !takes("retake") {
        return Err(lacks("coupling.scheme", "retakes (Take), which the implicit scheme needs"));
    }
    let model = s.stress_model.pb();
    if !d.stress_models.contains(&(model as i32)) {
        return Err((
            "solid.stress_model".into(),
            format!(
                "{name} does not have the stress model {:?} (it has {:?})",
                s.stress_model,
                d.stress_models.iter().filter_map(|&m| pb::StressModel::try_from(m).ok()).map(|m| m.as_str_name()).collect::<Vec<_>>()
            ),
        ));
    }
    for (k, b) in s.bodies.iter().enumerate() {
        let (has, what) = if b.plane_strain { (d.plane_strain, "plane strain") } else { (d.plane_stress, "plane stress") };
        if !has {
            return Err((format!("solid.bodies[{k}].plane_strain"), format!("{name} does not solve {what}")));
        }
    }
    for (k, p) in case.probes.iter().enumerate().filter(|(_, p)| p.kind.side() == Side::Solid) {
        if !d.probe_kinds.contains(&(p.kind.pb() as i32)) {
            return Err((format!("probes[{k}].kind"), format!("{name} does not answer {} probes", p.kind.name())));
        }
    }
    let mut warnings = Vec::new();
    if !takes("tlsph") {
        let set: [(&str, bool, String); 6] = [
            ("h_factor", s.h_factor != default::h_factor(), s.h_factor.to_string()),
            ("kernel", s.kernel != Kernel::default(), format!("{:?}", s.kernel)),
            ("alpha", s.alpha != default::alpha(), s.alpha.to_string()),
            ("gradient", s.gradient != super::SolidGradient::default(), format!("{:?}", s.gradient.name())),
            ("hourglass", s.hourglass != 0.0, s.hourglass.to_string()),
            ("mirror_clamp", s.mirror_clamp, "true".into()),
        ];
        for (key, _, v) in set.iter().filter(|(_, away, _)| *away) {
            warnings.push(format!("solid.{key} = {v} is a TLSPH option, which {name} ({}) does not take: ignored", d.method));
        }
    }
    Ok(Negotiated { tlsph: takes("tlsph"), omit_acceleration: takes("omit_acceleration"), warnings })
}

/// Whether a solver's Describe `dimensions` (empty: 2 only, as before 3.0) include `dim`.
pub fn serves(dimensions: &[u32], dim: usize) -> bool {
    if dimensions.is_empty() {
        dim == 2
    } else {
        dimensions.contains(&(dim as u32))
    }
}

fn shown_dims(d: &[u32]) -> String {
    if d.is_empty() {
        return "2-D".into();
    }
    d.iter().map(|k| format!("{k}-D")).collect::<Vec<_>>().join(" and ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn gate(overrides: &[&str]) -> Case {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        super::super::load(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/elastic_gate.toml")), &o).expect("the shipped gate loads").case
    }

    /// A solver that takes only the core: a rectangle's bodies and clamps, plane stress, the paper's law, displacement probes.
    fn core() -> pb::SolidDescription {
        pb::SolidDescription {
            name: "beam".into(),
            method: "Euler-Bernoulli beam".into(),
            probe_kinds: [pb::ProbeKind::ProbeDisplacementX, pb::ProbeKind::ProbeDisplacementY, pb::ProbeKind::ProbeFluidForceX, pb::ProbeKind::ProbeFluidMoment].map(|k| k as i32).to_vec(),
            stress_models: vec![pb::StressModel::PaperHookeAlmansi as i32],
            plane_stress: true,
            options: vec!["interpolate".into()],
            ..Default::default()
        }
    }

    #[test]
    fn a_case_needing_what_the_solver_lacks_is_refused_by_key() {
        let d = core();
        assert!(negotiate(&gate(&[]), Some(&d), "beam").is_ok());
        let refused = |o: &[&str]| negotiate(&gate(o), Some(&d), "beam").unwrap_err();
        let (key, reason) = refused(&["probes.0.kind=\"von_mises\""]);
        assert_eq!((key.as_str(), reason.as_str()), ("probes[0].kind", "beam does not answer von_mises probes"));
        assert_eq!(refused(&["solid.bodies.0.plane_strain=true"]).0, "solid.bodies[0].plane_strain");
        assert_eq!(refused(&["solid.stress_model=\"svk\""]).0, "solid.stress_model");
        assert_eq!(refused(&["solid.damping=1"]).0, "solid.damping");
        assert_eq!(refused(&["solid.interface_corners=true"]).0, "solid.interface_corners");
        let (key, reason) = refused(&["run.checkpoint_interval=0.1"]);
        assert_eq!(key, "run.checkpoint_interval");
        assert!(reason.contains("beam does not take checkpoints"), "{reason}");
    }

    #[test]
    fn tlsph_options_are_not_sent_to_another_method_and_each_set_one_is_warned_of() {
        let d = core();
        let n = negotiate(&gate(&[]), Some(&d), "beam").unwrap();
        assert!(!n.tlsph && !n.omit_acceleration);
        // The shipped gate sets the mirror clamp and the second-order gradient.
        let warned: Vec<&String> = n.warnings.iter().filter(|w| w.contains("is a TLSPH option")).collect();
        assert!(warned.iter().any(|w| w.starts_with("solid.mirror_clamp = true")), "{warned:?}");
        let quiet = negotiate(&gate(&["solid.mirror_clamp=false", "solid.gradient=plain", "solid.hourglass=0"]), Some(&d), "beam").unwrap();
        assert!(quiet.warnings.is_empty(), "{:?}", quiet.warnings);
        let all = negotiate(&gate(&[]), None, "beam").unwrap();
        assert!(all.tlsph && all.warnings[0].contains("does not answer Describe"));
    }
}
