//! The custom controllers of the running binary (`controller.kind = "custom"`): the registry
//! `main_with` was given, and the check that builds every support's controller once
//! before anything runs, so that a bad name or table is refused with its own message.

use std::ffi::OsString;
use std::path::PathBuf;
use std::sync::OnceLock;

use anyhow::{Context, Result};
use control::Registry;
use scenario::ValidConfig;
use scenario::config::ControllerKind;

static REGISTRY: OnceLock<Registry> = OnceLock::new();

/// Set once, by `main_with`, before the command line is dispatched.
pub(crate) fn install(registry: Registry) {
    // A second call (never made by main_with) keeps the first registry.
    let _ = REGISTRY.set(runtime::external::register(registry));
}

/// The binary's custom controllers (in `longwall` itself, only the link to external ones).
pub fn registry() -> &'static Registry {
    static EMPTY: OnceLock<Registry> = OnceLock::new();
    REGISTRY
        .get()
        .unwrap_or_else(|| EMPTY.get_or_init(|| runtime::external::register(Registry::new())))
}

/// Build every support's custom controller once and drop it: the registry's refusal (an unknown
/// name) or the controller's own (a key of its table) before a run directory or a process.
/// For the commands whose controllers are built elsewhere (`run`, `host`: in the support
/// processes; `check`); `sim` builds its own before its run directory.
pub fn preflight(config: &ValidConfig) -> Result<()> {
    if !matches!(
        config.controller.kind,
        ControllerKind::Custom | ControllerKind::External
    ) {
        return Ok(());
    }
    for j in 0..config.face.supports {
        engine::build_controller(config, j, registry())?;
    }
    Ok(())
}

/// How the supervisor starts a support whose controller this binary holds: this executable,
/// `support` and the support's arguments (the runtime's own `longwall-support` knows only the
/// built-in controllers). None for a built-in controller.
pub fn support_command(config: &ValidConfig) -> Result<Option<(PathBuf, Vec<OsString>)>> {
    if config.controller.kind != ControllerKind::Custom {
        return Ok(None);
    }
    let exe = std::env::current_exe().context("cannot locate the running executable")?;
    Ok(Some((exe, vec![OsString::from("support")])))
}
