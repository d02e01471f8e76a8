//! The simulation report: a Markdown summary next to the paper's figures, and SVG plots.

use super::paper;
use super::sim::{Outcome, PipelineParams, PipelineResult};
use crate::uncertainty::{NoiseModel, TraceEntry};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// What went wrong writing the report.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// A file could not be written.
    #[error("cannot write {path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// A plot could not be drawn.
    #[error("cannot draw {path}: {reason}")]
    Plot {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
}

fn plot_err(path: &Path) -> impl Fn(String) -> ReportError + '_ {
    move |reason| ReportError::Plot {
        path: path.display().to_string(),
        reason,
    }
}

type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A white SVG canvas of `size` pixels.
fn canvas<'a>(
    path: &'a Path,
    size: (u32, u32),
    e: &impl Fn(String) -> ReportError,
) -> Result<DrawingArea<SVGBackend<'a>, plotters::coord::Shift>, ReportError> {
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    Ok(root)
}

/// The series legend in a framed box at `position`.
fn legend<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    position: SeriesLabelPosition,
    e: &impl Fn(String) -> ReportError,
) -> Result<(), ReportError> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(position)
        .draw()
        .map_err(|x| e(x.to_string()))
}

/// Per-part statistics: (name, tries, kitted, mean 2-sigma kitting error in mm, robust plans).
pub fn per_part(
    result: &PipelineResult,
    names: &[String],
) -> Vec<(String, usize, usize, f64, usize)> {
    names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let rs: Vec<_> = result.records.iter().filter(|r| r.part == i).collect();
            let kitted = rs.iter().filter(|r| r.outcome == Outcome::Kitted).count();
            let errs: Vec<f64> = rs
                .iter()
                .map(|r| r.kitting_error_2sigma_m)
                .filter(|e| e.is_finite())
                .collect();
            let mean = errs.iter().sum::<f64>() / errs.len().max(1) as f64 * 1e3;
            (
                n.clone(),
                rs.len(),
                kitted,
                mean,
                rs.iter().filter(|r| r.robust).count(),
            )
        })
        .collect()
}

/// Bar chart of per-part success rates (SVG).
pub fn plot_success(
    path: &Path,
    rows: &[(String, usize, usize, f64, usize)],
    overall: f64,
) -> Result<(), ReportError> {
    let e = plot_err(path);
    let root = canvas(path, (900, 420), &e)?;
    let n = rows.len();
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Kitting success per part (all: {:.1} %, paper 90.6 %)",
                overall * 100.0
            ),
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(90)
        .y_label_area_size(50)
        .build_cartesian_2d(0f64..n as f64, 0f64..100f64)
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            let i = x.floor() as usize;
            rows.get(i).map(|r| r.0.clone()).unwrap_or_default()
        })
        .y_desc("success [%]")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    chart
        .draw_series(rows.iter().enumerate().map(|(i, r)| {
            let v = 100.0 * r.2 as f64 / r.1.max(1) as f64;
            Rectangle::new(
                [(i as f64 + 0.15, 0.0), (i as f64 + 0.85, v)],
                BLUE.mix(0.7).filled(),
            )
        }))
        .map_err(|x| e(x.to_string()))?;
    chart
        .draw_series(LineSeries::new(
            [(0.0, 90.6), (n as f64, 90.6)],
            RED.stroke_width(2),
        ))
        .map_err(|x| e(x.to_string()))?
        .label("paper, system total 90.6 %")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    legend(&mut chart, SeriesLabelPosition::LowerRight, &e)?;
    root.present().map_err(|x| e(x.to_string()))
}

