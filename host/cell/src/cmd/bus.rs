//! `cell bus`.

/// Arguments of `cell bus` (not built yet).
#[derive(clap::Args)]
pub struct Args {}

/// Runs `cell bus`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`cell bus` is not built yet")
}
