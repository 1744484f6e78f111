//! `longwall certs DIR`: the certificates of a first deployment of a face across hosts: a CA
//! of the face's own and, per host, a certificate and key it signs. Each certificate's common
//! name is the host's name (Zenoh's access control knows a host by it), and it names the host
//! and its endpoint's address (what a peer checks on connecting). A mine with its own PKI
//! issues the same from its CA instead (docs/security.md).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use rcgen::{
    BasicConstraints, CertificateParams, DistinguishedName, DnType, ExtendedKeyUsagePurpose, IsCa,
    Issuer, KeyPair, KeyUsagePurpose,
};

#[derive(Debug, Args)]
pub struct CertsArgs {
    /// Where to write ca.crt, ca.key, and <host>.crt, <host>.key per host.
    pub dir: PathBuf,
    /// The hosts, each `NAME` or `NAME=ADDRESS` (the address its endpoint listens on); with
    /// `--config`, the config's [[hosts]] instead.
    #[arg(long, value_delimiter = ',', required_unless_present = "config")]
    pub hosts: Vec<String>,
    /// Take the hosts' names and addresses from this config's [[hosts]].
    #[arg(long, conflicts_with = "hosts")]
    pub config: Option<PathBuf>,
    /// How long the certificates are valid, days from now.
    #[arg(long, default_value_t = 365)]
    pub days: u32,
    /// Sign with the CA already in DIR (ca.crt and ca.key) rather than make a new one: a host
    /// added to a running deployment.
    #[arg(long)]
    pub reuse_ca: bool,
    /// Replace a CA already in DIR (every host's certificate must then be made anew).
    #[arg(long, conflicts_with = "reuse_ca")]
    pub force: bool,
}

/// One host to certify.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HostName {
    pub name: String,
    pub address: Option<String>,
}

impl HostName {
    fn parse(entry: &str) -> Result<Self> {
        let (name, address) = match entry.split_once('=') {
            Some((n, a)) => (n.trim(), Some(a.trim().to_owned())),
            None => (entry.trim(), None),
        };
        let fine = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if !fine {
            bail!(
                "--hosts: `{entry}` is not NAME or NAME=ADDRESS (a host name is letters, digits, - and _)"
            );
        }
        if address.as_deref() == Some("") {
            bail!("--hosts: `{entry}` has an empty address");
        }
        Ok(Self {
            name: name.to_owned(),
            address,
        })
    }
}

pub fn run(args: &CertsArgs) -> Result<std::process::ExitCode> {
    let hosts = match &args.config {
        Some(path) => {
            let config = runtime::config::load(path)?;
            if config.hosts.is_empty() {
                bail!("{} lists no [[hosts]]", path.display());
            }
            config
                .hosts
                .iter()
                .map(|h| HostName {
                    name: h.name.clone(),
                    address: Some(h.address().to_owned()),
                })
                .collect()
        }
        None => args
            .hosts
            .iter()
            .map(|h| HostName::parse(h))
            .collect::<Result<Vec<_>>>()?,
    };
    if !args.reuse_ca && !args.force && args.dir.join("ca.key").exists() {
        bail!(
            "{} already holds a CA (ca.key): --reuse-ca signs with it, --force replaces it (and with it every host's trust)",
            args.dir.display()
        );
    }
    make(&args.dir, &hosts, args.days, args.reuse_ca)?;
    for h in &hosts {
        println!(
            "{}: {}.crt, {}.key{}",
            h.name,
            h.name,
            h.name,
            h.address
                .as_ref()
                .map(|a| format!(" (names {} and {a})", h.name))
                .unwrap_or_default()
        );
    }
    println!(
        "in {}: ca.crt goes to every host, <host>.crt and <host>.key to that host only; keep ca.key off the face",
        args.dir.display()
    );
    Ok(std::process::ExitCode::SUCCESS)
}

