//! Exploration: distribution of the calibration maximum over noise seeds, per filter cut-off.
use cell_physics::spirob_station::StationParams;
use cell_protocol::msg::ParamValue;
use cell_sim::scenario::spirob::Lockstep;
fn main() -> anyhow::Result<()> {
    let n: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(10);
    for fc in [5.0f32, 10.0, 20.0, 60.0] {
        let mut maxes = Vec::new();
        for seed in 0..n {
            let p = StationParams { seed: 1000 + 2 * seed, ..Default::default() };
            let mut c = Lockstep::new(p)?;
            let _ = c.set_param("current_filter_cutoff", ParamValue::F32(fc))?;
            c.calibrate()?;
            maxes.push(c.board.controller.calibration_max_a().unwrap_or(f32::NAN));
        }
        maxes.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!("fc {fc:4}: calibration max over {n} seeds: min {:.4} median {:.4} max {:.4}", maxes[0], maxes[maxes.len() / 2], maxes[maxes.len() - 1]);
    }
    Ok(())
}
