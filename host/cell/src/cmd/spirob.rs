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
    /// Grasp an object with the automatic strategy (reach, contact, wrap, grasp, hold) over the bus, or
    /// touch it and retract (--feather); writes the currents plot (the paper's Fig. 5) and the outcome.
    Grasp(super::spirob_grasp::Args),
}

/// Runs `cell spirob`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        SpirobCommand::Design(a) => super::spirob_design::run(a),
        SpirobCommand::Grasp(a) => super::spirob_grasp::run(a),
    }
}
