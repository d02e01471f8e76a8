//! Exploration: one AutoGrasp, printed every 50 ms: state, measured right current (mean of the
//! window), right cable tension, normal force on the object and touching units.
//! `cargo run -p cell-sim --example spirob_trace -- 0.03` (diameter, m; 0: a free reach)
use cell_protocol::msg::{SpirobCommand, SpirobState};
use cell_sim::scenario::spirob::Lockstep;

fn main() -> anyhow::Result<()> {
    let d: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.03);
    let mut c = Lockstep::new(Default::default())?;
    let thr = c.calibrate()?;
    println!("threshold {thr:?}");
    let free = d <= 0.0;
    if !free {
        c.place(d, 0.1, true)?;
    }
    c.samples.clear();
    if free {
        // A free reach (diameter 0): the same reach as the calibration's, detector armed.
        c.run_command(SpirobCommand::Reach, SpirobState::Packing, 8000, 0, 1.0)?;
    } else {
        c.run_command(
            SpirobCommand::AutoGrasp,
            SpirobState::Holding,
            8000,
            200,
            1.0,
        )?;
    }
    for w in c.samples.chunks(50) {
        let n = w.len() as f64;
        let i: f64 = w.iter().map(|s| s.current_a[1]).sum::<f64>() / n;
        let il: f64 = w.iter().map(|s| s.current_a[0]).sum::<f64>() / n;
        let s = w[w.len() - 1];
        println!(
            "{:6.3} {:10} i_r {:6.3} i_l {:6.3} T {:5.1}/{:5.1} F {:5.2} units {} tip {:6.1},{:6.1} mm",
            s.t_s,
            format!("{:?}", s.state),
            i,
            il,
            s.truth.tension_n[0],
            s.truth.tension_n[1],
            s.truth.contact_normal_n,
            s.truth.touching_units,
            s.truth.tip_m[0] * 1e3,
            s.truth.tip_m[1] * 1e3
        );
    }
    Ok(())
}
