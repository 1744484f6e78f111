//! The link's security at a host's edge (docs/security.md): the files `[hosts_link]` names, the
//! Zenoh settings for mutual TLS and for access control, and the checks that say what they
//! refuse and why. Zenoh's own TLS link refuses a bad peer silently (its log says so at debug);
//! so before its session a host checks its own certificate, and while the face waits for a
//! peer it tries a TLS handshake of its own with that peer's endpoint, which names the reason.

use std::io::{ErrorKind, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, Result, anyhow, bail};
use rustls::client::WebPkiServerVerifier;
use rustls::client::danger::ServerCertVerifier;
use rustls::pki_types::pem::PemObject;
use rustls::pki_types::{CertificateDer, PrivateKeyDer, ServerName, UnixTime};
use rustls::{ClientConfig, ClientConnection, RootCertStore};
use scenario::ValidConfig;
use scenario::config::{HostSpec, LinkTransport};
use wire::hosts::{Direction, key};

/// How this host's link is secured.
#[derive(Debug, Clone)]
pub enum Security {
    /// Plain TCP, as the config allows it (loopback, or `transport = "plain-tcp"`).
    PlainTcp,
    Tls(TlsFiles),
}

/// The face's CA and this host's certificate and key.
#[derive(Debug, Clone)]
pub struct TlsFiles {
    pub ca: PathBuf,
    pub certificate: PathBuf,
    pub key: PathBuf,
}

impl Security {
    /// Host `name`'s security on the face of `config` (its paths made absolute when the file
    /// was read: `runtime::config::read`).
    pub fn of(config: &ValidConfig, name: &str) -> Self {
        let link = config.hosts_link.clone().unwrap_or_default();
        let tls = config.hosts.first().is_some_and(HostSpec::is_tls);
        if !tls || link.transport == LinkTransport::PlainTcp {
            return Self::PlainTcp;
        }
        // The config's validation holds both present for `tls/` endpoints.
        let dir = PathBuf::from(link.certificate_dir.as_deref().unwrap_or("."));
        Self::Tls(TlsFiles {
            ca: PathBuf::from(link.ca_certificate.as_deref().unwrap_or("ca.crt")),
            certificate: dir.join(format!("{name}.crt")),
            key: dir.join(format!("{name}.key")),
        })
    }

    /// The Zenoh settings (key, JSON5 value) for this security on a face of `hosts`.
    pub fn zenoh_settings(&self, hosts: &[HostSpec]) -> Vec<(&'static str, String)> {
        let quote = |p: &Path| serde_json::Value::String(p.display().to_string()).to_string();
        let mut settings = vec![
            // Peers learn of no one but the endpoints in [[hosts]].
            ("scouting/multicast/enabled", "false".to_owned()),
            ("scouting/gossip/enabled", "false".to_owned()),
        ];
        match self {
            Self::PlainTcp => settings.push(("transport/link/protocols", "[\"tcp\"]".into())),
            Self::Tls(f) => {
                let (ca, cert, key) = (quote(&f.ca), quote(&f.certificate), quote(&f.key));
                settings.extend([
                    ("transport/link/protocols", "[\"tls\"]".to_owned()),
                    ("transport/link/tls/root_ca_certificate", ca),
                    ("transport/link/tls/listen_certificate", cert.clone()),
                    ("transport/link/tls/listen_private_key", key.clone()),
                    ("transport/link/tls/connect_certificate", cert),
                    ("transport/link/tls/connect_private_key", key),
                    ("transport/link/tls/enable_mtls", "true".into()),
                    ("transport/link/tls/verify_name_on_connect", "true".into()),
                    ("transport/link/tls/close_link_on_expiration", "true".into()),
                    ("access_control", access_control(hosts).to_string()),
                ]);
            }
        }
        settings
    }
}

