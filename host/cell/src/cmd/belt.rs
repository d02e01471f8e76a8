//! `cell belt`: shape detection (`detect`, vision) and scraping (`scrape`, wrist board over the bus).

use clap::Subcommand;

/// Arguments of `cell belt`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: BeltCommand,
}

#[derive(Subcommand)]
enum BeltCommand {
    /// Detect the belt's shape and grasp points in an RGB-D frame or a point cloud.
    Detect(super::belt_detect::Args),
    /// Scrape the top layer off the bobbin under admittance control on the wrist F/T board.
    Scrape(super::belt_scrape::Args),
}

/// Runs `cell belt`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        BeltCommand::Detect(a) => super::belt_detect::run(a),
        BeltCommand::Scrape(a) => super::belt_scrape::run(a),
    }
}
