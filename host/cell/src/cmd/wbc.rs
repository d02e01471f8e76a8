//! `cell wbc`.

/// Arguments of `cell wbc` (not built yet).
#[derive(clap::Args)]
pub struct Args {}

/// Runs `cell wbc`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`cell wbc` is not built yet")
}
