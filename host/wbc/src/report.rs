//! Scenario reports on disk: `summary.json`, `events.json`, `trajectory.jsonl` (one JSON object per
//! control tick, animation-ready: base pose and joint positions), `qp.jsonl` (recorded QPs, if any)
//! and SVG plots: CoM and CoP traces in the support polygon, force tracking, margins, joint
//! trajectories, and a stick figure of the key poses.

use crate::qp::write_recorded;
use crate::scenarios::{ScenarioReport, TickRecord};
use crate::WbcError;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};

fn io_err(path: &Path, e: impl std::fmt::Display) -> WbcError {
    WbcError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> WbcError {
    WbcError::Plot {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// Writes every report file into `dir` (created if missing); returns the paths written.
pub fn write_report(dir: &Path, r: &ScenarioReport) -> Result<Vec<PathBuf>, WbcError> {
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    let mut written = Vec::new();
    let json = |name: &str, value: &dyn erased::Json| -> Result<PathBuf, WbcError> {
        let path = dir.join(name);
        std::fs::write(&path, value.to_json()).map_err(|e| io_err(&path, e))?;
        Ok(path)
    };
    written.push(json("summary.json", &r.summary)?);
    written.push(json("events.json", &r.events)?);
    let traj = dir.join("trajectory.jsonl");
    let mut f =
        std::io::BufWriter::new(std::fs::File::create(&traj).map_err(|e| io_err(&traj, e))?);
    writeln!(f, "{}", serde_json::json!({"joint_names": r.joint_names, "support_polygon_m": r.support_polygon, "soles_m": r.soles}))
        .map_err(|e| io_err(&traj, e))?;
    for t in &r.ticks {
        writeln!(
            f,
            "{}",
            serde_json::to_string(t).map_err(|e| io_err(&traj, e))?
        )
        .map_err(|e| io_err(&traj, e))?;
    }
    f.flush().map_err(|e| io_err(&traj, e))?;
    written.push(traj);
    if !r.qps.is_empty() {
        let path = dir.join("qp.jsonl");
        let mut f =
            std::io::BufWriter::new(std::fs::File::create(&path).map_err(|e| io_err(&path, e))?);
        write_recorded(&mut f, &r.qps, &path.display().to_string())?;
        f.flush().map_err(|e| io_err(&path, e))?;
        written.push(path);
    }
    written.push(plot_support(dir, r)?);
    written.push(plot_series(
        dir,
        "force.svg",
        "Tool force along the approach axis",
        "force (N)",
        r,
        &[
            ("exerted", &|t| t.force_normal_n),
            ("target", &|t| t.force_target_n),
        ],
    )?);
    written.push(plot_series(
        dir,
        "margins.svg",
        "Balance margins",
        "margin (m)",
        r,
        &[
            ("ZMP in support polygon", &|t| t.zmp_margin_m),
            ("left CoP in sole", &|t| {
                t.feet.first().map_or(0.0, |f| f.margin_m.max(-0.05))
            }),
            ("right CoP in sole", &|t| {
                t.feet.get(1).map_or(0.0, |f| f.margin_m.max(-0.05))
            }),
        ],
    )?);
    written.push(plot_joints(dir, r)?);
    written.push(plot_key_poses(dir, r)?);
    Ok(written)
}

mod erased {
    /// Object-safe JSON serialisation.
    pub trait Json {
        fn to_json(&self) -> String;
    }
    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> String {
            serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
        }
    }
}

/// At most about 2000 points per line (the files stay small; the trajectory file has every tick).
fn thin(
    ticks: &[crate::scenarios::TickRecord],
) -> impl Iterator<Item = &crate::scenarios::TickRecord> {
    ticks.iter().step_by((ticks.len() / 2000).max(1))
}

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the legend at `pos` and writes the file.
fn finish<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    root: &DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    pos: SeriesLabelPosition,
    path: &Path,
) -> Result<(), WbcError> {
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.7))
        .border_style(BLACK)
        .draw()
        .map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))
}

