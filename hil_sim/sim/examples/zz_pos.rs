fn main() -> anyhow::Result<()> {
    let c = cell_sim::scenario::spirob::Lockstep::new(Default::default())?;
    for d in [0.0056, 0.01, 0.015, 0.03, 0.05, 0.06, 0.08, 0.108] {
        let p = c.board.rig.object_centre_m(d);
        println!(
            "{:5.1} mm centre ({:6.1}, {:6.1}) mm  dist {:6.1}",
            d * 1e3,
            p[0] * 1e3,
            p[1] * 1e3,
            p[0].hypot(p[1]) * 1e3
        );
    }
    Ok(())
}