/// Grouped bars: our MPPH next to the paper's (SVG).
pub fn plot_mpph(path: &Path, system: f64, isolation: f64) -> Result<(), ReportError> {
    let e = plot_err(path);
    let root = canvas(path, (640, 420), &e)?;
    let top = system.max(isolation).max(paper::MPPH_ISOLATION) * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Mean picks per hour: simulation vs paper",
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..2f64, 0f64..top)
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(2)
        .x_label_formatter(&|x| {
            if *x < 1.0 {
                "system total".into()
            } else {
                "bin picking only".into()
            }
        })
        .y_desc("MPPH")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    let bars = [
        (0.1, system, BLUE),
        (0.5, paper::MPPH_SYSTEM, RED),
        (1.1, isolation, BLUE),
        (1.5, paper::MPPH_ISOLATION, RED),
    ];
    chart
        .draw_series(
            bars.iter()
                .map(|&(x, v, c)| Rectangle::new([(x, 0.0), (x + 0.35, v)], c.mix(0.7).filled())),
        )
        .map_err(|x| e(x.to_string()))?;
    for (label, c) in [("simulation (ours)", BLUE), ("paper (Table I)", RED)] {
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
            .map_err(|x| e(x.to_string()))?
            .label(label)
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 15, y + 5)], c.mix(0.7).filled())
            });
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft, &e)?;
    root.present().map_err(|x| e(x.to_string()))
}

/// Gantt chart of the arms' activities over the first `window_s` seconds (SVG).
pub fn plot_timeline(
    path: &Path,
    result: &PipelineResult,
    arm_names: &[String],
    window_s: f64,
) -> Result<(), ReportError> {
    let e = plot_err(path);
    let root = canvas(path, (1000, 320), &e)?;
    let n = arm_names.len();
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Arm activity, first {window_s:.0} s"),
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(120)
        .build_cartesian_2d(0f64..window_s, 0f64..n as f64)
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .y_labels(n)
        .y_label_formatter(&|y| {
            arm_names
                .get(y.floor() as usize)
                .cloned()
                .unwrap_or_default()
        })
        .x_desc("time [s]")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    let colour = |w: &str| match w {
        "bin pick" | "pick" => GREEN,
        "bin pick failed" | "sweep off" => RED,
        "kit" => MAGENTA,
        w if w.starts_with("handover") => BLUE,
        "transfer" | "carry to surface" | "lift" => YELLOW,
        _ => RGBColor(180, 180, 180),
    };
    chart
        .draw_series(
            result
                .activities
                .iter()
                .filter(|a| a.start_s < window_s && a.end_s > a.start_s)
                .map(|a| {
                    let y = a.arm as f64;
                    Rectangle::new(
                        [(a.start_s, y + 0.15), (a.end_s.min(window_s), y + 0.85)],
                        colour(a.what).filled(),
                    )
                }),
        )
        .map_err(|x| e(x.to_string()))?;
    root.present().map_err(|x| e(x.to_string()))
}

/// Error traces (2-sigma worst-vertex displacement after each operation) of the two-handover and the
/// single-arm plan, with the 1 mm kitting accuracy (SVG).
pub fn plot_uncertainty(
    path: &Path,
    part: &str,
    two: &[TraceEntry],
    single: &[TraceEntry],
    clearance_m: f64,
) -> Result<(), ReportError> {
    let e = plot_err(path);
    let root = canvas(path, (900, 440), &e)?;
    let n = two.len().max(single.len());
    let top = two
        .iter()
        .chain(single)
        .map(|t| t.error_2sigma_m * 1e3)
        .fold(clearance_m * 1e3, f64::max)
        * 1.2;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Pose error along the plan: {part}"),
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.2f64..(n as f64 - 0.8), 0f64..top)
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("operation (vision, pick, handovers or regrasps, kitting)")
        .y_desc("2-sigma worst-point error [mm]")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    for (trace, colour, name, label_dy) in [
        (two, BLUE, "four arms, two perpendicular handovers", 0.03),
        (single, RED, "single arm, surface regrasps", -0.05),
    ] {
        let pts: Vec<(f64, f64)> = trace
            .iter()
            .enumerate()
            .map(|(i, t)| (i as f64, t.error_2sigma_m * 1e3))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
            .map_err(|x| e(x.to_string()))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))
            .map_err(|x| e(x.to_string()))?;
        chart
            .draw_series(trace.iter().enumerate().map(|(i, t)| {
                Text::new(
                    t.label.clone(),
                    (i as f64, t.error_2sigma_m * 1e3 + top * label_dy),
                    ("sans-serif", 11).into_font().color(&colour),
                )
            }))
            .map_err(|x| e(x.to_string()))?;
    }
    let c = clearance_m * 1e3;
    chart
        .draw_series(LineSeries::new(
            [(-0.2, c), (n as f64, c)],
            BLACK.stroke_width(1),
        ))
        .map_err(|x| e(x.to_string()))?
        .label("kitting accuracy (tray clearance)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    legend(&mut chart, SeriesLabelPosition::UpperLeft, &e)?;
    root.present().map_err(|x| e(x.to_string()))
}

