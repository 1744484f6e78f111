//! Config files, in one place: every process reads a run's config through here, so every one
//! refuses a bad file the same way, naming the file and the field.

use std::path::Path;

use anyhow::{Context, Result};
use scenario::{Config, ValidConfig};

/// Read and parse a config file, not yet validated (the CLI applies its flags first). The
/// files `[hosts_link]` names are taken from the config file's folder when relative, and kept
/// absolute from here on: a run directory's copy of the config names the same files.
pub fn read(path: &Path) -> Result<Config> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read config file {}", path.display()))?;
    let mut config = Config::from_toml(&text)
        .with_context(|| format!("{} is not a valid longwall config", path.display()))?;
    if let Some(link) = &mut config.hosts_link {
        let folder = std::path::absolute(path)
            .ok()
            .and_then(|p| p.parent().map(Path::to_path_buf))
            .unwrap_or_default();
        for file in [&mut link.ca_certificate, &mut link.certificate_dir]
            .into_iter()
            .flatten()
        {
            if !file.is_empty() && Path::new(file.as_str()).is_relative() {
                *file = folder.join(file.as_str()).display().to_string();
            }
        }
    }
    Ok(config)
}

/// Read, parse and validate the config every process of a face shares.
pub fn load(path: &Path) -> Result<ValidConfig> {
    read(path)?
        .validate()
        .with_context(|| format!("{} is not a valid longwall config", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use scenario::config::{HostSpec, HostsLink, LinkTransport};
    use std::path::PathBuf;

    /// A face over two TLS hosts with its files at `ca` and `dir`.
    fn tls_face(ca: &str, dir: &str) -> Config {
        let mut c = scenario::presets::face();
        c.face.supports = 4;
        c.hosts = ["a", "b"]
            .iter()
            .enumerate()
            .map(|(i, n)| HostSpec {
                name: (*n).into(),
                endpoint: format!("tls/10.0.0.{}:7447", i + 1),
                supports: [2 * i, 2 * i + 1],
            })
            .collect();
        c.hosts_link = Some(HostsLink {
            transport: LinkTransport::Tls,
            ca_certificate: Some(ca.into()),
            certificate_dir: Some(dir.into()),
        });
        c
    }

    #[test]
    fn the_links_files_are_taken_from_the_config_files_folder_and_stay_out_of_the_fingerprint() {
        let dir = std::env::temp_dir().join(format!("longwall-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("face.toml");
        std::fs::write(
            &path,
            tls_face("certs/ca.crt", "/etc/longwall/certs").to_toml(),
        )
        .expect("write");
        let read = read(&path);
        let _ = std::fs::remove_dir_all(&dir);
        let read = read.expect("reads");
        let link = read.hosts_link.clone().expect("link");
        let folder = std::path::absolute(&dir).expect("absolute");
        assert_eq!(
            link.ca_certificate.as_deref().map(PathBuf::from),
            Some(folder.join("certs/ca.crt"))
        );
        assert_eq!(link.certificate_dir.as_deref(), Some("/etc/longwall/certs"));
        // Two hosts that keep their files in different places agree on the face.
        let here = read.validate().expect("valid").fingerprint();
        let there = tls_face("/srv/ca.crt", "/srv/certs")
            .validate()
            .expect("valid")
            .fingerprint();
        assert_eq!(here, there);
        let mut other = tls_face("/srv/ca.crt", "/srv/certs");
        other.hosts[1].endpoint = "tls/10.0.0.3:7447".into();
        assert_ne!(other.validate().expect("valid").fingerprint(), there);
    }
}
