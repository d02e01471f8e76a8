//! Exploration: calibrate, then AutoGrasp an object; prints the stage times and the truth.
use cell_protocol::msg::{SpirobCommand, SpirobState};
use cell_sim::scenario::spirob::{Lockstep, Sample};

fn show(samples: &[Sample], t0: f64) {
    let mut last = None;
    for (k, s) in samples.iter().enumerate() {
        if last != Some((s.state, s.contact)) || k % 250 == 0 {
            println!("{:7.3} s  {:?} contact={} i=[{:.3}, {:.3}] normal {:.2} N units {} T=[{:.2},{:.2}] tip [{:.3},{:.3}]", s.t_s - t0, s.state, s.contact, s.current_a[0], s.current_a[1], s.truth.contact_normal_n, s.truth.touching_units, s.truth.tension_n[0], s.truth.tension_n[1], s.truth.tip_m[0], s.truth.tip_m[1]);
            last = Some((s.state, s.contact));
        }
    }
}

fn main() -> anyhow::Result<()> {
    let d: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.03);
    let mut c = Lockstep::new(Default::default())?;
    c.command(SpirobCommand::Pack)?;
    c.run_ms(50)?;
    println!(
        "state {:?} drives {:?} acks {:?}",
        c.board.controller.state(),
        c.board.rig.drives(),
        c.acks
    );
    c.run_ms(300)?;
    c.command(SpirobCommand::Calibrate)?;
    for _ in 0..5 {
        c.run_ms(1)?;
        let st = c.board.rig.station();
        println!(
            "state {:?} drives {:?} angle {:.4} fb {:?}",
            c.board.controller.state(),
            c.board.rig.drives(),
            st.motor(spirob_design::Side::Right).angle_rad,
            c.board.rig.feedback_frames()
        );
    }
    let thr = c.calibrate()?;
    show(&c.samples, 0.0);
    println!("threshold {thr:?} A");
    c.place(d, 0.1, true)?;
    let t0 = c.t_s();
    c.samples.clear();
    c.command(SpirobCommand::AutoGrasp)?;
    let ok = c.run_until(SpirobState::Holding, 15_000)?;
    c.run_ms(200)?;
    show(&c.samples, t0);
    println!("acks {:?}", c.acks);
    let s = c.samples.last().unwrap();
    println!(
        "end: ok={ok} normal {:.2} N units {} T=[{:.2},{:.2}]",
        s.truth.contact_normal_n,
        s.truth.touching_units,
        s.truth.tension_n[0],
        s.truth.tension_n[1]
    );
    println!(
        "first touch {:?} detected {:?}",
        c.first_touch_s(0.05).map(|t| t - t0),
        c.detected_s().map(|t| t - t0)
    );
    Ok(())
}
