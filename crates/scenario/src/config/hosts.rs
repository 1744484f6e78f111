//! `[[hosts]]`: where a face's support controllers run when it spans several machines. Each
//! host has a name, the Zenoh endpoint it listens on, and the range of supports it runs. The
//! first host listed runs the plant (`longwall run`); every other joins with `longwall host`.
//! No `[[hosts]]` means one host: the whole face on the machine of `longwall run`.
//!
//! `[hosts_link]` says how the hosts' link is secured (docs/security.md): `tls/` endpoints, a
//! CA of the face's and a certificate and key per host; or `tcp/` endpoints, said outright with
//! `transport = "plain-tcp"` unless every host is on loopback (one machine, where iceoryx2's own
//! files are no better guarded than a loopback socket).

use std::ops::RangeInclusive;

use serde::{Deserialize, Serialize};

use super::error::{ConfigError, invalid};

/// One machine of a face.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HostSpec {
    /// What the host is called in logs and errors, and on `longwall host --name`.
    pub name: String,
    /// The Zenoh endpoint this host listens on, `tls/<address>:<port>` (or `tcp/` for plain
    /// TCP); the other hosts connect to the first host's.
    pub endpoint: String,
    /// First and last support this host runs (inclusive).
    pub supports: [usize; 2],
}

impl HostSpec {
    /// The endpoint's address without its transport and port (`10.0.0.2`, `b.face.mine`): what
    /// the host's certificate must name besides the host.
    pub fn address(&self) -> &str {
        let rest = self.endpoint.split_once('/').map_or("", |(_, r)| r);
        let host = rest.rsplit_once(':').map_or(rest, |(h, _)| h);
        host.trim_start_matches('[').trim_end_matches(']')
    }

    /// The endpoint is `tls/`.
    pub fn is_tls(&self) -> bool {
        self.endpoint.starts_with("tls/")
    }

    pub fn range(&self) -> RangeInclusive<usize> {
        self.supports[0]..=self.supports[1]
    }

    /// The supports just beyond this host's range on a face of `n` supports: their estimates
    /// come from the neighbouring hosts.
    pub fn beyond(&self, n: usize) -> Vec<usize> {
        let [first, last] = self.supports;
        [first.checked_sub(1), Some(last + 1).filter(|&j| j < n)]
            .into_iter()
            .flatten()
            .collect()
    }
}

/// `[hosts_link]`: how the hosts' link is secured.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HostsLink {
    #[serde(default)]
    pub transport: LinkTransport,
    /// The face's CA (PEM): every host's certificate must chain to it, and nothing else is
    /// trusted. A relative path is taken from the config file's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ca_certificate: Option<String>,
    /// Where each host finds its own `<name>.crt` and `<name>.key` (PEM; `longwall certs` makes
    /// them). Relative: from the config file's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate_dir: Option<String>,
}

/// What the link between hosts runs on.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum LinkTransport {
    /// Mutual TLS: both ends show a certificate of the face's CA naming them; each host may
    /// publish only on its own keys.
    #[default]
    Tls,
    /// Plain TCP: no authentication, no encryption. Anyone on the network can read every frame
    /// and, knowing one header, join the face.
    PlainTcp,
}

/// Every endpoint on loopback: `127.0.0.0/8`, `::1` or `localhost`.
fn on_loopback(hosts: &[HostSpec]) -> bool {
    hosts.iter().all(|h| {
        let a = h.address();
        a == "localhost"
            || a.parse::<std::net::IpAddr>()
                .is_ok_and(|ip| ip.is_loopback())
    })
}

/// The endpoints and `[hosts_link]` agree: TLS with its files, or plain TCP said outright (or
/// on loopback).
pub(super) fn check_link(hosts: &[HostSpec], link: Option<&HostsLink>) -> Result<(), ConfigError> {
    let Some(first) = hosts.first() else {
        return Ok(());
    };
    let tls = first.is_tls();
    if let Some(i) = hosts.iter().position(|h| h.is_tls() != tls) {
        return Err(invalid(
            &format!("hosts[{i}].endpoint"),
            format!(
                "`{}` is not of the transport of hosts[0] (`{}`): a face's hosts all speak TLS or all plain TCP",
                hosts[i].endpoint, first.endpoint
            ),
        ));
    }
    let transport = link.map(|l| l.transport).unwrap_or_default();
    if !tls {
        if transport == LinkTransport::PlainTcp || on_loopback(hosts) {
            return Ok(());
        }
        let i = hosts
            .iter()
            .position(|h| !on_loopback(std::slice::from_ref(h)))
            .unwrap_or(0);
        return Err(invalid(
            &format!("hosts[{i}].endpoint"),
            format!(
                "`{}` is plain TCP off loopback: anyone on that network can read the face's frames and join it. Use `tls/` endpoints with [hosts_link] ca_certificate and certificate_dir (`longwall certs DIR --hosts ...` makes them), or accept it with `transport = \"plain-tcp\"` in [hosts_link]",
                hosts[i].endpoint
            ),
        ));
    }
    if transport == LinkTransport::PlainTcp {
        return Err(invalid(
            "hosts_link.transport",
            "\"plain-tcp\" with `tls/` endpoints: say \"tls\" (or leave it out), or give `tcp/` endpoints",
        ));
    }
    let needs = "the `tls/` endpoints need it (`longwall certs DIR --hosts ...` makes a CA and a certificate per host)";
    let Some(link) = link else {
        return Err(invalid(
            "hosts_link",
            format!("missing: {needs}; set ca_certificate and certificate_dir"),
        ));
    };
    for (field, value) in [
        ("hosts_link.ca_certificate", &link.ca_certificate),
        ("hosts_link.certificate_dir", &link.certificate_dir),
    ] {
        if value.as_deref().is_none_or(str::is_empty) {
            return Err(invalid(field, format!("missing: {needs}")));
        }
    }
    Ok(())
}

