//! `cell spirob`: the spiral design tool (`design`) and the station over the bus (`grasp`).

use clap::Subcommand;

/// Arguments of `cell spirob`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: SpirobCommand,
}

#[derive(Subcommand)]
enum SpirobCommand {
    /// Design a SpiRob body from the logarithmic spiral: unit table, STL, SVG drawings.
    Design(super::spirob_design::Args),
}

/// Runs `cell spirob`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        SpirobCommand::Design(a) => super::spirob_design::run(a),
    }
}
