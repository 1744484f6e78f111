//! Two network namespaces joined by a veth pair: two "hosts" on one machine, for the tests and
//! the benchmark of a face across hosts. Made with `ip` (iproute2, as root) and removed again
//! when the pair is dropped, also when the test or benchmark fails.

use std::ffi::OsStr;
use std::process::Command;

use anyhow::{Context, Result, bail};

/// Which end of the pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    A,
    B,
}

/// Two namespaces `<tag>a`, `<tag>b`, with the addresses 10.`net`.`sub`.1 and .2 on a veth pair.
#[derive(Debug)]
pub struct NetnsPair {
    names: [String; 2],
    veths: [String; 2],
    addresses: [String; 2],
}

fn ip(args: &[&str]) -> Result<()> {
    let out = Command::new("ip").args(args).output().with_context(|| {
        format!(
            "cannot run `ip {}` (is iproute2 installed?)",
            args.join(" ")
        )
    })?;
    if !out.status.success() {
        bail!(
            "`ip {}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(())
}

impl NetnsPair {
    /// Make the pair. `tag` (≤ 10 characters) makes the names unique to the caller; `net` and
    /// `sub` pick a /24 no other pair of the same caller uses.
    pub fn create(tag: &str, net: u8, sub: u8) -> Result<Self> {
        if tag.len() > 10 {
            bail!("netns tag `{tag}` is longer than 10 characters (interface names are ≤ 15)");
        }
        let this = Self {
            names: [format!("{tag}a"), format!("{tag}b")],
            veths: [format!("v{tag}a"), format!("v{tag}b")],
            addresses: [format!("10.{net}.{sub}.1"), format!("10.{net}.{sub}.2")],
        };
        // From here on, a failure leaves nothing: dropping `this` removes what was made.
        for n in &this.names {
            ip(&["netns", "add", n])?;
        }
        let [va, vb] = &this.veths;
        ip(&["link", "add", va, "type", "veth", "peer", "name", vb])?;
        for i in 0..2 {
            let (ns, veth, addr) = (&this.names[i], &this.veths[i], &this.addresses[i]);
            ip(&["link", "set", veth, "netns", ns])?;
            ip(&["-n", ns, "addr", "add", &format!("{addr}/24"), "dev", veth])?;
            ip(&["-n", ns, "link", "set", veth, "up"])?;
            ip(&["-n", ns, "link", "set", "lo", "up"])?;
        }
        Ok(this)
    }

    fn index(side: Side) -> usize {
        match side {
            Side::A => 0,
            Side::B => 1,
        }
    }

    pub fn name(&self, side: Side) -> &str {
        &self.names[Self::index(side)]
    }

    /// The address of `side`'s end of the veth pair.
    pub fn address(&self, side: Side) -> &str {
        &self.addresses[Self::index(side)]
    }

    /// The name of `side`'s end of the veth pair (inside its namespace).
    pub fn veth(&self, side: Side) -> &str {
        &self.veths[Self::index(side)]
    }

    /// `program args...` to run inside `side`'s namespace (`ip netns exec` execs it, so the
    /// child's pid is the program's).
    pub fn command(&self, side: Side, program: impl AsRef<OsStr>) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", self.name(side)]).arg(program);
        c
    }

    /// Take `side`'s end of the link down: its packets stop, its sockets stay open.
    pub fn link_down(&self, side: Side) -> Result<()> {
        let i = Self::index(side);
        ip(&["-n", &self.names[i], "link", "set", &self.veths[i], "down"])
    }
}

impl Drop for NetnsPair {
    fn drop(&mut self) {
        // Deleting a namespace deletes the veth end inside it, and with it the pair.
        for n in &self.names {
            let _ = ip(&["netns", "del", n]);
        }
        let _ = ip(&["link", "del", &self.veths[0]]);
    }
}