/// A host name is a label in service names and file names: letters, digits, `-` and `_`.
fn check_name(field: &str, name: &str) -> Result<(), ConfigError> {
    let fine = !name.is_empty()
        && name.len() <= 32
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if fine {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("`{name}` is not a host name (1..=32 of letters, digits, - and _)"),
        ))
    }
}

/// `tls/<address>:<port>` or `tcp/<address>:<port>`, the transports the build carries.
fn check_endpoint(field: &str, endpoint: &str) -> Result<(), ConfigError> {
    let Some(address) = endpoint
        .strip_prefix("tls/")
        .or_else(|| endpoint.strip_prefix("tcp/"))
    else {
        return Err(invalid(
            field,
            format!(
                "`{endpoint}` is not a Zenoh TLS or TCP endpoint (`tls/<address>:<port>`, `tcp/<address>:<port>`)"
            ),
        ));
    };
    let port = address
        .rsplit_once(':')
        .filter(|(host, _)| !host.is_empty())
        .and_then(|(_, port)| port.parse::<u16>().ok())
        .filter(|&p| p != 0);
    match port {
        Some(_) => Ok(()),
        None => Err(invalid(
            field,
            format!("`{endpoint}` needs an address and a port in 1..=65535 (`tls/10.0.0.1:7447`)"),
        )),
    }
}

