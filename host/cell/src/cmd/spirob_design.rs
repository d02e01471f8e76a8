//! `cell spirob design`.

/// Arguments of `cell spirob design` (not built yet).
#[derive(clap::Args)]
pub struct Args {}

/// Runs `cell spirob design`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`cell spirob design` is not built yet")
}
