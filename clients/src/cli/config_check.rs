//! `glance config check FILE` and `glance config defaults`: the shared configuration file of
//! every glance process.
//!
//! `check` reports every problem of the file, not just the first: TOML syntax errors, unknown
//! sections and keys, values of the wrong type, and values out of range (rates, priorities,
//! paths that do not exist, a prefix iceoryx2 cannot use, a camera that looks at itself, …),
//! each on its own line as `FILE:LINE:COL: key.path: message`. Exit status 0 and `FILE: OK`
//! for a valid file, 1 when it has errors, 2 when it cannot be read.

use std::path::{Path, PathBuf};

use anyhow::Context;
use glance::node::Process;
use glance::node::config::{Diagnostic, check, defaults_toml};
use glance::node::process::ExitWith;

/// `glance config …`.
#[derive(clap::Subcommand, Debug)]
pub enum ConfigCommand {
    /// Check a configuration file and list every error with its line and column (exit status
    /// 1 when there are errors); checks every process's sections.
    Check(CheckArgs),
    /// Print the whole configuration file with every key, its default and a one-line comment
    /// (the same as each process's `--print-config`; committed as `docs/glance.toml`).
    Defaults,
}

/// Arguments of `glance config check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// The configuration file (TOML).
    pub file: PathBuf,
}

/// Every problem of the file at `path`, in file order (relative paths in it are checked
/// against its folder).
pub fn diagnostics(path: &Path) -> anyhow::Result<Vec<Diagnostic>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    Ok(check(&text, base, Process::All).diagnostics)
}

/// Runs a `glance config` command.
pub fn run(command: &ConfigCommand) -> anyhow::Result<()> {
    match command {
        ConfigCommand::Defaults => {
            print!("{}", defaults_toml());
            Ok(())
        }
        ConfigCommand::Check(args) => {
            let found = diagnostics(&args.file)?;
            if found.is_empty() {
                println!("{}: OK", args.file.display());
                return Ok(());
            }
            for d in &found {
                println!("{}", d.display(&args.file));
            }
            eprintln!(
                "{}: {} error{}",
                args.file.display(),
                found.len(),
                if found.len() == 1 { "" } else { "s" }
            );
            Err(ExitWith(1).into())
        }
    }
}