/// One tick to one value.
type TickValue = Box<dyn Fn(&TickRecord) -> f64>;
/// One tick to an optional floor point (y, x) for the support-polygon plot.
type TickPoint = Box<dyn Fn(&TickRecord) -> Option<(f64, f64)>>;

type Series<'a> = (&'a str, &'a dyn Fn(&crate::scenarios::TickRecord) -> f64);

fn plot_series(
    dir: &Path,
    name: &str,
    title: &str,
    ylabel: &str,
    r: &ScenarioReport,
    series: &[Series],
) -> Result<PathBuf, WbcError> {
    let path = dir.join(name);
    let out = path.clone();
    let root = SVGBackend::new(&path, (900, 450)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&path, e))?;
    let t_end = r.ticks.last().map_or(1.0, |t| t.t_s).max(1e-3);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, f) in series {
        for t in &r.ticks {
            let v = f(t);
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.1).max(1e-3);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{title} - {}", r.summary.scenario),
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
        .map_err(|e| plot_err(&path, e))?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(ylabel)
        .draw()
        .map_err(|e| plot_err(&path, e))?;
    let colours = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
    for (i, (label, f)) in series.iter().enumerate() {
        let c = colours[i % colours.len()];
        chart
            .draw_series(LineSeries::new(
                thin(&r.ticks)
                    .map(|t| (t.t_s, f(t)))
                    .filter(|p| p.1.is_finite()),
                c.stroke_width(2),
            ))
            .map_err(|e| plot_err(&path, e))?
            .label(*label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
    }
    finish(&mut chart, &root, SeriesLabelPosition::UpperRight, &path)?;
    Ok(out)
}

fn plot_support(dir: &Path, r: &ScenarioReport) -> Result<PathBuf, WbcError> {
    let path = dir.join("com_cop.svg");
    let out = path.clone();
    let root = SVGBackend::new(&path, (700, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&path, e))?;
    let mut pts: Vec<[f64; 2]> = r.support_polygon.clone();
    pts.extend(r.ticks.iter().map(|t| [t.com_m[0], t.com_m[1]]));
    let (x0, x1) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
        (a.0.min(p[0]), a.1.max(p[0]))
    });
    let (y0, y1) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
        (a.0.min(p[1]), a.1.max(p[1]))
    });
    let half = 0.5 * (x1 - x0).max(y1 - y0) + 0.03;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "CoM and CoP in the support polygon - {}",
                r.summary.scenario
            ),
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d((cy + half)..(cy - half), (cx - half)..(cx + half))
        .map_err(|e| plot_err(&path, e))?;
    chart
        .configure_mesh()
        .x_desc("world y (m), left <- -> right")
        .y_desc("world x (m), forward")
        .draw()
        .map_err(|e| plot_err(&path, e))?;
    let closed = |poly: &[[f64; 2]]| {
        poly.iter()
            .chain(poly.first())
            .map(|p| (p[1], p[0]))
            .collect::<Vec<_>>()
    };
    chart
        .draw_series(std::iter::once(PathElement::new(
            closed(&r.support_polygon),
            BLACK.stroke_width(2),
        )))
        .map_err(|e| plot_err(&path, e))?
        .label("support polygon")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    for sole in &r.soles {
        chart
            .draw_series(std::iter::once(PathElement::new(
                closed(sole),
                RGBColor(120, 120, 120),
            )))
            .map_err(|e| plot_err(&path, e))?;
    }
    let traces: [(&str, RGBColor, TickPoint); 5] = [
        (
            "CoM (ground projection)",
            BLUE,
            Box::new(|t| Some((t.com_m[1], t.com_m[0]))),
        ),
        (
            "CoM reference",
            CYAN,
            Box::new(|t| Some((t.com_ref_m[1], t.com_ref_m[0]))),
        ),
        (
            "ZMP (total CoP)",
            RED,
            Box::new(|t| Some((t.zmp_m[1], t.zmp_m[0]))),
        ),
        (
            "left CoP",
            GREEN,
            Box::new(|t| {
                t.feet
                    .first()
                    .filter(|f| f.fz_n > 5.0)
                    .map(|f| (f.cop_world_m[1], f.cop_world_m[0]))
            }),
        ),
        (
            "right CoP",
            MAGENTA,
            Box::new(|t| {
                t.feet
                    .get(1)
                    .filter(|f| f.fz_n > 5.0)
                    .map(|f| (f.cop_world_m[1], f.cop_world_m[0]))
            }),
        ),
    ];
    for (label, c, f) in traces.iter() {
        let c = *c;
        chart
            .draw_series(LineSeries::new(
                thin(&r.ticks).filter_map(f),
                c.stroke_width(2),
            ))
            .map_err(|e| plot_err(&path, e))?
            .label(*label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
    }
    finish(&mut chart, &root, SeriesLabelPosition::LowerLeft, &path)?;
    Ok(out)
}

