//! `longwall`: the command line of the longwall simulator and runtime.

fn main() -> std::process::ExitCode {
    longwall::main_with(control::Registry::new())
}
