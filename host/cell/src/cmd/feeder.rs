//! `cell feeder`.

/// Arguments of `cell feeder` (not built yet).
#[derive(clap::Args)]
pub struct Args {}

/// Runs `cell feeder`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`cell feeder` is not built yet")
}