fn plot_joints(dir: &Path, r: &ScenarioReport) -> Result<PathBuf, WbcError> {
    let names = [
        "r_shoulder_pitch",
        "r_shoulder_roll",
        "r_elbow",
        "r_wrist_pitch",
        "waist_yaw",
        "waist_pitch",
        "r_hip_pitch",
        "r_knee",
        "r_ankle_pitch",
    ];
    let idx: Vec<(usize, &str)> = names
        .iter()
        .filter_map(|n| r.joint_names.iter().position(|j| j == n).map(|i| (i, *n)))
        .collect();
    let fns: Vec<TickValue> = idx
        .iter()
        .map(|&(i, _)| {
            Box::new(move |t: &crate::scenarios::TickRecord| t.joints_rad[i])
                as Box<dyn Fn(&crate::scenarios::TickRecord) -> f64>
        })
        .collect();
    let series: Vec<Series> = idx
        .iter()
        .zip(&fns)
        .map(|((_, n), f)| {
            (
                *n,
                f.as_ref() as &dyn Fn(&crate::scenarios::TickRecord) -> f64,
            )
        })
        .collect();
    plot_series(
        dir,
        "joints.svg",
        "Joint trajectories",
        "angle (rad)",
        r,
        &series,
    )
}

fn plot_key_poses(dir: &Path, r: &ScenarioReport) -> Result<PathBuf, WbcError> {
    let path = dir.join("key_poses.svg");
    let out = path.clone();
    let n = r.key_poses.len().max(1);
    let root = SVGBackend::new(&path, (260 * n as u32, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(&path, e))?;
    let panels = root.split_evenly((1, n));
    for (panel, pose) in panels.iter().zip(&r.key_poses) {
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!("{} ({:.1} s)", pose.label, pose.t_s),
                ("sans-serif", 14),
            )
            .margin(8)
            .x_label_area_size(20)
            .y_label_area_size(30)
            .build_cartesian_2d(-0.4..1.0, -0.05..1.75)
            .map_err(|e| plot_err(&path, e))?;
        chart
            .configure_mesh()
            .x_labels(4)
            .y_labels(8)
            .draw()
            .map_err(|e| plot_err(&path, e))?;
        // Side view (x forward, z up): right side blue, left side grey.
        for s in &pose.segments {
            let right = s[1][1] < -0.01;
            let c = if right { BLUE } else { RGBColor(150, 150, 150) };
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(s[0][0], s[0][2]), (s[1][0], s[1][2])],
                    c.stroke_width(3),
                )))
                .map_err(|e| plot_err(&path, e))?;
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(-0.4, 0.0), (1.0, 0.0)],
                BLACK,
            )))
            .map_err(|e| plot_err(&path, e))?;
    }
    root.present().map_err(|e| plot_err(&path, e))?;
    Ok(out)
}
