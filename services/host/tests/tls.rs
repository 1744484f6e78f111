//! The link's security on loopback, with certificates made here: a host's own certificate is
//! checked before its session (another CA's, an expired one, another host's are refused,
//! naming the host and the reason); Zenoh's access control lets a host publish only on its own
//! keys, whatever certificate of the face's it shows; and a plain TCP peer gets nothing.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use host::link::open_session;
use host::security::{Credentials, Probe, Security, TlsFiles};
use rcgen::{
    BasicConstraints, CertificateParams, DistinguishedName, DnType, ExtendedKeyUsagePurpose, IsCa,
    Issuer, KeyPair, KeyUsagePurpose,
};
use scenario::config::HostSpec;
use wire::hosts::{Direction, key};
use zenoh::Wait;

/// A folder of its own per test, removed when the test ends, also when it fails.
struct Scratch(PathBuf);

impl Scratch {
    fn new(test: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("longwall-tls-{test}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch dir");
        Self(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A CA of the test's own.
fn ca(dir: &Path) -> Issuer<'static, KeyPair> {
    let key = KeyPair::generate().expect("key");
    let mut params = CertificateParams::default();
    params.distinguished_name = DistinguishedName::new();
    params
        .distinguished_name
        .push(DnType::CommonName, "test CA");
    params.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    params.key_usages = vec![KeyUsagePurpose::KeyCertSign];
    let cert = params.self_signed(&key).expect("CA");
    std::fs::write(dir.join("ca.crt"), cert.pem()).expect("write");
    Issuer::new(params, key)
}

/// `name`.crt and .key in `dir`, with common name `cn`, naming `cn` and 127.0.0.1, signed by
/// `ca`, valid until `days` from now (negative: expired).
fn certify(dir: &Path, name: &str, cn: &str, ca: &Issuer<'_, KeyPair>, days: i64) {
    certify_at(dir, name, cn, "127.0.0.1", ca, days);
}

/// [`certify`] naming `address` rather than 127.0.0.1.
fn certify_at(
    dir: &Path,
    name: &str,
    cn: &str,
    address: &str,
    ca: &Issuer<'_, KeyPair>,
    days: i64,
) {
    let mut params =
        CertificateParams::new(vec![cn.to_owned(), address.to_owned()]).expect("params");
    params.distinguished_name = DistinguishedName::new();
    params.distinguished_name.push(DnType::CommonName, cn);
    params.extended_key_usages = vec![
        ExtendedKeyUsagePurpose::ServerAuth,
        ExtendedKeyUsagePurpose::ClientAuth,
    ];
    let now = time::OffsetDateTime::now_utc();
    params.not_before = now - time::Duration::days(2);
    params.not_after = now + time::Duration::days(days);
    let key = KeyPair::generate().expect("key");
    let cert = params.signed_by(&key, ca).expect("sign");
    std::fs::write(dir.join(format!("{name}.crt")), cert.pem()).expect("write");
    std::fs::write(dir.join(format!("{name}.key")), key.serialize_pem()).expect("write");
}

fn files(dir: &Path, ca_dir: &Path, name: &str) -> TlsFiles {
    TlsFiles {
        ca: ca_dir.join("ca.crt"),
        certificate: dir.join(format!("{name}.crt")),
        key: dir.join(format!("{name}.key")),
    }
}

/// Hosts a, b, c on loopback, on ports from the test's pid and `base`.
fn hosts(base: u16) -> Vec<HostSpec> {
    let port = 20_000 + (std::process::id() % 10_000) as u16 + base;
    ["a", "b", "c"]
        .iter()
        .enumerate()
        .map(|(i, n)| HostSpec {
            name: (*n).into(),
            endpoint: format!("tls/127.0.0.1:{}", port + i as u16),
            supports: [2 * i, 2 * i + 1],
        })
        .collect()
}

#[test]
fn a_hosts_own_certificate_is_refused_naming_the_host_and_the_reason() {
    let scratch = Scratch::new("own");
    let dir = &scratch.0;
    let other = dir.join("other");
    std::fs::create_dir_all(&other).expect("dir");
    let face_ca = ca(dir);
    let other_ca = ca(&other);
    certify(dir, "b", "b", &face_ca, 30);
    certify(&other, "b", "b", &other_ca, 30);
    certify(dir, "expired", "b", &face_ca, -1);
    certify(dir, "c-as-b", "b", &face_ca, 30);
    let spec = &hosts(0)[1];
    Credentials::load(&files(dir, dir, "b"), spec).expect("the face's CA, valid, naming b");
    let why = |name: &str, certs: &Path| {
        Credentials::load(&files(certs, dir, name), spec)
            .expect_err("must be refused")
            .to_string()
    };
    let foreign = why("b", &other);
    assert!(
        foreign.contains("host `b`") && foreign.contains("not signed by the face's CA"),
        "{foreign}"
    );
    let expired = why("expired", dir);
    assert!(
        expired.contains("host `b`") && expired.contains("expired"),
        "{expired}"
    );
    // Host c showing b's certificate.
    let impostor = Credentials::load(&files(dir, dir, "c-as-b"), &hosts(0)[2])
        .expect_err("must be refused")
        .to_string();
    assert!(
        impostor.contains("host `c`") && impostor.contains("`c`"),
        "{impostor}"
    );
}

/// A session listening on `listen` with `files`, connecting to `connect`.
fn session(
    hosts: &[HostSpec],
    files: TlsFiles,
    listen: &str,
    connect: Option<&str>,
) -> zenoh::Session {
    let settings = Security::Tls(files).zenoh_settings(hosts);
    open_session(listen, connect, &settings).expect("session")
}

/// Samples on `subscriber` until `until`.
fn count(
    subscriber: &zenoh::pubsub::Subscriber<
        zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>,
    >,
    until: Instant,
) -> usize {
    let mut n = 0;
    while let Ok(Some(_)) = subscriber.recv_timeout(
        until
            .saturating_duration_since(Instant::now())
            .max(Duration::from_millis(1)),
    ) {
        n += 1;
        if Instant::now() >= until {
            break;
        }
    }
    n
}

#[test]
fn a_host_publishes_only_on_its_own_keys_and_plain_tcp_gets_nothing() {
    let scratch = Scratch::new("acl");
    let dir = &scratch.0;
    let face_ca = ca(dir);
    for n in ["a", "b"] {
        certify(dir, n, n, &face_ca, 30);
    }
    let hosts = hosts(10);
    let face = "acl";
    let plant = session(&hosts, files(dir, dir, "a"), &hosts[0].endpoint, None);
    // Host b's certificate, on c's endpoint, publishing as b and as c.
    let impostor = session(
        &hosts,
        files(dir, dir, "b"),
        &hosts[2].endpoint,
        Some(&hosts[0].endpoint),
    );
    let up = |h: &str| key(face, h, Direction::Up);
    let down_b = key(face, "b", Direction::Down);
    let as_b = plant.declare_subscriber(up("b")).wait().expect("sub");
    let as_c = plant.declare_subscriber(up("c")).wait().expect("sub");
    let heard_down = impostor
        .declare_subscriber(down_b.clone())
        .wait()
        .expect("sub");
    // A plain TCP peer at the plant's port, listening for anything of the face's.
    let plain_port = 20_000 + (std::process::id() % 10_000) as u16 + 20;
    let plain = open_session(
        &format!("tcp/127.0.0.1:{plain_port}"),
        Some(&hosts[0].endpoint.replace("tls/", "tcp/")),
        &Security::PlainTcp.zenoh_settings(&hosts),
    )
    .expect("plain session");
    let overheard = plain.declare_subscriber("longwall/**").wait().expect("sub");
    let until = Instant::now() + Duration::from_secs(4);
    while Instant::now() < until {
        for k in [up("b"), up("c")] {
            impostor.put(k, vec![1u8; 8]).wait().expect("put");
        }
        plant.put(down_b.clone(), vec![2u8; 8]).wait().expect("put");
        std::thread::sleep(Duration::from_millis(20));
    }
    let end = Instant::now() + Duration::from_millis(300);
    let (b, c, down, leaked) = (
        count(&as_b, end),
        count(&as_c, end),
        count(&heard_down, end),
        count(&overheard, end),
    );
    // The plant's host names the impostor when it tries c's endpoint.
    let a = Credentials::load(&files(dir, dir, "a"), &hosts[0]).expect("a");
    let Probe::Refused(why) = a.probe(&hosts[2]) else {
        panic!("b's certificate on c's endpoint must be refused");
    };
    assert!(
        why.contains("host `c`") && why.contains("common name is `b`, not `c`"),
        "{why}"
    );
    assert!(b > 0, "b's own key must pass (the link works): {b}");
    assert!(
        down > 0,
        "the plant's frames for b reach b's certificate: {down}"
    );
    assert_eq!(c, 0, "host b's certificate must not publish as host c");
    assert_eq!(leaked, 0, "a plain TCP peer must get nothing");
}

#[test]
fn a_peer_of_another_ca_is_named_by_the_trial_handshake() {
    let scratch = Scratch::new("probe");
    let dir = &scratch.0;
    let other = dir.join("other");
    std::fs::create_dir_all(&other).expect("dir");
    let face_ca = ca(dir);
    let other_ca = ca(&other);
    certify(dir, "a", "a", &face_ca, 30);
    certify(dir, "b", "b", &face_ca, 30);
    certify(&other, "b", "b", &other_ca, 30);
    let hosts = hosts(30);
    let a = Credentials::load(&files(dir, dir, "a"), &hosts[0]).expect("a");
    assert_eq!(
        a.probe(&hosts[1]),
        Probe::Unreachable,
        "nothing listens yet"
    );
    // b of the other CA, listening.
    let foreign = session(&hosts, files(&other, &other, "b"), &hosts[1].endpoint, None);
    let Probe::Refused(why) = a.probe(&hosts[1]) else {
        panic!("another CA's host must be refused");
    };
    assert!(
        why.contains("host `b`") && why.contains("not signed by the face's CA"),
        "{why}"
    );
    drop(foreign);
    std::thread::sleep(Duration::from_millis(200));
    let _right = session(&hosts, files(dir, dir, "b"), &hosts[1].endpoint, None);
    assert_eq!(a.probe(&hosts[1]), Probe::Accepted);
}

/// What the two roles of the namespace test share: the certificates' folder and the hosts.
#[derive(serde::Serialize, serde::Deserialize)]
struct Roles {
    dir: PathBuf,
    hosts: Vec<HostSpec>,
}

const ROLES: &str = "LONGWALL_TLS_ROLES";

impl Roles {
    fn from_env() -> Self {
        let text = std::env::var(ROLES).unwrap_or_else(|_| {
            panic!("a role of the namespace test: run by it, with {ROLES} set")
        });
        serde_json::from_str(&text).expect("roles")
    }
}

/// This test binary's ignored test `role`, run in `side`'s namespace with `roles`.
fn start_role(
    pair: &longwall::tools::netns::NetnsPair,
    side: longwall::tools::netns::Side,
    role: &str,
    roles: &Roles,
) -> std::process::Child {
    pair.command(side, std::env::current_exe().expect("this test binary"))
        .args([
            "--ignored",
            "--exact",
            role,
            "--nocapture",
            "--test-threads",
            "1",
        ])
        .env(ROLES, serde_json::to_string(roles).expect("json"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::inherit())
        .spawn()
        .expect("spawn a role")
}

/// The plant's host a: how many frames it received on host b's key and on host c's.
#[test]
#[ignore = "a role of across_two_namespaces_another_hosts_certificate_cannot_publish_as_a_third"]
fn role_plant() {
    let roles = Roles::from_env();
    let (dir, hosts) = (&roles.dir, &roles.hosts);
    let plant = session(hosts, files(dir, dir, "a"), &hosts[0].endpoint, None);
    let up = |h: &str| key("netns", h, Direction::Up);
    let as_b = plant.declare_subscriber(up("b")).wait().expect("sub");
    let as_c = plant.declare_subscriber(up("c")).wait().expect("sub");
    let until = Instant::now() + Duration::from_secs(6);
    let (b, c) = (count(&as_b, until), count(&as_c, until));
    println!("received b={b} c={c}");
}

/// Host b's certificate on host c's endpoint, publishing as b and as c.
#[test]
#[ignore = "a role of across_two_namespaces_another_hosts_certificate_cannot_publish_as_a_third"]
fn role_impostor() {
    let roles = Roles::from_env();
    let (dir, hosts) = (&roles.dir, &roles.hosts);
    let impostor = session(
        hosts,
        files(dir, dir, "b"),
        &hosts[2].endpoint,
        Some(&hosts[0].endpoint),
    );
    let until = Instant::now() + Duration::from_secs(5);
    while Instant::now() < until {
        for h in ["b", "c"] {
            impostor
                .put(key("netns", h, Direction::Up), vec![1u8; 8])
                .wait()
                .expect("put");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn across_two_namespaces_another_hosts_certificate_cannot_publish_as_a_third() {
    use longwall::tools::netns::{NetnsPair, Side};
    let pid = std::process::id();
    let pair = match NetnsPair::create(&format!("lt{}", pid % 100_000), 198, (pid % 250) as u8) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("SKIPPED: network namespaces cannot be made here ({e:#})");
            return;
        }
    };
    let scratch = Scratch::new("netns");
    let dir = scratch.0.clone();
    let face_ca = ca(&dir);
    let (a, b) = (pair.address(Side::A), pair.address(Side::B));
    certify_at(&dir, "a", "a", a, &face_ca, 30);
    certify_at(&dir, "b", "b", b, &face_ca, 30);
    let hosts: Vec<HostSpec> = [("a", a, 7447), ("b", b, 7447), ("c", b, 7448)]
        .iter()
        .enumerate()
        .map(|(i, (name, address, port))| HostSpec {
            name: (*name).into(),
            endpoint: format!("tls/{address}:{port}"),
            supports: [2 * i, 2 * i + 1],
        })
        .collect();
    let roles = Roles { dir, hosts };
    let plant = start_role(&pair, Side::A, "role_plant", &roles);
    std::thread::sleep(Duration::from_millis(500));
    let mut impostor = start_role(&pair, Side::B, "role_impostor", &roles);
    let out = plant.wait_with_output().expect("plant");
    let _ = impostor.kill();
    let _ = impostor.wait();
    let said = String::from_utf8_lossy(&out.stdout);
    let line = said
        .lines()
        // libtest writes `test role_plant ... ` before what the test prints.
        .find_map(|l| l.split_once("received ").map(|(_, counts)| counts))
        .unwrap_or_else(|| panic!("the plant's role said nothing: {said}"));
    let counts: Vec<usize> = line
        .split(' ')
        .filter_map(|kv| kv.split_once('=')?.1.parse().ok())
        .collect();
    assert_eq!(counts.len(), 2, "{line}");
    assert!(counts[0] > 0, "b's own key must pass over the veth: {line}");
    assert_eq!(
        counts[1], 0,
        "b's certificate must not publish as host c: {line}"
    );
}
