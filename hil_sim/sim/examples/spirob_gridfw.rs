//! Exploration: AutoGrasp outcome over a grid of object positions, firmware in the loop.
//! args: diameter x0 x1 y0 y1 n
use cell_physics::spirob_station::fixed_object;
use cell_protocol::msg::{ParamValue, SpirobCommand, SpirobState};
use cell_sim::scenario::spirob::Lockstep;

fn main() -> anyhow::Result<()> {
    let a: Vec<f64> = std::env::args().skip(1).filter_map(|s| s.parse().ok()).collect();
    let (d, x0, x1, y0, y1, n) = (a[0], a[1], a[2], a[3], a[4], a[5] as usize);
    let ps: Vec<(String, f32)> = std::env::var("PARAMS").unwrap_or_default().split(',').filter_map(|kv| kv.split_once('=')).map(|(k, v)| (k.to_string(), v.parse().unwrap())).collect();
    let fresh = || -> anyhow::Result<Lockstep> { let mut c = Lockstep::new(Default::default())?; for (k, v) in &ps { let _ = c.set_param(k, ParamValue::F32(*v))?; } Ok(c) };
    let mut base = fresh()?;
    let thr = base.calibrate()?;
    println!("d {} mm threshold {thr:?}; cell: detect-touch (s) / units / normal N", d * 1e3);
    let xs: Vec<f64> = (0..n).map(|i| x0 + (x1 - x0) * i as f64 / (n - 1) as f64).collect();
    print!("{:>6}", "");
    for x in &xs { print!("{:>14.0}", x * 1e3); }
    println!();
    for iy in (0..n).rev() {
        let y = y0 + (y1 - y0) * iy as f64 / (n - 1) as f64;
        print!("{:6.0}", y * 1e3);
        for &x in &xs {
            let mut c = fresh()?;
            let _ = c.set_param("contact_threshold", ParamValue::F32(thr.unwrap_or(0.0)))?;
            c.board.rig.set_object_specs(vec![fixed_object(d, 0.1, [x, y])])?;
            let outl = c.board.rig.station().body().unit_outlines_m();
            let r = d / 2.0 + 0.002;
            if outl.iter().flatten().any(|p| (p[0] - x).hypot(p[1] - y) < r) { print!("{:>14}", "x"); continue; }
            c.command(SpirobCommand::Pack)?;
            if c.run_ms(300).is_err() { print!("{:>14}", "x"); continue; }
            if let Ok(mu) = std::env::var("RELEASE").unwrap_or_default().parse::<f64>() { c.release_when(Some(SpirobState::Grasping), mu); }
            let cell = match c.run_command(SpirobCommand::AutoGrasp, SpirobState::Holding, 6000, 300, 1.0) {
                Err(_) => "E".to_string(),
                Ok(r) => {
                    if r.first_touch_s.is_none() { ".".into() }
                    else if r.final_state != SpirobState::Holding { format!("{:?}", r.final_state).chars().take(4).collect() }
                    else {
                        let load: f64 = std::env::var("LOAD").ok().and_then(|s| s.parse().ok()).unwrap_or(2.0);
                        let l = c.load_test(load, 200, 800).map(|l| if l.displacement_m < 0.005 { "H".to_string() } else { format!("{:.0}", (l.displacement_m * 1e3).min(99.0)) }).unwrap_or("E".into());
                        format!("{:.1}/{}/{:.0}/{l}", r.detected_s.unwrap_or(f64::NAN) - r.first_touch_s.unwrap_or(0.0), r.end.touching_units, r.end.contact_normal_n)
                    }
                }
            };
            print!("{cell:>14}");
        }
        println!();
    }
    Ok(())
}
