//! The scraping report: force and torque on the tool over time with the target and the intervals
//! of the belt paper's Fig. 10 (I: contact and regulation, II: scraping along the arc) as SVG, the
//! outcome as JSON, the wrench and displacement telemetry as CSV.

use crate::station::wrist::{ScrapeOutcome, WrenchPoint};
use anyhow::Context;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

const COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

fn bands(o: &ScrapeOutcome, t_end: f64) -> [(f64, f64, &'static str, RGBColor); 2] {
    let p = &o.plan;
    [
        (
            p.setup_s,
            p.scrape_start_s(),
            "I: contact, regulation",
            RGBColor(214, 234, 248),
        ),
        (
            p.scrape_start_s(),
            (p.scrape_start_s() + p.scrape_s).min(t_end),
            "II: scraping",
            RGBColor(252, 243, 207),
        ),
    ]
}

/// What one panel of the plot shows.
struct Panel<'a> {
    title: &'a str,
    unit: &'a str,
    names: [&'a str; 3],
    value: &'a dyn Fn(&WrenchPoint, usize) -> f64,
    target: Option<f64>,
}

fn panel(
    area: &DrawingArea<SVGBackend, Shift>,
    o: &ScrapeOutcome,
    t_end: f64,
    spec: Panel,
) -> anyhow::Result<()> {
    let Panel {
        title,
        unit,
        names,
        value,
        target,
    } = spec;
    let pts = &o.wrench;
    let vals = pts
        .iter()
        .flat_map(|p| (0..3).map(move |k| value(p, k)))
        .chain(target);
    let (lo, hi) = vals.fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    let pad = 0.1 * (hi - lo).max(0.1);
    let (lo, hi) = (lo - pad, hi + pad);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(unit)
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    for (a, b, label, c) in bands(o, t_end) {
        if b > a {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(a, lo), (b, hi)],
                c.filled(),
            )))?;
            chart.draw_series(std::iter::once(Text::new(
                label,
                (a + 0.005 * t_end, hi - 0.04 * (hi - lo)),
                ("sans-serif", 12),
            )))?;
        }
    }
    if let Some(v) = target {
        chart
            .draw_series(DashedLineSeries::new(
                [(o.plan.setup_s, v), (o.plan.release_at_s(), v)],
                8,
                5,
                BLACK.stroke_width(1),
            ))?
            .label(format!("target {v:.1}"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
    }
    for (k, name) in names.iter().enumerate() {
        let c = COLOURS[k];
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|p| (p.t_s, value(p, k))),
                c.stroke_width(2),
            ))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// Draws Fig. 10: the force (sensor frame; the normal force is `-f_z`, target `-F_d`) and the torque
/// over time, with the intervals of the scrape.
pub fn plot_scrape(o: &ScrapeOutcome, path: &Path) -> anyhow::Result<()> {
    let t_end = o
        .wrench
        .last()
        .map_or(o.plan.duration_s(), |p| p.t_s)
        .max(1.0);
    let root = SVGBackend::new(path, (1000, 760)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(400);
    let sep = if o.separation.separated {
        "top layer separated"
    } else {
        "top layer did not separate"
    };
    panel(
        &top,
        o,
        t_end,
        Panel {
            title: &format!(
                "Scraping with {:.0} N: force on the tool ({sep})",
                o.plan.force_n
            ),
            unit: "force (N)",
            names: ["f_x", "f_y", "f_z"],
            value: &|p, k| f64::from(p.force_n[k]),
            target: Some(-o.plan.force_n),
        },
    )?;
    panel(
        &bottom,
        o,
        t_end,
        Panel {
            title: "torque on the tool",
            unit: "torque (N m)",
            names: ["t_x", "t_y", "t_z"],
            value: &|p, k| f64::from(p.torque_nm[k]),
            target: None,
        },
    )?;
    root.present()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// Writes `scrape.json` (outcome without the telemetry), `wrench.csv`, `displacement.csv` and
/// `wrench.svg` into `dir`; returns the paths.
pub fn write_scrape_report(o: &ScrapeOutcome, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let json = dir.join("scrape.json");
    let mut summary = serde_json::to_value(o)?;
    if let Some(m) = summary.as_object_mut() {
        m.remove("wrench");
        m.remove("displacement");
    }
    std::fs::write(&json, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("cannot write {}", json.display()))?;
    let csv = dir.join("wrench.csv");
    let mut text = String::from("t_s,phase,fx_n,fy_n,fz_n,tx_nm,ty_nm,tz_nm\n");
    for p in &o.wrench {
        text.push_str(&format!(
            "{:.4},{:?},{:.3},{:.3},{:.3},{:.4},{:.4},{:.4}\n",
            p.t_s,
            p.phase,
            p.force_n[0],
            p.force_n[1],
            p.force_n[2],
            p.torque_nm[0],
            p.torque_nm[1],
            p.torque_nm[2]
        ));
    }
    std::fs::write(&csv, text).with_context(|| format!("cannot write {}", csv.display()))?;
    let dcsv = dir.join("displacement.csv");
    let mut text = String::from("t_s,dx_m,dy_m,dz_m,rx_rad,ry_rad,rz_rad\n");
    for p in &o.displacement {
        text.push_str(&format!(
            "{:.4},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5}\n",
            p.t_s,
            p.translation_m[0],
            p.translation_m[1],
            p.translation_m[2],
            p.rotation_rad[0],
            p.rotation_rad[1],
            p.rotation_rad[2]
        ));
    }
    std::fs::write(&dcsv, text).with_context(|| format!("cannot write {}", dcsv.display()))?;
    let svg = dir.join("wrench.svg");
    plot_scrape(o, &svg)?;
    Ok(vec![json, csv, dcsv, svg])
}
