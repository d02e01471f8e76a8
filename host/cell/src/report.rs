//! Reports: the SpiRob grasp's currents over time with the thresholds and the stage bands (the
//! SpiRobs paper's Fig. 5) as SVG, the outcome as JSON and the telemetry as CSV.

use crate::station::spirob::{GraspOutcome, Point};
use anyhow::Context;
use cell_protocol::msg::SpirobState;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

fn stage_colour(s: SpirobState) -> RGBColor {
    match s {
        SpirobState::Reaching => RGBColor(214, 234, 248),
        SpirobState::Wrapping => RGBColor(252, 243, 207),
        SpirobState::Grasping => RGBColor(250, 219, 216),
        SpirobState::Holding => RGBColor(213, 245, 227),
        SpirobState::Releasing | SpirobState::Retracting => RGBColor(232, 218, 239),
        SpirobState::Calibrating => RGBColor(235, 235, 235),
        _ => RGBColor(250, 250, 250),
    }
}

/// Draws the currents of both motors over time, the contact and grasp thresholds, and the stages.
pub fn plot_grasp(outcome: &GraspOutcome, path: &Path) -> anyhow::Result<()> {
    let pts = &outcome.points;
    let t_end = pts.last().map_or(1.0, |p| p.t_s).max(0.5);
    let i_max = pts
        .iter()
        .flat_map(|p| p.current_a.iter().map(|c| f64::from(*c)))
        .chain([
            f64::from(outcome.grasp_current_a),
            f64::from(outcome.contact_threshold_a),
        ])
        .fold(0.1f64, f64::max)
        * 1.15;
    let i_min = pts
        .iter()
        .flat_map(|p| p.current_a.iter().map(|c| f64::from(*c)))
        .fold(0.0f64, f64::min)
        * 1.15;
    let root = SVGBackend::new(path, (1000, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let title = match outcome.object_diameter_mm {
        Some(d) => format!(
            "SpiRob {}: {d:.1} mm object",
            if outcome.feather {
                "feather touch"
            } else {
                "grasp"
            }
        ),
        None => format!(
            "SpiRob {}",
            if outcome.feather {
                "feather touch"
            } else {
                "grasp"
            }
        ),
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, i_min.min(-0.05)..i_max)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("motor current (A)")
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    // Stage bands.
    for (k, s) in outcome.stages.iter().enumerate() {
        let end = outcome.stages.get(k + 1).map_or(t_end, |n| n.start_s);
        let c = stage_colour(s.state);
        chart.draw_series(std::iter::once(Rectangle::new(
            [(s.start_s, i_min.min(-0.05)), (end, i_max)],
            c.filled(),
        )))?;
        chart.draw_series(std::iter::once(Text::new(
            format!("{:?}", s.state),
            (s.start_s + 0.01 * t_end, i_max * 0.95),
            ("sans-serif", 13),
        )))?;
    }
    // Thresholds: 0, contact, grasp (the paper's three dashed lines).
    for (v, label) in [
        (0.0, "0"),
        (f64::from(outcome.contact_threshold_a), "contact threshold"),
        (f64::from(outcome.grasp_current_a), "grasp threshold"),
    ] {
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, v), (t_end, v)],
                8,
                5,
                BLACK.stroke_width(1),
            ))?
            .label(format!("{label} ({v:.3} A)"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
    }
    // The measured currents (one sample per telemetry frame, with the sensor's noise), and the
    // right current as the board's detector filters it: what crosses the contact threshold.
    type Series = (&'static str, fn(&Point) -> f32, RGBColor, u32);
    let series: [Series; 3] = [
        ("left motor", |p| p.current_a[0], RGBColor(31, 119, 180), 2),
        (
            "right motor",
            |p| p.current_a[1],
            RGBColor(240, 150, 150),
            1,
        ),
        (
            "right, filtered (contact detector)",
            |p| p.detector_a,
            RGBColor(170, 20, 20),
            3,
        ),
    ];
    for (name, value, colour, width) in series {
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|p| (p.t_s, f64::from(value(p)))),
                colour.stroke_width(width),
            ))?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(width))
            });
    }
    // The detector ignores the start of the reach (the cable taking up speed).
    if let Some(reach) = outcome
        .stages
        .iter()
        .find(|s| s.state == SpirobState::Reaching)
    {
        let t = reach.start_s + f64::from(outcome.contact_blanking_s);
        chart.draw_series(DashedLineSeries::new(
            [(t, i_min.min(-0.05)), (t, i_max * 0.78)],
            3,
            3,
            RGBColor(90, 90, 90).stroke_width(1),
        ))?;
        chart.draw_series(std::iter::once(Text::new(
            "detector armed",
            (t, i_max * 0.8),
            ("sans-serif", 12),
        )))?;
    }
    if let Some(t) = outcome.contact_s {
        chart.draw_series(std::iter::once(Text::new(
            "contact",
            (t, i_max * 0.85),
            ("sans-serif", 13),
        )))?;
        chart.draw_series(LineSeries::new(
            [(t, i_min.min(-0.05)), (t, i_max * 0.83)],
            RGBColor(90, 90, 90),
        ))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Writes `grasp.json` (outcome), `telemetry.csv` and `currents.svg` into `dir`; returns the paths.
pub fn write_grasp_report(outcome: &GraspOutcome, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let json = dir.join("grasp.json");
    std::fs::write(&json, serde_json::to_string_pretty(outcome)?)
        .with_context(|| format!("cannot write {}", json.display()))?;
    let csv = dir.join("telemetry.csv");
    let mut text = String::from(
        "t_s,state,contact,left_current_a,right_current_a,right_detector_a,left_cable_m,right_cable_m\n",
    );
    for p in &outcome.points {
        text.push_str(&format!(
            "{:.4},{:?},{},{:.4},{:.4},{:.4},{:.5},{:.5}\n",
            p.t_s,
            p.state,
            p.contact as u8,
            p.current_a[0],
            p.current_a[1],
            p.detector_a,
            p.cable_m[0],
            p.cable_m[1]
        ));
    }
    std::fs::write(&csv, text).with_context(|| format!("cannot write {}", csv.display()))?;
    let svg = dir.join("currents.svg");
    plot_grasp(outcome, &svg)?;
    Ok(vec![json, csv, svg])
}