/// The hosts split the face into consecutive ranges, in order, each support on exactly one.
pub(super) fn check(hosts: &[HostSpec], n: usize) -> Result<(), ConfigError> {
    if hosts.is_empty() {
        return Ok(());
    }
    if hosts.len() == 1 {
        return Err(invalid(
            "hosts",
            "one host is the default: list two or more, or none",
        ));
    }
    let mut next = 0;
    for (i, h) in hosts.iter().enumerate() {
        check_name(&format!("hosts[{i}].name"), &h.name)?;
        check_endpoint(&format!("hosts[{i}].endpoint"), &h.endpoint)?;
        if let Some(j) = hosts[..i].iter().position(|o| o.name == h.name) {
            return Err(invalid(
                &format!("hosts[{i}].name"),
                format!("`{}` is already the name of hosts[{j}]", h.name),
            ));
        }
        if let Some(j) = hosts[..i].iter().position(|o| o.endpoint == h.endpoint) {
            return Err(invalid(
                &format!("hosts[{i}].endpoint"),
                format!("`{}` is already the endpoint of hosts[{j}]", h.endpoint),
            ));
        }
        let [first, last] = h.supports;
        let field = format!("hosts[{i}].supports");
        if first != next {
            return Err(invalid(
                &field,
                format!(
                    "must start at support {next} (the hosts take consecutive ranges in order), got {first}"
                ),
            ));
        }
        if last < first || last >= n {
            return Err(invalid(
                &field,
                format!(
                    "[{first}, {last}] is not a range of the face's supports 0..={}",
                    n - 1
                ),
            ));
        }
        next = last + 1;
    }
    if next != n {
        return Err(invalid(
            "hosts",
            format!(
                "supports {next}..={} run on no host; the last host must end at support {}",
                n - 1,
                n - 1
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::presets;

    fn two_hosts(a: [usize; 2], b: [usize; 2]) -> Config {
        let mut c = presets::by_name("face").expect("preset");
        c.face.supports = 10;
        c.hosts = vec![
            HostSpec {
                name: "left".into(),
                endpoint: "tcp/10.0.0.1:7447".into(),
                supports: a,
            },
            HostSpec {
                name: "right".into(),
                endpoint: "tcp/10.0.0.2:7447".into(),
                supports: b,
            },
        ];
        c.hosts_link = Some(HostsLink {
            transport: LinkTransport::PlainTcp,
            ..HostsLink::default()
        });
        c
    }

    /// `two_hosts` on `tls/` endpoints with its files.
    fn two_tls_hosts() -> Config {
        let mut c = two_hosts([0, 3], [4, 9]);
        for h in &mut c.hosts {
            h.endpoint = h.endpoint.replace("tcp/", "tls/");
        }
        c.hosts_link = Some(HostsLink {
            transport: LinkTransport::Tls,
            ca_certificate: Some("certs/ca.crt".into()),
            certificate_dir: Some("certs".into()),
        });
        c
    }

    #[test]
    fn tls_endpoints_need_the_cas_and_the_hosts_files() {
        let c = two_tls_hosts().validate().expect("valid");
        assert!(c.hosts.iter().all(HostSpec::is_tls));
        assert_eq!(c.hosts[1].address(), "10.0.0.2");
        let mut c = two_tls_hosts();
        c.hosts_link = None;
        assert!(refusal(c).contains("`hosts_link`"));
        for field in ["ca_certificate", "certificate_dir"] {
            let mut c = two_tls_hosts();
            if let Some(l) = &mut c.hosts_link {
                match field {
                    "ca_certificate" => l.ca_certificate = None,
                    _ => l.certificate_dir = Some(String::new()),
                }
            }
            assert!(
                refusal(c).contains(&format!("hosts_link.{field}")),
                "{field}"
            );
        }
        let mut c = two_tls_hosts();
        if let Some(l) = &mut c.hosts_link {
            l.transport = LinkTransport::PlainTcp;
        }
        assert!(refusal(c).contains("hosts_link.transport"));
    }

    #[test]
    fn plain_tcp_off_loopback_is_refused_unless_said_and_names_the_fix() {
        let mut c = two_hosts([0, 3], [4, 9]);
        c.hosts_link = None;
        let why = refusal(c);
        assert!(why.contains("hosts[0].endpoint"), "{why}");
        assert!(why.contains("tls/") && why.contains("plain-tcp"), "{why}");
        let mut c = two_hosts([0, 3], [4, 9]);
        c.hosts_link = None;
        c.hosts[0].endpoint = "tcp/127.0.0.1:7447".into();
        assert!(refusal(c).contains("hosts[1].endpoint"));
        let mut c = two_hosts([0, 3], [4, 9]);
        c.hosts_link = None;
        c.hosts[0].endpoint = "tcp/127.0.0.1:7447".into();
        c.hosts[1].endpoint = "tcp/[::1]:7448".into();
        assert_eq!(c.hosts[1].address(), "::1");
        c.validate().expect("loopback needs no word");
        let mut c = two_tls_hosts();
        c.hosts[1].endpoint = "tcp/10.0.0.2:7447".into();
        assert!(refusal(c).contains("hosts[1].endpoint"));
    }

    fn refusal(c: Config) -> String {
        c.validate().expect_err("must be refused").to_string()
    }

    #[test]
    fn consecutive_ranges_that_cover_the_face_pass() {
        let c = two_hosts([0, 3], [4, 9]).validate().expect("valid");
        assert_eq!(c.local_supports(0), 0..=3);
        assert_eq!(c.local_supports(1), 4..=9);
        assert_eq!(c.host("right").map(|(i, _)| i), Some(1));
    }

    #[test]
    fn a_hosts_neighbours_are_the_supports_just_beyond_its_range() {
        let c = two_hosts([0, 3], [4, 9]);
        assert_eq!(c.hosts[0].beyond(10), vec![4]);
        assert_eq!(c.hosts[1].beyond(10), vec![3]);
        let one = HostSpec {
            supports: [5, 5],
            ..c.hosts[1].clone()
        };
        assert_eq!(one.beyond(10), vec![4, 6]);
    }

    #[test]
    fn gaps_overlaps_and_short_ranges_are_refused_by_field() {
        assert!(refusal(two_hosts([0, 3], [5, 9])).contains("hosts[1].supports"));
        assert!(refusal(two_hosts([0, 3], [3, 9])).contains("hosts[1].supports"));
        assert!(refusal(two_hosts([1, 3], [4, 9])).contains("hosts[0].supports"));
        assert!(refusal(two_hosts([0, 3], [4, 10])).contains("hosts[1].supports"));
        assert!(refusal(two_hosts([0, 3], [4, 8])).contains("`hosts`"));
    }

    #[test]
    fn names_and_endpoints_are_checked() {
        let mut c = two_hosts([0, 3], [4, 9]);
        c.hosts[1].name = "left".into();
        assert!(refusal(c).contains("hosts[1].name"));
        let mut c = two_hosts([0, 3], [4, 9]);
        c.hosts[0].endpoint = "udp/10.0.0.1:7447".into();
        assert!(refusal(c).contains("hosts[0].endpoint"));
        let mut c = two_hosts([0, 3], [4, 9]);
        c.hosts[1].endpoint = "tcp/10.0.0.2".into();
        assert!(refusal(c).contains("hosts[1].endpoint"));
        let mut c = two_hosts([0, 3], [4, 9]);
        c.hosts[1].name = "a b".into();
        assert!(refusal(c).contains("hosts[1].name"));
    }

    #[test]
    fn a_face_without_hosts_prints_as_before() {
        let c = presets::by_name("face").expect("preset");
        assert!(!c.to_toml().contains("hosts"));
        let spread = two_hosts([0, 3], [4, 9]);
        let back: Config = toml::from_str(&spread.to_toml()).expect("parses");
        assert_eq!(back.hosts, spread.hosts);
    }
}
