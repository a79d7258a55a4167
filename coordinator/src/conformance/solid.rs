//! The solid battery: a cantilever under a tip load, its refusals and answers.

use super::*;

/// The battery's cantilever: L = 0.1 m free, 7 particles deep, clamped at
/// x < 0, E = 10 MPa, plane stress, every particle coupling.
const DP: f64 = 0.002;
const L: f64 = 0.1;
const ROWS: f64 = 7.0;
const E: f64 = 1e7;
const NU: f64 = 0.3;
const RHO: f64 = 1000.0;
/// Total tip load, N/m (a deflection of about L / 1000: linear).
const TIP_LOAD: f64 = -5.0;
/// Tolerance of the static answer against beam theory.
const STATIC_TOLERANCE: f64 = 0.05;

fn cantilever(takes_tlsph: bool) -> pb::SolidConfig {
    let hh = ROWS * DP;
    let rect = |x0, y0, x1, y1| Some(pb::Rect { x0, y0, x1, y1, ..Default::default() });
    let body = pb::SolidBody {
        rect: rect(-4.0 * DP, -hh / 2.0, L, hh / 2.0),
        material: Some(pb::SolidMaterial { rho0: RHO, youngs_modulus: E, poisson_ratio: NU }),
        plane_strain: false,
        thickness: 1.0,
        shape: None,
    };
    pb::SolidConfig {
        contract_version: pb::CONTRACT_VERSION,
        dp: DP,
        cfl: pb::paper::CFL_SOLID,
        // The TLSPH options the shipped cantilevers run with.
        tlsph: takes_tlsph.then_some(pb::TlsphOptions { h_factor: pb::paper::H_FACTOR, alpha: pb::paper::ALPHA, second_order_gradient: true, mirror_clamp: true, ..Default::default() }),
        bodies: vec![body],
        clamps: vec![pb::Clamp { region: rect(-1.0, -1.0, 0.0, 1.0), shape: None }],
        coupling_reach: 4.0 * DP,
        probes: vec![pb::Probe { name: "tip".into(), kind: pb::ProbeKind::ProbeDisplacementY as i32, x: L - DP / 2.0, y: 0.0, interpolate: false, ..Default::default() }],
        domain: rect(-1.0, -1.0, 1.0, 1.0),
        ..Default::default()
    }
}

/// Timoshenko's cantilever: deflection at the load's station a, and the first bending period.
fn beam_theory() -> (f64, f64) {
    let hh = ROWS * DP;
    let (i, a) = (hh.powi(3) / 12.0, L - DP / 2.0);
    let g = E / (2.0 * (1.0 + NU));
    let w = TIP_LOAD * a.powi(3) / (3.0 * E * i) + TIP_LOAD * a / (5.0 / 6.0 * g * hh);
    let omega = 1.875f64.powi(2) * (E * i / (RHO * hh * L.powi(4))).sqrt();
    (w, std::f64::consts::TAU / omega)
}

/// The tip load on the last column's coupling particles.
fn tip_loads(k: &pb::SolidKinematics, scale: f64) -> pb::FluidLoads {
    let n = k.len();
    let tip: Vec<bool> = (0..n).map(|i| k.x[i] > L - DP).collect();
    let count = tip.iter().filter(|&&t| t).count().max(1) as f64;
    pb::FluidLoads { pressure: vec![0.0; n], force_x: vec![0.0; n], force_y: (0..n).map(|i| if tip[i] { scale * TIP_LOAD / count } else { 0.0 }).collect(), ..Default::default() }
}

fn advance_req(t: f64, dt: f64, loads: pb::FluidLoads) -> pb::SolidAdvanceRequest {
    pb::SolidAdvanceRequest { t, dt, loads: Some(loads), probes: true, ..Default::default() }
}

/// Every answer of an Advance: kinematics of the configured coupling set,
/// finite, with statistics and a positive stable step.
fn well_formed(r: &pb::SolidAdvanceResponse, configured: &pb::SolidKinematics) -> Result<(), String> {
    let k = r.kinematics.as_ref().ok_or("no kinematics")?;
    k.validate()?;
    if k.len() != configured.len() || k.interface_index != configured.interface_index {
        return Err(format!("the coupling set changed: {} particles, interface {:?}..., where Configure gave {}", k.len(), &k.interface_index[..k.interface_index.len().min(4)], configured.len()));
    }
    if r.stats.is_none() {
        return Err("no StepStats".into());
    }
    if !(r.stable_dt > 0.0) {
        return Err(format!("stable_dt = {}", r.stable_dt));
    }
    if r.probes.as_ref().is_none_or(|p| p.values.len() != 1 || !p.values[0].is_finite()) {
        return Err(format!("probe values {:?} for the one probe asked", r.probes.as_ref().map(|p| &p.values)));
    }
    Ok(())
}

