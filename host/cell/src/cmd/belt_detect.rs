//! `cell belt detect`.

/// Arguments of `cell belt detect` (not built yet).
#[derive(clap::Args)]
pub struct Args {}

/// Runs `cell belt detect`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`cell belt detect` is not built yet")
}
