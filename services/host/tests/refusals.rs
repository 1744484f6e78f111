//! `longwall-host` refuses what it cannot do, naming why, before it touches a network or a face.

use std::process::Command;

const HOST: &str = env!("CARGO_BIN_EXE_longwall-host");

fn config(dir: &std::path::Path, hosts: bool) -> std::path::PathBuf {
    let mut c = scenario::presets::face();
    c.face.supports = 4;
    if hosts {
        c.hosts = ["a", "b"]
            .iter()
            .enumerate()
            .map(|(i, name)| scenario::config::HostSpec {
                name: (*name).into(),
                endpoint: format!("tcp/127.0.0.1:{}", 17_000 + i),
                supports: [2 * i, 2 * i + 1],
            })
            .collect();
    }
    let path = dir.join(if hosts { "two.toml" } else { "one.toml" });
    std::fs::write(&path, c.validate().expect("valid").to_toml()).expect("write");
    path
}

fn refused(args: &[&str]) -> String {
    let out = Command::new(HOST).args(args).output().expect("spawn");
    assert!(!out.status.success(), "{args:?} must be refused");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn roles_a_config_does_not_have_are_refused() {
    let dir = std::env::temp_dir().join(format!("longwall-host-refusals-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let (one, two) = (config(&dir, false), config(&dir, true));
    let (one, two) = (one.to_str().expect("utf8"), two.to_str().expect("utf8"));
    let face = ["--face", "refusals"];
    let err = refused(&[&["agent", "--config", one, "--name", "b"], &face[..]].concat());
    assert!(
        err.contains("no host `b`") && err.contains("lists none"),
        "{err}"
    );
    let err = refused(&[&["agent", "--config", two, "--name", "c"], &face[..]].concat());
    assert!(err.contains("no host `c`") && err.contains("a, b"), "{err}");
    let err = refused(&[&["agent", "--config", two, "--name", "a"], &face[..]].concat());
    assert!(err.contains("runs the plant"), "{err}");
    let err = refused(&[&["gateway", "--config", one, "--out", "/tmp"], &face[..]].concat());
    assert!(err.contains("lists no [[hosts]]"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
