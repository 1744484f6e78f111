//! `longwall-host`: the link between the hosts of a face (started by `longwall run` and
//! `longwall host`).

use clap::Parser;

#[derive(Debug, Parser)]
#[command(
    name = "longwall-host",
    version,
    about = "The Zenoh link between the hosts of a face (started by `longwall run` and `longwall host`)"
)]
enum Role {
    /// Beside the plant: stand in for the supports of the other hosts.
    Gateway(host::gateway::GatewayArgs),
    /// On another host: stand in for the plant for this host's supports.
    Agent(host::agent::AgentArgs),
}

fn main() -> std::process::ExitCode {
    runtime::init_logging();
    runtime::exit_with(match Role::parse() {
        Role::Gateway(args) => host::gateway::main(&args),
        Role::Agent(args) => host::agent::main(&args),
    })
}