pub async fn solid(target: Option<&Target>) -> Report {
    let service = Role::Solid.service();
    let mut checks = Vec::new();
    let (p, solver) = prologue(Role::Solid, target, &mut checks).await;
    let Some(p) = p else { return Report { solver, checks } };
    let mut check = |name: &str, outcome: Result<String, String>| checks.push(Check { name: name.into(), outcome });
    let ch = p.channel.clone();
    let described: Result<pb::SolidDescription, Status> = call(&ch, service, "Describe", pb::DescribeRequest { contract_version: pb::CONTRACT_VERSION }).await;
    let takes_tlsph = match &described {
        Ok(d) => {
            check("Describe", Ok(format!("{} {}: {}; options [{}]", d.name, d.version, d.method, d.options.join(", "))));
            d.options.iter().any(|o| o == "tlsph")
        }
        Err(s) if s.code() == Code::Unimplemented => {
            check("Describe", Ok("not served: the coordinator then sends every option, unchecked".into()));
            true
        }
        Err(s) => {
            check("Describe", Err(format!("{:?}: {}", s.code(), s.message())));
            true
        }
    };
    let good = cantilever(takes_tlsph);
    check("Advance before Configure", advance_first::<_, pb::SolidAdvanceResponse>(&ch, service, target, advance_req(0.0, 1e-6, pb::FluidLoads::default())).await);
    let bad_configs: [(&str, fn(&mut pb::SolidConfig), &[Code], &str); 8] = [
        ("Configure dp = 0", |c| c.dp = 0.0, &[Code::InvalidArgument], "dp"),
        ("Configure dp = NaN", |c| c.dp = f64::NAN, &[Code::InvalidArgument], "dp"),
        ("Configure no bodies", |c| c.bodies.clear(), &[Code::InvalidArgument], "bodies"),
        ("Configure E = -1", |c| c.bodies[0].material.as_mut().unwrap().youngs_modulus = -1.0, &[Code::InvalidArgument], "youngs_modulus"),
        ("Configure nu = 0.5", |c| c.bodies[0].material.as_mut().unwrap().poisson_ratio = 0.5, &[Code::InvalidArgument], "poisson_ratio"),
        ("Configure gravity NaN", |c| c.gravity_y = f64::NAN, &[Code::InvalidArgument], "gravity"),
        ("Configure no domain", |c| c.domain = None, &[Code::InvalidArgument], "domain"),
        ("Configure contract 99.0", |c| c.contract_version = 9900, &[Code::FailedPrecondition], "version"),
    ];
    for (name, spoil, codes, field) in bad_configs {
        let mut c = good.clone();
        spoil(&mut c);
        let r: Result<pb::SolidConfigureResponse, Status> = call(&ch, service, "Configure", c).await;
        check(name, refused(r, codes, field));
    }
    // Configure the cantilever: its answer well formed.
    let configured = match ok_or(call::<_, pb::SolidConfigureResponse>(&ch, service, "Configure", good.clone()).await) {
        Ok(c) => c,
        Err(e) => {
            check("Configure the cantilever", Err(e));
            return Report { solver, checks };
        }
    };
    let k0 = configured.coupling.clone().unwrap_or_default();
    let dt = configured.stable_dt;
    check(
        "Configure the cantilever",
        match k0.validate() {
            Err(e) => Err(e),
            Ok(()) if configured.coupling_particle_index.len() != k0.len() => Err(format!("{} coupling_particle_index for {} coupling particles", configured.coupling_particle_index.len(), k0.len())),
            Ok(()) if !(dt > 0.0 && dt.is_finite()) => Err(format!("stable_dt = {dt}")),
            Ok(()) if k0.is_empty() || k0.interface_index.is_empty() => Err("no coupling or no interface particles within coupling_reach".into()),
            Ok(()) => {
                Ok(format!("{} particles, {} clamped, {} coupling, {} interface; stable step {dt:.3e} s", configured.solid_particles, configured.clamped_particles, k0.len(), k0.interface_index.len()))
            }
        },
    );
    // Refusals of a configured solver, which leave it where it was.
    let n = k0.len();
    let wrong_t: Result<pb::SolidAdvanceResponse, Status> = call(&ch, service, "Advance", advance_req(1.0, dt, tip_loads(&k0, 0.0))).await;
    check("Advance at another t", refused(wrong_t, &[Code::InvalidArgument], ""));
    let zero_dt: Result<pb::SolidAdvanceResponse, Status> = call(&ch, service, "Advance", advance_req(0.0, 0.0, tip_loads(&k0, 0.0))).await;
    check("Advance dt = 0", refused(zero_dt, &[Code::InvalidArgument], "dt"));
    let mut short = tip_loads(&k0, 0.0);
    short.force_x.pop();
    let r: Result<pb::SolidAdvanceResponse, Status> = call(&ch, service, "Advance", advance_req(0.0, dt, short)).await;
    check("Advance loads of the wrong length", refused(r, &[Code::InvalidArgument], "force_x"));
    let mut nan = tip_loads(&k0, 0.0);
    if n > 0 {
        nan.force_y[n - 1] = f64::NAN;
    }
    let r: Result<pb::SolidAdvanceResponse, Status> = call(&ch, service, "Advance", advance_req(0.0, dt, nan)).await;
    check("Advance a NaN load", refused(r, &[Code::InvalidArgument], "force_y"));

    // At rest under no load: 20 steps.
    let mut t = 0.0;
    let mut rest = Ok(String::new());
    for _ in 0..20 {
        match ok_or(call::<_, pb::SolidAdvanceResponse>(&ch, service, "Advance", advance_req(t, dt, tip_loads(&k0, 0.0))).await).and_then(|r| well_formed(&r, &k0).map(|_| r)) {
            Ok(r) => {
                let k = r.kinematics.unwrap_or_default();
                let moved = (0..n).map(|i| (k.x[i] - k0.x[i]).hypot(k.y[i] - k0.y[i])).fold(0.0, f64::max);
                let speed = (0..n).map(|i| k.vx[i].hypot(k.vy[i])).fold(0.0, f64::max);
                if moved > 1e-12 || speed > 1e-12 {
                    rest = Err(format!("after {:.3e} s a particle moved {moved:.3e} m, speed {speed:.3e} m/s", t + dt));
                    break;
                }
                rest = Ok(format!("20 steps: no particle moved more than {moved:.1e} m"));
            }
            Err(e) => {
                rest = Err(e);
                break;
            }
        }
        t += dt;
    }
    check("no load: at rest", rest);

    // The static answer: a step tip load; the deflection's midpoint over
    // periods 1 to 4 of the first mode is the static deflection.
    let (w_beam, period) = beam_theory();
    let first = |c: &pb::SolidConfig| {
        let ch = ch.clone();
        let c = c.clone();
        async move {
            let conf: pb::SolidConfigureResponse = ok_or(call(&ch, service, "Configure", c).await)?;
            Ok::<_, String>((conf.coupling.unwrap_or_default(), conf.stable_dt))
        }
    };
    let steps = (4.0 * period / dt).ceil() as usize;
    let loaded = |k: &pb::SolidKinematics, t: f64| advance_req(t, dt, tip_loads(k, 1.0));
    let mut answers: Vec<pb::SolidAdvanceResponse> = Vec::new();
    let run = async {
        let (k, _) = first(&good).await?;
        for s in 0..steps {
            let r: pb::SolidAdvanceResponse = ok_or(call(&ch, service, "Advance", loaded(&k, s as f64 * dt)).await)?;
            well_formed(&r, &k).map_err(|e| format!("step {s}: {e}"))?;
            if let Some(b) = r.stats.as_ref().and_then(|s| s.blow_up.as_ref()) {
                return Err(format!("blow-up at step {s}: {}", b.reason));
            }
            answers.push(r);
        }
        Ok(k)
    }
    .await;
    check("every answer well formed", run.as_ref().map(|_| format!("{steps} loaded steps: lengths, finiteness, the coupling set, stats")).map_err(|e| e.clone()));
    if let Ok(k) = &run {
        let tip: Vec<f64> = answers.iter().enumerate().filter(|(s, _)| (*s as f64 + 1.0) * dt >= period).map(|(_, r)| r.probes.as_ref().map_or(f64::NAN, |p| p.values[0])).collect();
        let (lo, hi) = tip.iter().fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        let w = 0.5 * (lo + hi);
        let err = w / w_beam - 1.0;
        let detail = format!("tip {w:.4e} m, Timoshenko {w_beam:.4e} m: {:+.2} % (tolerance {:.0} %)", 100.0 * err, 100.0 * STATIC_TOLERANCE);
        check("cantilever under a tip load", if err.abs() <= STATIC_TOLERANCE { Ok(detail) } else { Err(detail) });
        // Determinism: the first 30 steps again, the same bits; then over the stream.
        let m = answers.len().min(30);
        let again = async {
            let (k2, _) = first(&good).await?;
            let mut out = Vec::new();
            for s in 0..m {
                let r: pb::SolidAdvanceResponse = ok_or(call(&ch, service, "Advance", loaded(&k2, s as f64 * dt)).await)?;
                out.push(r);
            }
            Ok::<_, String>(out)
        }
        .await;
        let same = |a: &[pb::SolidAdvanceResponse], b: &[pb::SolidAdvanceResponse]| a.iter().zip(b).position(|(x, y)| x.kinematics != y.kinematics || x.stable_dt.to_bits() != y.stable_dt.to_bits());
        check(
            "determinism",
            again.and_then(|b| match same(&answers[..m], &b) {
                None => Ok(format!("{m} steps run twice: the same kinematics, bit for bit")),
                Some(s) => Err(format!("step {s} differs between two runs of the same requests")),
            }),
        );
        // Retakes (2.1): a step retaken from other loads and then from its
        // own gives the first take's bits, and the run goes on as before.
        let offers = described.as_ref().is_ok_and(|d| d.options.iter().any(|o| o == "retake"));
        let retake = async {
            if !offers {
                return Ok("not offered (optional): the implicit scheme refuses this solver".to_string());
            }
            let (k2, _) = first(&good).await?;
            let s0 = m / 2;
            let taken = |s: usize, take: pb::Take, scale: f64| {
                let mut r = advance_req(s as f64 * dt, dt, tip_loads(&k2, scale));
                r.take = take as i32;
                let ch = ch.clone();
                async move { ok_or(call::<_, pb::SolidAdvanceResponse>(&ch, service, "Advance", r).await) }
            };
            for s in 0..s0 {
                taken(s, pb::Take::Final, 1.0).await?;
            }
            let first_take = taken(s0, pb::Take::Tentative, 1.0).await?;
            let other = taken(s0, pb::Take::Retake, 3.0).await?;
            let again = taken(s0, pb::Take::Retake, 1.0).await?;
            let next = taken(s0 + 1, pb::Take::Final, 1.0).await?;
            if other.kinematics == first_take.kinematics {
                Err(format!("step {s0} retaken under three times the load answered the first take's kinematics"))
            } else if same(&[first_take, next], &answers[s0..s0 + 2]).is_some() || same(std::slice::from_ref(&again), &answers[s0..s0 + 1]).is_some() {
                Err(format!("step {s0} retaken from its own loads, or the step after it, differs from the run that was never retaken"))
            } else {
                Ok(format!("step {s0} taken, retaken under other loads and again under its own: the first take's bits"))
            }
        }
        .await;
        check("retake", retake);
        let streamed = async {
            first(&good).await?;
            let reqs: Vec<pb::SolidAdvanceRequest> = (0..m).map(|s| loaded(k, s as f64 * dt)).collect();
            match stream::<_, pb::SolidAdvanceResponse>(&ch, service, reqs).await {
                Ok(b) if b.len() != m => Err(format!("{} answers to {m} requests", b.len())),
                Ok(b) => match same(&answers[..m], &b) {
                    None => Ok(format!("{m} steps over AdvanceStream: the unary answers, bit for bit")),
                    Some(s) => Err(format!("step {s} over the stream differs from the unary answer")),
                },
                Err(s) if s.code() == Code::Unimplemented => Ok("not served (optional): Advance is used".into()),
                Err(s) => Err(format!("{:?}: {}", s.code(), s.message())),
            }
        }
        .await;
        check("stream and unary alike", streamed);
    }
    let snap: Result<pb::SolidSnapshot, Status> = call(&ch, service, "Snapshot", pb::SnapshotRequest { particles: true }).await;
    check(
        "Snapshot",
        ok_or(snap).and_then(|s| {
            let np = configured.solid_particles as usize;
            let lens = [s.x.len(), s.y.len(), s.ux.len(), s.uy.len(), s.vx.len(), s.vy.len(), s.sigma_yy.len(), s.von_mises.len(), s.clamped.len()];
            if lens.iter().any(|&l| l != np) {
                Err(format!("per-particle arrays of lengths {lens:?} for {np} particles"))
            } else if s.probe_values.len() != 1 {
                Err(format!("{} probe values for one probe", s.probe_values.len()))
            } else if !s.x.iter().chain(&s.y).chain(&s.ux).chain(&s.uy).all(|v| v.is_finite()) {
                Err("a position or displacement is not finite".into())
            } else {
                Ok(format!("{np} particles at t = {:.4e} s", s.t))
            }
        }),
    );
    checks.push(epilogue(p, service, target).await);
    Report { solver, checks }
}
