//! Exploration: calibrate, AutoGrasp an object, and draw the body every 200 ms plus the currents.
//! `cargo run --release -p cell-sim --example spirob_film -- 0.03 /tmp/film.svg`
use cell_protocol::msg::{SpirobCommand, SpirobState};
use cell_sim::scenario::spirob::Lockstep;
use std::fmt::Write as _;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let d: f64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(0.03);
    let out = args.next().unwrap_or_else(|| "/tmp/film.svg".into());
    let feather = args.next().is_some_and(|s| s == "feather");
    let start: usize = std::env::var("START")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let stride: usize = std::env::var("STRIDE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let nframes: usize = std::env::var("FRAMES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let mut c = Lockstep::new(Default::default())?;
    let thr = c.calibrate()?;
    println!("threshold {thr:?}");
    c.place(d, 0.1, true)?;
    if let Ok(at) = std::env::var("AT") {
        let xy: Vec<f64> = at.split(',').filter_map(|v| v.parse().ok()).collect();
        c.board
            .rig
            .set_object_specs(vec![cell_physics::spirob_station::fixed_object(
                d,
                0.1,
                [xy[0], xy[1]],
            )])?;
        c.command(SpirobCommand::Pack)?;
        c.run_ms(300)?;
    }
    if feather {
        c.command(SpirobCommand::RetractOnContact(true))?;
    }
    if let Ok(mu) = std::env::var("RELEASE").unwrap_or_default().parse::<f64>() {
        c.release_when(Some(SpirobState::Grasping), mu);
    }
    c.samples.clear();
    let t0 = c.t_s();
    c.command(SpirobCommand::AutoGrasp)?;
    let mut frames = Vec::new();
    let mut cents = Vec::new();
    for k in 0..6000 {
        if k >= start && (k - start).is_multiple_of(stride) && frames.len() < nframes {
            frames.push((
                k,
                c.board.rig.station().body().unit_outlines_m(),
                c.board.controller.state(),
            ));
            cents.push(
                c.board
                    .rig
                    .station()
                    .objects()
                    .first()
                    .map_or([0.0; 2], |o| o.centre_m),
            );
        }
        if std::env::var("Q").is_ok() && k % 200 == 0 {
            let st = c.board.rig.station();
            println!(
                "{k:5} {:?} T {:.1}/{:.1} q {:?}",
                c.board.controller.state(),
                st.cable(spirob_design::Side::Left).tension_n,
                st.cable(spirob_design::Side::Right).tension_n,
                st.body()
                    .joint_angles_rad()
                    .iter()
                    .map(|x| format!("{:.0}", x.to_degrees()))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
        c.run_ms(1)?;
        if k > 100
            && matches!(
                c.board.controller.state(),
                SpirobState::Packing | SpirobState::Idle
            )
        {
            break;
        }
        if c.board.controller.state() == SpirobState::Holding
            && k % 200 == 199
            && frames.len() < nframes
        {
            frames.push((
                k,
                c.board.rig.station().body().unit_outlines_m(),
                c.board.controller.state(),
            ));
            cents.push(
                c.board
                    .rig
                    .station()
                    .objects()
                    .first()
                    .map_or([0.0; 2], |o| o.centre_m),
            );
            c.run_ms(300)?;
            break;
        }
    }
    cents.push(
        c.board
            .rig
            .station()
            .objects()
            .first()
            .map_or([0.0; 2], |o| o.centre_m),
    );
    frames.push((
        c.samples.len(),
        c.board.rig.station().body().unit_outlines_m(),
        c.board.controller.state(),
    ));
    let obj = c.board.rig.station().objects().first().cloned();
    let mut svg = String::new();
    let cols = 4;
    let rows = frames.len().div_ceil(cols);
    let (w, h) = (380.0, 380.0);
    let total_h = rows as f64 * h + 400.0;
    writeln!(
        svg,
        "<svg xmlns='http://www.w3.org/2000/svg' width='{}' height='{}' style='background:white'>",
        cols as f64 * w,
        total_h
    )?;
    for (i, (k, outl, st)) in frames.iter().enumerate() {
        let (ox, oy) = ((i % cols) as f64 * w, (i / cols) as f64 * h);
        // base frame: x right, y up; 1 px = 1 mm, origin at (ox+60, oy+200)
        let tr = |p: [f64; 2]| (ox + 80.0 + p[0] * 1e3, oy + 220.0 - p[1] * 1e3);
        writeln!(
            svg,
            "<text x='{}' y='{}' font-size='12'>{} ms {:?}</text>",
            ox + 5.0,
            oy + 14.0,
            k,
            st
        )?;
        for o in outl {
            let pts: Vec<String> = o
                .iter()
                .map(|p| {
                    let (x, y) = tr(*p);
                    format!("{x:.1},{y:.1}")
                })
                .collect();
            writeln!(
                svg,
                "<polygon points='{}' fill='#9cf' stroke='#036' stroke-width='0.5'/>",
                pts.join(" ")
            )?;
        }
        if let Some(o) = &obj {
            let (x, y) = tr(cents[i]);
            writeln!(
                svg,
                "<circle cx='{x:.1}' cy='{y:.1}' r='{:.1}' fill='none' stroke='red'/>",
                o.spec.diameter_m * 0.5e3
            )?;
        }
        let (x, y) = tr([0.0, 0.0]);
        writeln!(svg, "<circle cx='{x}' cy='{y}' r='2' fill='black'/>")?;
    }
    // currents
    let y0 = rows as f64 * h + 20.0;
    let n = c.samples.len().max(1) as f64;
    let plot = |svg: &mut String,
                f: &dyn Fn(&cell_sim::scenario::spirob::Sample) -> f64,
                scale: f64,
                color: &str| {
        let pts: Vec<String> = c
            .samples
            .iter()
            .enumerate()
            .map(|(k, s)| {
                format!(
                    "{:.1},{:.1}",
                    k as f64 / n * cols as f64 * w,
                    y0 + 360.0 - f(s) * scale
                )
            })
            .collect();
        let _ = writeln!(
            svg,
            "<polyline points='{}' fill='none' stroke='{color}' stroke-width='0.7'/>",
            pts.join(" ")
        );
    };
    plot(&mut svg, &|s| s.current_a[1], 600.0, "blue");
    plot(&mut svg, &|s| s.current_a[0], 600.0, "green");
    plot(&mut svg, &|s| s.truth.contact_normal_n, 10.0, "red");
    if let Some(t) = thr {
        let yy = y0 + 360.0 - f64::from(t) * 600.0;
        writeln!(
            svg,
            "<line x1='0' x2='{}' y1='{yy}' y2='{yy}' stroke='gray' stroke-dasharray='4'/>",
            cols as f64 * w
        )?;
    }
    let mut last = None;
    for (k, s) in c.samples.iter().enumerate() {
        if last != Some(s.state) {
            let x = k as f64 / n * cols as f64 * w;
            writeln!(svg, "<line x1='{x}' x2='{x}' y1='{y0}' y2='{}' stroke='black' stroke-width='0.3'/><text x='{x}' y='{}' font-size='10'>{:?}</text>", y0 + 360.0, y0 + 10.0, s.state)?;
            last = Some(s.state);
        }
    }
    writeln!(svg, "</svg>")?;
    std::fs::write(&out, svg)?;
    let s = c.samples.last().map(|s| s.truth);
    println!(
        "t {:.3} state {:?} truth {s:?}",
        c.t_s() - t0,
        c.board.controller.state()
    );
    println!(
        "first touch {:?} detected {:?}",
        c.first_touch_s(0.0).map(|t| t - t0),
        c.detected_s().map(|t| t - t0)
    );
    Ok(())
}
