//! `longwall-pid-ff`: the whole `longwall` command line, with the `pid-ff` controller
//! registered. `longwall-pid-ff sim pid-ff.toml` runs it in-process; `longwall-pid-ff run
//! pid-ff.toml` as one process per support (started from this binary).

fn main() -> std::process::ExitCode {
    longwall::main_with(custom_controller::registry())
}
