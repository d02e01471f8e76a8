//! `cell belt scrape`.

/// Arguments of `cell belt scrape` (not built yet).
#[derive(clap::Args)]
pub struct Args {}

/// Runs `cell belt scrape`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`cell belt scrape` is not built yet")
}