/// Kitting error of both plans against the pick slip, with the tray clearance (SVG).
pub fn plot_slip_sweep(
    path: &Path,
    part: &str,
    rows: &[(f64, f64, f64)],
    clearance_m: f64,
) -> Result<(), ReportError> {
    let e = plot_err(path);
    let root = canvas(path, (760, 440), &e)?;
    let x1 = rows.iter().map(|r| r.0 * 1e3).fold(0.0, f64::max);
    let y1 = rows
        .iter()
        .map(|r| r.2.max(r.1) * 1e3)
        .fold(clearance_m * 1e3, f64::max)
        * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Kitting error vs slip of the pick off the surface: {part}"),
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..x1, 0f64..y1)
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("pick slip, 1 sigma [mm]")
        .y_desc("2-sigma kitting error [mm]")
        .draw()
        .map_err(|x| e(x.to_string()))?;
    let series = [
        (
            "four arms, two perpendicular handovers",
            BLUE,
            rows.iter()
                .map(|r| (r.0 * 1e3, r.1 * 1e3))
                .collect::<Vec<_>>(),
        ),
        (
            "single arm",
            RED,
            rows.iter().map(|r| (r.0 * 1e3, r.2 * 1e3)).collect(),
        ),
        (
            "tray clearance",
            BLACK,
            vec![(0.0, clearance_m * 1e3), (x1, clearance_m * 1e3)],
        ),
    ];
    for (name, colour, pts) in series {
        chart
            .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
            .map_err(|x| e(x.to_string()))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft, &e)?;
    root.present().map_err(|x| e(x.to_string()))
}