/// Zenoh's access control for a face of `hosts`, the same on every host: denied unless a rule
/// allows it, and the rules allow each frame key only its one writer and its one reader. The
/// plant's host (hosts[0]) puts `…/hosts/<h>/down` and subscribes `…/hosts/<h>/up`; host h the
/// reverse. A rule's subject is the peer at the other end of the link, by its certificate's
/// common name: ingress, the peer that sent it; egress, the peer it goes to.
pub fn access_control(hosts: &[HostSpec]) -> serde_json::Value {
    use serde_json::json;
    let Some(plant) = hosts.first() else {
        return json!({ "enabled": true, "default_permission": "deny" });
    };
    let (mut rules, mut subjects, mut policies) = (Vec::new(), Vec::new(), Vec::new());
    for h in hosts {
        subjects.push(json!({ "id": h.name, "cert_common_names": [h.name] }));
    }
    let mut allow = |id: String, message: &str, flow: &str, key: String, subject: &str| {
        rules.push(json!({
            "id": id, "messages": [message], "flows": [flow],
            "permission": "allow", "key_exprs": [key],
        }));
        policies.push(json!({ "rules": [id], "subjects": [subject] }));
    };
    for h in &hosts[1..] {
        let (down, up) = (
            key("*", &h.name, Direction::Down),
            key("*", &h.name, Direction::Up),
        );
        let (p, r) = (plant.name.as_str(), h.name.as_str());
        // Frames: down from the plant's host to h, up from h to the plant's host.
        allow(format!("{r}-down-in"), "put", "ingress", down.clone(), p);
        allow(format!("{r}-down-out"), "put", "egress", down.clone(), r);
        allow(format!("{r}-up-in"), "put", "ingress", up.clone(), r);
        allow(format!("{r}-up-out"), "put", "egress", up.clone(), p);
        // Subscriptions travel the other way: h subscribes down, the plant's host up.
        allow(
            format!("{r}-sub-down-in"),
            "declare_subscriber",
            "ingress",
            down.clone(),
            r,
        );
        allow(
            format!("{r}-sub-down-out"),
            "declare_subscriber",
            "egress",
            down,
            p,
        );
        allow(
            format!("{r}-sub-up-in"),
            "declare_subscriber",
            "ingress",
            up.clone(),
            p,
        );
        allow(
            format!("{r}-sub-up-out"),
            "declare_subscriber",
            "egress",
            up,
            r,
        );
    }
    json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    })
}

/// This host's TLS material, loaded and checked.
#[derive(Debug)]
pub struct Credentials {
    roots: Arc<RootCertStore>,
    chain: Vec<CertificateDer<'static>>,
    key: PrivateKeyDer<'static>,
}

/// ring, as Zenoh's TLS link has it (rustls deprecates ring's provider for lack of
/// post-quantum key exchange; the probe must offer what Zenoh's listener accepts).
#[allow(deprecated)]
fn provider() -> Arc<rustls::crypto::CryptoProvider> {
    Arc::new(rustls::crypto::ring::default_provider())
}

/// What a certificate calls its holder (its first common name).
fn common_name(der: &CertificateDer<'_>) -> Result<String> {
    let (_, cert) = x509_parser::parse_x509_certificate(der.as_ref())
        .map_err(|e| anyhow!("not an X.509 certificate: {e}"))?;
    let cn = cert.subject().iter_common_name().next();
    Ok(cn.and_then(|c| c.as_str().ok()).unwrap_or("").to_owned())
}

/// Why a certificate was refused, in words.
fn refusal(e: &rustls::Error) -> String {
    use rustls::CertificateError as C;
    match e {
        rustls::Error::InvalidCertificate(c) => match c {
            C::UnknownIssuer | C::BadSignature => {
                "it is not signed by the face's CA (unknown issuer)".to_owned()
            }
            C::Expired | C::ExpiredContext { .. } => "it has expired".to_owned(),
            C::NotValidYet | C::NotValidYetContext { .. } => "it is not valid yet".to_owned(),
            C::NotValidForName | C::NotValidForNameContext { .. } => {
                "it does not name the host's address".to_owned()
            }
            C::Revoked => "it is revoked".to_owned(),
            other => format!("{other:?}"),
        },
        rustls::Error::AlertReceived(alert) => {
            format!("the peer refused this host's certificate (TLS alert {alert:?})")
        }
        other => other.to_string(),
    }
}

