//! The fluid battery: the hydrostatic column, its refusals and answers.

use super::*;

/// The shipped hydrostatic column (1 m x 0.6 m of water at dp 0.02), its
/// walls laid from the fluid's Describe as `cosim run` lays them.
fn hydrostatic(described: Option<&pb::FluidDescription>) -> Result<(pb::FluidConfig, f64), String> {
    let dir = std::env::temp_dir().join(format!("cosim-conformance-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let path = dir.join("hydrostatic.toml");
    std::fs::write(&path, include_str!("../../../cases/hydrostatic.toml")).map_err(|e| e.to_string())?;
    let lc = crate::case::load(&path, &[]).map_err(|e| e.to_string())?;
    let expect = lc.case.probes.first().and_then(|p| p.expect).ok_or("the hydrostatic case has no expected pressure")?;
    let _ = std::fs::remove_dir_all(&dir);
    crate::case::contract::fluid_config(&lc.case, described).map(|c| (c, expect)).ok_or_else(|| "no fluid".into())
}

pub async fn fluid(target: Option<&Target>) -> Report {
    let service = Role::Fluid.service();
    let mut checks = Vec::new();
    let (p, solver) = prologue(Role::Fluid, target, &mut checks).await;
    let Some(p) = p else { return Report { solver, checks } };
    let mut check = |name: &str, outcome: Result<String, String>| checks.push(Check { name: name.into(), outcome });
    let ch = p.channel.clone();
    let bare = match hydrostatic(None) {
        Ok((c, _)) => c,
        Err(e) => {
            check("the hydrostatic column", Err(e));
            return Report { solver, checks };
        }
    };
    let described = ok_or(call::<_, pb::FluidDescription>(&ch, service, "Describe", bare).await);
    check("Describe", described.as_ref().map(|d| format!("kernel support {} m, {} wall layers", d.kernel_support, d.wall_layers)).map_err(|e| e.clone()));
    let Ok((good, expect)) = hydrostatic(described.as_ref().ok()) else { return Report { solver, checks } };
    let req = |t: f64, dt: f64| pb::FluidAdvanceRequest { t, dt, solid: None, probes: true, ..Default::default() };
    check("Advance before Configure", advance_first::<_, pb::FluidAdvanceResponse>(&ch, service, target, req(0.0, 1e-6)).await);
    let bad_configs: [(&str, fn(&mut pb::FluidConfig), &[Code], &str); 5] = [
        ("Configure dp = 0", |c| c.dp = 0.0, &[Code::InvalidArgument], "dp"),
        ("Configure rho0 = NaN", |c| c.rho0 = f64::NAN, &[Code::InvalidArgument], "rho0"),
        ("Configure gravity NaN", |c| c.gravity_y = f64::NAN, &[Code::InvalidArgument], "gravity"),
        ("Configure no domain", |c| c.domain = None, &[Code::InvalidArgument], "domain"),
        ("Configure contract 99.0", |c| c.contract_version = 9900, &[Code::FailedPrecondition, Code::InvalidArgument], "version"),
    ];
    for (name, spoil, codes, field) in bad_configs {
        let mut c = good.clone();
        spoil(&mut c);
        let r: Result<pb::FluidConfigureResponse, Status> = call(&ch, service, "Configure", c).await;
        check(name, refused(r, codes, field));
    }
    // The column at rest for 0.5 s: the bed pressure (the mean of the last
    // 0.1 s) within 2 % of rho g (H - y).
    let steps = async {
        let c: pb::FluidConfigureResponse = ok_or(call(&ch, service, "Configure", good.clone()).await)?;
        let mut t = 0.0;
        let mut dt = c.stable_dt;
        let mut out = Vec::new();
        while t < 0.5 {
            let r: pb::FluidAdvanceResponse = ok_or(call(&ch, service, "Advance", req(t, dt)).await)?;
            let v = r.probes.as_ref().map(|p| p.values.clone()).unwrap_or_default();
            if v.len() != 1 || !v[0].is_finite() || !(r.stable_dt > 0.0) || r.loads.as_ref().is_some_and(|l| !l.pressure.is_empty()) {
                return Err(format!("t = {t}: probes {v:?}, stable_dt {}, loads without a solid", r.stable_dt));
            }
            if let Some(b) = r.stats.as_ref().and_then(|s| s.blow_up.as_ref()) {
                return Err(format!("blow-up at t = {t}: {}", b.reason));
            }
            out.push((t, dt, r));
            t += dt;
            dt = out.last().map_or(dt, |(_, _, r)| r.stable_dt);
        }
        Ok((c, out))
    }
    .await;
    check("every answer well formed", steps.as_ref().map(|(_, o)| format!("{} steps to 0.5 s", o.len())).map_err(|e| e.clone()));
    if let Ok((_, answers)) = &steps {
        let late: Vec<f64> = answers.iter().filter(|(t, ..)| *t >= 0.4).map(|(.., r)| r.probes.as_ref().map_or(f64::NAN, |p| p.values[0])).collect();
        let mean = late.iter().sum::<f64>() / late.len().max(1) as f64;
        let err = mean / expect - 1.0;
        let detail = format!("bed pressure {mean:.1} Pa over 0.4-0.5 s, rho g (H - y) = {expect} Pa: {:+.2} % (tolerance 2 %)", 100.0 * err);
        check("hydrostatic pressure", if err.abs() <= 0.02 { Ok(detail) } else { Err(detail) });
        let m = answers.len().min(30);
        let same = |b: &[pb::FluidAdvanceResponse]| answers[..m].iter().zip(b).position(|((.., a), b)| a.probes != b.probes || a.stable_dt.to_bits() != b.stable_dt.to_bits());
        let again = async {
            ok_or(call::<_, pb::FluidConfigureResponse>(&ch, service, "Configure", good.clone()).await)?;
            let mut out = Vec::new();
            for (t, dt, _) in &answers[..m] {
                out.push(ok_or(call::<_, pb::FluidAdvanceResponse>(&ch, service, "Advance", req(*t, *dt)).await)?);
            }
            Ok::<_, String>(out)
        }
        .await;
        check(
            "determinism",
            again.and_then(|b| match same(&b) {
                None => Ok(format!("{m} steps run twice: the same probes and steps, bit for bit")),
                Some(s) => Err(format!("step {s} differs between two runs of the same requests")),
            }),
        );
        // Retakes (2.1): a step retaken over half its length and then over
        // its own gives the first take's bits, and the run goes on as before.
        let offers = described.as_ref().is_ok_and(|d| d.options.iter().any(|o| o == "retake"));
        let retake = async {
            if !offers {
                return Ok("not offered (optional): the implicit scheme refuses this solver".to_string());
            }
            ok_or(call::<_, pb::FluidConfigureResponse>(&ch, service, "Configure", good.clone()).await)?;
            let s0 = m / 2;
            let taken = |s: usize, take: pb::Take, part: f64| {
                let (t, dt, _) = &answers[s];
                let r = pb::FluidAdvanceRequest { take: take as i32, ..req(*t, dt * part) };
                let ch = ch.clone();
                async move { ok_or(call::<_, pb::FluidAdvanceResponse>(&ch, service, "Advance", r).await) }
            };
            for s in 0..s0 {
                taken(s, pb::Take::Final, 1.0).await?;
            }
            let first_take = taken(s0, pb::Take::Tentative, 1.0).await?;
            taken(s0, pb::Take::Retake, 0.5).await?;
            let again = taken(s0, pb::Take::Retake, 1.0).await?;
            let next = taken(s0 + 1, pb::Take::Final, 1.0).await?;
            let agrees = |a: &pb::FluidAdvanceResponse, s: usize| a.probes == answers[s].2.probes && a.stable_dt.to_bits() == answers[s].2.stable_dt.to_bits();
            if agrees(&first_take, s0) && agrees(&again, s0) && agrees(&next, s0 + 1) {
                Ok(format!("step {s0} taken, retaken over half its length and again over its own: the first take's bits"))
            } else {
                Err(format!("step {s0} retaken, or the step after it, differs from the run that was never retaken"))
            }
        }
        .await;
        check("retake", retake);
        let streamed = async {
            ok_or(call::<_, pb::FluidConfigureResponse>(&ch, service, "Configure", good.clone()).await)?;
            let reqs: Vec<pb::FluidAdvanceRequest> = answers[..m].iter().map(|(t, dt, _)| req(*t, *dt)).collect();
            match stream::<_, pb::FluidAdvanceResponse>(&ch, service, reqs).await {
                Ok(b) => match same(&b) {
                    None if b.len() == m => Ok(format!("{m} steps over AdvanceStream: the unary answers, bit for bit")),
                    None => Err(format!("{} answers to {m} requests", b.len())),
                    Some(s) => Err(format!("step {s} over the stream differs from the unary answer")),
                },
                Err(s) if s.code() == Code::Unimplemented => Ok("not served (optional): Advance is used".into()),
                Err(s) => Err(format!("{:?}: {}", s.code(), s.message())),
            }
        }
        .await;
        check("stream and unary alike", streamed);
        let snap: Result<pb::FluidSnapshot, Status> = call(&ch, service, "Snapshot", pb::SnapshotRequest { particles: true }).await;
        let fluid_n = steps.as_ref().map_or(0, |(c, _)| c.fluid_particles as usize);
        check(
            "Snapshot",
            ok_or(snap).and_then(|s| {
                let lens = [s.x.len(), s.y.len(), s.vx.len(), s.vy.len(), s.pressure.len(), s.density.len()];
                if lens.iter().any(|&l| l < fluid_n) || (s.fluid_count as usize) != fluid_n {
                    Err(format!("arrays of lengths {lens:?}, fluid_count {}, for {fluid_n} fluid particles", s.fluid_count))
                } else if !s.x.iter().chain(&s.y).chain(&s.pressure).all(|v| v.is_finite()) {
                    Err("a position or pressure is not finite".into())
                } else {
                    Ok(format!("{fluid_n} fluid particles at t = {:.4e} s", s.t))
                }
            }),
        );
    }
    checks.push(epilogue(p, service, target).await);
    Report { solver, checks }
}
