//! TLS to a solver attached by address (a solver on another host): the run
//! goes through with the CA that signed the solver's certificate and the
//! run's token; without TLS, or with another CA, the solver is refused by
//! name with the reason.
use cosim_tests::*;
use std::path::Path;
use std::process::Child;

/// A CA and a certificate it signed for `localhost`: (ca.pem, cert.pem, key.pem).
fn certificates() -> (String, String, String) {
    let mut ca = rcgen::CertificateParams::new(Vec::<String>::new()).unwrap();
    ca.is_ca = rcgen::IsCa::Ca(rcgen::BasicConstraints::Unconstrained);
    ca.distinguished_name.push(rcgen::DnType::CommonName, "cosim test CA");
    let ca_key = rcgen::KeyPair::generate().unwrap();
    let ca_cert = ca.self_signed(&ca_key).unwrap();
    let leaf_key = rcgen::KeyPair::generate().unwrap();
    let leaf = rcgen::CertificateParams::new(vec!["localhost".to_string()]).unwrap().signed_by(&leaf_key, &ca_cert, &ca_key).unwrap();
    (ca_cert.pem(), leaf.pem(), leaf_key.serialize_pem())
}

/// solid-server serving TLS on loopback with the run's token; its address.
fn tls_solid(dir: &Path, token: &str) -> (Child, String) {
    let (cert, key) = (dir.join("solid.pem"), dir.join("solid.key"));
    start_server("solid-server", &["--tls-cert".as_ref(), cert.as_os_str(), "--tls-key".as_ref(), key.as_os_str()], Some(token))
}

/// The coarse plate, its solid attached at `addr` with `tls` in its
/// `[external]` entry, run with `token`.
fn run_attached(dir: &Path, addr: &str, tls: &str, token: &str) -> std::process::Output {
    let text = std::fs::read_to_string(case("hydrostatic_elastic_plate.toml")).unwrap();
    let path = dir.join("plate.toml");
    std::fs::write(&path, format!("{text}\n[external]\nsolid = {{ address = \"{addr}\"{tls} }}\n")).unwrap();
    let mut c = cosim();
    c.arg("run").arg(&path).arg("--out").arg(dir.join("out")).arg("--quiet").env("COSIM_TOKEN", token);
    c.args(COARSE_PLATE.iter().flat_map(|s| ["--set", *s])).args(["--set", "run.end_time=0.005", "--set", "run.vtk=false", "--set", "run.rpc_timeout=30"]);
    c.output().unwrap()
}

#[test]
fn an_attached_solver_over_tls_runs_and_a_wrong_or_missing_ca_is_refused() {
    let dir = tmp("tls");
    let (ca, cert, key) = certificates();
    std::fs::write(dir.join("ca.pem"), ca).unwrap();
    std::fs::write(dir.join("solid.pem"), cert).unwrap();
    std::fs::write(dir.join("solid.key"), key).unwrap();
    std::fs::write(dir.join("other_ca.pem"), certificates().0).unwrap();
    let token = "0123456789abcdef0123456789abcdef";
    let (mut solid, addr) = tls_solid(&dir, token);

    let o = run_attached(&dir, &addr, ", ca = \"other_ca.pem\", domain = \"localhost\"", token);
    println!("another CA: {}", text(&o).trim());
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("solid solver at 127.0.0.1") && text(&o).to_lowercase().contains("certificate"), "another CA: {}", text(&o));
    let o = run_attached(&dir, &addr, "", token);
    println!("without TLS: {}", text(&o).trim());
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("not healthy at"), "plain HTTP/2 to a TLS server: {}", text(&o));

    let o = run_attached(&dir, &addr, ", ca = \"ca.pem\", domain = \"localhost\"", token);
    assert!(o.status.success(), "over TLS: {}", text(&o));
    assert!(summary(&dir.join("out")).solid.substeps > 0);
    let _ = solid.kill();
    let _ = solid.wait();

    let o = cosim().arg("check").arg(dir.join("plate.toml")).args(["--set", "external.solid.ca=\"missing.pem\""]).output().unwrap();
    assert!(o.status.code() == Some(2) && text(&o).contains("external.solid.ca"), "{}", text(&o));
}