impl Credentials {
    /// Load the files and check this host's own certificate as its peers will: it chains to
    /// the face's CA, is valid now, names the host (`spec.name`, its common name, which the
    /// access control matches) and its endpoint's address. Each refusal names the file, the
    /// host and the reason.
    pub fn load(files: &TlsFiles, spec: &HostSpec) -> Result<Self> {
        let name = &spec.name;
        let ca: Vec<CertificateDer<'static>> = CertificateDer::pem_file_iter(&files.ca)
            .and_then(|it| it.collect::<Result<_, _>>())
            .map_err(|e| anyhow!("cannot read the face's CA {}: {e}", files.ca.display()))?;
        let mut roots = RootCertStore::empty();
        for c in ca {
            roots
                .add(c)
                .with_context(|| format!("{} is not a CA certificate", files.ca.display()))?;
        }
        if roots.is_empty() {
            bail!("{} holds no certificate", files.ca.display());
        }
        let chain: Vec<CertificateDer<'static>> = CertificateDer::pem_file_iter(&files.certificate)
            .and_then(|it| it.collect::<Result<_, _>>())
            .map_err(|e| {
                anyhow!(
                    "host `{name}`: cannot read its certificate {}: {e}",
                    files.certificate.display()
                )
            })?;
        let Some(leaf) = chain.first() else {
            bail!(
                "host `{name}`: {} holds no certificate",
                files.certificate.display()
            );
        };
        let key = PrivateKeyDer::from_pem_file(&files.key).map_err(|e| {
            anyhow!(
                "host `{name}`: cannot read its key {}: {e}",
                files.key.display()
            )
        })?;
        let roots = Arc::new(roots);
        let verifier = WebPkiServerVerifier::builder_with_provider(roots.clone(), provider())
            .build()
            .context("the face's CA")?;
        let refused = |why: String| {
            anyhow!(
                "host `{name}`: its certificate {} is refused: {why}",
                files.certificate.display()
            )
        };
        for subject in [spec.address(), name.as_str()] {
            let server = ServerName::try_from(subject.to_owned()).map_err(|e| {
                refused(format!(
                    "`{subject}` is not a name a certificate holds: {e}"
                ))
            })?;
            verifier
                .verify_server_cert(leaf, &chain[1..], &server, &[], UnixTime::now())
                .map_err(|e| match e {
                    rustls::Error::InvalidCertificate(
                        rustls::CertificateError::NotValidForName
                        | rustls::CertificateError::NotValidForNameContext { .. },
                    ) => refused(format!("it does not name `{subject}`")),
                    e => refused(refusal(&e)),
                })?;
        }
        let cn = common_name(leaf).map_err(|e| refused(e.to_string()))?;
        if cn != *name {
            return Err(refused(format!(
                "its common name is `{cn}`, not `{name}` (the access control knows a host by it)"
            )));
        }
        Ok(Self { roots, chain, key })
    }

    /// Try a TLS handshake with `peer` as Zenoh would make it: this host's certificate shown,
    /// the peer's checked against the face's CA, its endpoint's address and its name.
    pub fn probe(&self, peer: &HostSpec) -> Probe {
        match self.try_probe(peer) {
            Ok(p) => p,
            Err(why) => Probe::Refused(format!(
                "host `{}` ({}) is refused: {why}",
                peer.name, peer.endpoint
            )),
        }
    }

