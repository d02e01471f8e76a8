//! `cell spirob`.

/// Arguments of `cell spirob` (not built yet).
#[derive(clap::Args)]
pub struct Args {}

/// Runs `cell spirob`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`cell spirob` is not built yet")
}
