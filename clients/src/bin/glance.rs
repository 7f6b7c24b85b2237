//! `glance`: the command-line tool (demo, monitor, slip models, experiments).

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    glance::node::process::run_main("glance", "warn", || {
        glance_client::cli::run(glance_client::cli::Cli::parse())
    })
}