/// The Markdown report: our figures next to the paper's, the inputs that drive them, per-part rows.
pub fn markdown(
    result: &PipelineResult,
    isolation: &PipelineResult,
    params: &PipelineParams,
    noise: &NoiseModel,
    names: &[String],
    uncertainty: Option<(&str, f64, f64, f64)>,
) -> String {
    let mut s = String::new();
    let iso_success = isolation.bin_picks.1 as f64 / isolation.bin_picks.0.max(1) as f64;
    let _ = writeln!(s, "# Parts feeder pipeline: simulation report\n");
    let _ = writeln!(
        s,
        "A discrete-event simulation of the four-arm pipeline over {:.0} s of simulated time. **These are \
         simulated figures: they follow from the inputs listed below, not from a real cell.**\n",
        result.duration_s
    );
    let _ = writeln!(s, "| figure | simulation (ours) | paper |\n|---|---|---|");
    let _ = writeln!(
        s,
        "| MPPH, system total | {:.0} | {:.0} |",
        result.mpph(),
        paper::MPPH_SYSTEM
    );
    let _ = writeln!(
        s,
        "| MPPH, bin picking only | {:.0} | {:.0} |",
        isolation.mpph(),
        paper::MPPH_ISOLATION
    );
    let _ = writeln!(
        s,
        "| success rate, system total | {:.1} % | {:.1} % |",
        result.success_rate() * 100.0,
        paper::SUCCESS_SYSTEM * 100.0
    );
    let _ = writeln!(
        s,
        "| success rate, bin picking only | {:.1} % | {:.1} % |",
        iso_success * 100.0,
        paper::SUCCESS_ISOLATION * 100.0
    );
    let _ = writeln!(
        s,
        "| cycle time (bottleneck arm busy time per part) | {:.1} s | {:.1} s |",
        result.bottleneck_cycle_s(),
        paper::CYCLE_TIME_S
    );
    let _ = writeln!(
        s,
        "| mean interval between parts leaving the line | {:.1} s | - |\n",
        result.mean_interval_s()
    );
    let _ = writeln!(
        s,
        "![MPPH](mpph.svg)\n\n![success](success.svg)\n\n![timeline](timeline.svg)\n"
    );
    if let Some((part, two, single, crossing)) = uncertainty {
        let _ = writeln!(
            s,
            "## Pose uncertainty\n\n{part}, default noise: the plan with two non-parallel perpendicular \
             handovers ends at a 2-sigma kitting error of {:.2} mm, the single-arm plan at {:.2} mm (tray \
             clearance 1 mm). The handovers remove the error of the pick whatever its size; the single arm \
             carries it into the tray and exceeds 1 mm once the pick slip reaches {:.2} mm (1 sigma).\n\n\
             ![uncertainty](uncertainty.svg)\n\n![slip sweep](slip_sweep.svg)\n",
            two * 1e3,
            single * 1e3,
            crossing * 1e3
        );
    }
    let _ = writeln!(s, "## What drives these numbers\n");
    let _ = writeln!(
        s,
        "- **MPPH and cycle time**: arm motion times (trapezoidal joint moves at our arm's joint speed and \
         acceleration limits times the speed override {:.2}), the 3-D capture {:.2} s and grasp detection \
         {:.2} s, the 2-D pose estimate {:.2} s, settling {:.2} s, gripper close/open {:.2}/{:.2} s, and the \
         success probabilities below (failed parts cost time but are not counted).",
        params.speed_scale, params.capture_3d_s, params.grasp_detection_s, params.pose_2d_s, params.settle_s, params.close_s, params.open_s
    );
    let _ = writeln!(
        s,
        "- **Bin-picking success** is an input, p_bin_pick = {:.3}: there is no clutter physics here, so \
         the simulated rate only reproduces it up to sampling noise.",
        params.p_bin_pick
    );
    let _ = writeln!(
        s,
        "- **System success** follows from: the drop probabilities of the placements (quasi-static \
         solid-angle estimate; parts landing in a placement with margin < 0.1 or without a plan are swept \
         off), the mechanical pick and handover probabilities ({:.3}, {:.3} each), and the kitting check, \
         a pose error drawn from each plan's covariance under the noise model (vision {:.2} mm / {:.2} deg, \
         pick slip {:.2} mm / {:.2} deg, release {:.2} mm / {:.2} deg, handover slip {:.2} mm, robot {:.2} \
         mm) against the 1 mm tray clearance.\n",
        params.p_surface_pick,
        params.p_handover,
        noise.vision_m * 1e3,
        noise.vision_rad.to_degrees(),
        noise.pick_slip_m * 1e3,
        noise.pick_slip_rad.to_degrees(),
        noise.release_m * 1e3,
        noise.release_rad.to_degrees(),
        noise.handover_slip_m * 1e3,
        noise.robot_m * 1e3
    );
    let _ = writeln!(s, "## Per part\n\n| part | tries | kitted | success | plans with the rule | mean 2-sigma kitting error |\n|---|---|---|---|---|---|");
    for (name, tries, kitted, err, robust) in per_part(result, names) {
        let _ = writeln!(
            s,
            "| {name} | {tries} | {kitted} | {:.1} % | {robust} | {err:.2} mm |",
            100.0 * kitted as f64 / tries.max(1) as f64
        );
    }
    let mut outcomes = std::collections::BTreeMap::new();
    for r in &result.records {
        *outcomes.entry(format!("{:?}", r.outcome)).or_insert(0usize) += 1;
    }
    let _ = writeln!(s, "\nOutcomes: {outcomes:?}.");
    s
}

/// Writes `text` to `path`.
pub fn write_text(path: &Path, text: &str) -> Result<(), ReportError> {
    std::fs::write(path, text).map_err(|e| ReportError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}