/// Into `dir`: a CA (or the one there, `reuse_ca`) and a certificate and key per host, valid
/// for `days` from now.
pub fn make(dir: &Path, hosts: &[HostName], days: u32, reuse_ca: bool) -> Result<()> {
    if days == 0 {
        bail!("--days must be at least 1");
    }
    if hosts.is_empty() {
        bail!("--hosts: name at least one host");
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot make {}", dir.display()))?;
    let until = time::OffsetDateTime::now_utc() + time::Duration::days(i64::from(days));
    let ca = if reuse_ca {
        read_ca(dir)?
    } else {
        make_ca(dir, until)?
    };
    for h in hosts {
        write_host(dir, h, &ca, until)?;
    }
    Ok(())
}

fn make_ca(dir: &Path, until: time::OffsetDateTime) -> Result<Issuer<'static, KeyPair>> {
    let key = KeyPair::generate()?;
    let mut params = CertificateParams::default();
    params.distinguished_name = DistinguishedName::new();
    params
        .distinguished_name
        .push(DnType::CommonName, "longwall face CA");
    params.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    params.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
    params.not_after = until;
    let cert = params.self_signed(&key)?;
    write(&dir.join("ca.crt"), &cert.pem(), false)?;
    write(&dir.join("ca.key"), &key.serialize_pem(), true)?;
    Ok(Issuer::new(params, key))
}

fn read_ca(dir: &Path) -> Result<Issuer<'static, KeyPair>> {
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read_to_string(&path)
            .with_context(|| format!("--reuse-ca: cannot read {}", path.display()))
    };
    let key = KeyPair::from_pem(&read("ca.key")?).context("ca.key")?;
    Issuer::from_ca_cert_pem(&read("ca.crt")?, key).context("ca.crt")
}

fn write_host(
    dir: &Path,
    host: &HostName,
    ca: &Issuer<'_, KeyPair>,
    until: time::OffsetDateTime,
) -> Result<()> {
    let mut names = vec![host.name.clone()];
    names.extend(host.address.iter().filter(|a| **a != host.name).cloned());
    let mut params = CertificateParams::new(names)
        .with_context(|| format!("host `{}`: a name its certificate cannot hold", host.name))?;
    params.distinguished_name = DistinguishedName::new();
    params
        .distinguished_name
        .push(DnType::CommonName, host.name.as_str());
    params.is_ca = IsCa::ExplicitNoCa;
    params.key_usages = vec![
        KeyUsagePurpose::DigitalSignature,
        KeyUsagePurpose::KeyEncipherment,
    ];
    // Each host is both: it listens for its peers and connects to the plant's host.
    params.extended_key_usages = vec![
        ExtendedKeyUsagePurpose::ServerAuth,
        ExtendedKeyUsagePurpose::ClientAuth,
    ];
    params.not_after = until;
    let key = KeyPair::generate()?;
    let cert = params.signed_by(&key, ca)?;
    write(&dir.join(format!("{}.crt", host.name)), &cert.pem(), false)?;
    write(
        &dir.join(format!("{}.key", host.name)),
        &key.serialize_pem(),
        true,
    )
}

/// Write `text` to `path`; a key readable by its owner only.
fn write(path: &Path, text: &str, secret: bool) -> Result<()> {
    let mut options = std::fs::OpenOptions::new();
    options.write(true).create(true).truncate(true);
    if secret {
        use std::os::unix::fs::OpenOptionsExt;
        options.mode(0o600);
    }
    let mut file = options
        .open(path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    if secret {
        use std::os::unix::fs::PermissionsExt;
        // Also when the file was there before, with other modes.
        file.set_permissions(std::fs::Permissions::from_mode(0o600))
            .with_context(|| format!("cannot restrict {}", path.display()))?;
    }
    file.write_all(text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn host_entries_are_a_name_and_an_optional_address() {
        assert_eq!(
            HostName::parse("b=10.0.0.2").expect("parses"),
            HostName {
                name: "b".into(),
                address: Some("10.0.0.2".into())
            }
        );
        assert_eq!(HostName::parse("a").expect("parses").address, None);
        assert!(HostName::parse("a b").is_err());
        assert!(HostName::parse("=10.0.0.1").is_err());
        assert!(HostName::parse("a=").is_err());
    }
}
