//! Exploration: feather (tip drag) detection.
use cell_protocol::msg::{SpirobCommand, SpirobState};
use cell_sim::boards::spirob::Feather;
use cell_sim::scenario::spirob::Lockstep;
fn main() -> anyhow::Result<()> {
    let a: Vec<f64> = std::env::args().skip(1).filter_map(|s| s.parse().ok()).collect();
    let (frac, radius) = (a[0], a[1]);
    let ps: Vec<(String, f32)> = std::env::var("PARAMS").unwrap_or_default().split(',').filter_map(|kv| kv.split_once('=')).map(|(k, v)| (k.to_string(), v.parse().unwrap())).collect();
    let mut c = Lockstep::new(Default::default())?;
    for (k, v) in &ps { let _ = c.set_param(k, cell_protocol::msg::ParamValue::F32(*v))?; }
    let thr = c.calibrate()?;
    println!("threshold {thr:?} max {:?}", c.board.controller.calibration_max_a());
    for f in [0.1, 0.2, 0.3, 0.5, 0.8, 1.2] {
        c.send(cell_protocol::msg::Message::SimControl(cell_protocol::msg::SimCommand::ClearObjects))?;
        let cal: Vec<[f64; 2]> = c.samples.iter().filter(|s| s.state == SpirobState::Calibrating).map(|s| s.truth.tip_m).collect();
        let at = cal[((cal.len() as f64) * frac) as usize];
        c.board.rig.set_feather(Some(Feather { at_m: at, radius_m: radius, force_n: f }));
        c.command(SpirobCommand::Pack)?;
        c.run_ms(300)?;
        c.command(SpirobCommand::RetractOnContact(true))?;
        let n0 = c.samples.len();
        let r = c.run_command(SpirobCommand::AutoGrasp, SpirobState::Packing, 6000, 0, 0.0)?;
        let on = c.samples[n0..].iter().position(|s| s.truth.tip_drag_n > 0.0).map(|k| k as f64 * 1e-3);
        let dur = c.samples[n0..].iter().filter(|s| s.truth.tip_drag_n > 0.0).count();
        let st: Vec<String> = r.stages.iter().map(|(s, t)| format!("{s:?}@{t:.2}")).collect();
        println!("F {f} N at {at:?}: drag on {on:?} for {dur} ms, detect {:?} | {}", r.detected_s, st.join(" "));
    }
    Ok(())
}
