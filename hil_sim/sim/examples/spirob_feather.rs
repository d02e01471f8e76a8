//! The lightest tip drag the default parameters detect: a feather half way along the free reach,
//! drag forces from 0.1 N up, feather mode on.
//! `cargo run -p cell-sim --example spirob_feather`
use cell_protocol::msg::{SpirobCommand, SpirobState};
use cell_sim::boards::spirob::Feather;
use cell_sim::scenario::spirob::Lockstep;

fn main() -> anyhow::Result<()> {
    for seed in 1..=3u64 {
        let mut c = Lockstep::new(cell_physics::spirob_station::StationParams {
            seed,
            ..Default::default()
        })?;
        c.calibrate()?;
        let path = c.calibration_tip_path_m();
        let at = path[path.len() / 2];
        c.command(SpirobCommand::RetractOnContact(true))?;
        for force_n in [0.1, 0.2, 0.3, 0.4, 0.5] {
            c.board.rig.set_feather(Some(Feather {
                at_m: at,
                radius_m: 0.01,
                force_n,
            }));
            let r = c.run_command(
                SpirobCommand::AutoGrasp,
                SpirobState::Packing,
                8_000,
                300,
                0.0,
            )?;
            println!(
                "seed {seed} drag {force_n:.1} N: detected {}",
                r.detected_s.map_or("no".into(), |t| format!("at {t:.3} s"))
            );
        }
    }
    Ok(())
}