    fn try_probe(&self, peer: &HostSpec) -> Result<Probe, String> {
        let Some(address) = peer
            .endpoint
            .strip_prefix("tls/")
            .and_then(|a| a.to_socket_addrs().ok())
            .and_then(|mut a| a.next())
        else {
            return Ok(Probe::Unreachable);
        };
        let Ok(mut socket) = TcpStream::connect_timeout(&address, Duration::from_millis(500))
        else {
            return Ok(Probe::Unreachable);
        };
        let timeout = Some(Duration::from_millis(500));
        socket
            .set_read_timeout(timeout)
            .and_then(|()| socket.set_write_timeout(timeout))
            .map_err(|e| e.to_string())?;
        let config = ClientConfig::builder_with_provider(provider())
            .with_safe_default_protocol_versions()
            .map_err(|e| e.to_string())?
            .with_root_certificates(self.roots.clone())
            .with_client_auth_cert(self.chain.clone(), self.key.clone_key())
            .map_err(|e| format!("this host's own key: {e}"))?;
        let server = ServerName::try_from(peer.address().to_owned()).map_err(|e| e.to_string())?;
        let mut tls = ClientConnection::new(Arc::new(config), server).map_err(|e| e.to_string())?;
        let io =
            |e: std::io::Error| match e.get_ref().and_then(|i| i.downcast_ref::<rustls::Error>()) {
                Some(t) => refusal(t),
                None => format!("the handshake broke off: {e}"),
            };
        while tls.is_handshaking() {
            match tls.complete_io(&mut socket) {
                Ok(_) => {}
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    return Ok(Probe::Unreachable);
                }
                Err(e) => return Err(io(e)),
            }
        }
        // TLS 1.3: the server judges this host's certificate after the client's handshake is
        // done, so its refusal comes as an alert on the first read, a round trip later (the
        // wait is short: the face's greeting waits for it).
        socket
            .set_read_timeout(Some(Duration::from_millis(200)))
            .map_err(|e| e.to_string())?;
        match tls.read_tls(&mut socket) {
            Ok(0) => return Err("it closed the link right after the handshake".into()),
            Ok(_) => tls
                .process_new_packets()
                .map(drop)
                .map_err(|e| refusal(&e))?,
            // Silence: it took the certificate and waits for Zenoh's first message.
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(e) => return Err(io(e)),
        }
        let cn = tls
            .peer_certificates()
            .and_then(|c| c.first())
            .map(common_name)
            .transpose()
            .map_err(|e| e.to_string())?
            .unwrap_or_default();
        tls.send_close_notify();
        let _ = tls.write_tls(&mut socket);
        let _ = socket.flush();
        if cn != peer.name {
            return Err(format!(
                "its certificate's common name is `{cn}`, not `{}`: another host's certificate",
                peer.name
            ));
        }
        Ok(Probe::Accepted)
    }
}

/// What a trial handshake with a peer found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Probe {
    /// Both certificates passed.
    Accepted,
    /// Nothing answers there yet (or not in time).
    Unreachable,
    /// The peer's certificate, or this host's in the peer's eyes, was refused: why, naming
    /// the peer.
    Refused(String),
}

/// A host's link settings and, on TLS, its checked credentials.
#[derive(Debug)]
pub struct HostSecurity {
    pub settings: Vec<(&'static str, String)>,
    /// `zenoh/tls` or `zenoh/tcp`, for `hosts.json`.
    pub transport: &'static str,
    credentials: Option<Credentials>,
    /// Per peer: when to try it next, and the last refusal said.
    peers: Vec<(String, std::time::Instant, Option<String>)>,
}

impl HostSecurity {
    /// Host `spec`'s security on the face of `config`: on TLS its own certificate is checked
    /// here, before any session, and refused naming the reason.
    pub fn open(config: &ValidConfig, spec: &HostSpec) -> Result<Self> {
        let security = Security::of(config, &spec.name);
        let credentials = match &security {
            Security::PlainTcp => None,
            Security::Tls(files) => Some(Credentials::load(files, spec)?),
        };
        Ok(Self {
            settings: security.zenoh_settings(&config.hosts),
            transport: match security {
                Security::PlainTcp => "zenoh/tcp",
                Security::Tls(_) => "zenoh/tls",
            },
            credentials,
            peers: Vec::new(),
        })
    }

    /// While the face waits for `peer`: at most once a second, a trial handshake with it; a
    /// refusal is logged once per reason (naming the peer) and kept. Returns the last refusal.
    pub fn watch(&mut self, peer: &HostSpec) -> Option<&str> {
        let credentials = self.credentials.as_ref()?;
        let now = std::time::Instant::now();
        let i = match self.peers.iter().position(|(n, ..)| *n == peer.name) {
            Some(i) => i,
            None => {
                self.peers.push((peer.name.clone(), now, None));
                self.peers.len() - 1
            }
        };
        let (_, due, last) = &mut self.peers[i];
        if now >= *due {
            *due = now + Duration::from_secs(1);
            match credentials.probe(peer) {
                Probe::Refused(why) => {
                    if last.as_deref() != Some(why.as_str()) {
                        tracing::error!("{why}; waiting for the right host");
                    }
                    *last = Some(why);
                }
                Probe::Accepted => *last = None,
                Probe::Unreachable => {}
            }
        }
        self.peers[i].2.as_deref()
    }
}
