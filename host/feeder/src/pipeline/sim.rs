//! The four-arm pipeline as a discrete-event simulation.
//!
//! Parts flow isolation arm -> isolation surface -> regrasp arm 1 -> handover -> regrasp arm 2 ->
//! handover -> kitting arm -> tray. Every arm serves parts first-in first-out and no part overtakes
//! another, so the event times follow the max-plus recursion of a serial line with blocking:
//! an activity starts at the latest of (its arm is free, its input is there, its partner is ready),
//! e.g. a drop waits for the surface to be cleared, a handover for both arms to be in place. The arms
//! work in parallel: the isolation arm captures and picks the next part while the previous one is
//! being regrasped.
//!
//! Durations: every arm motion is a synchronised trapezoidal joint move ([`JointMove`]) between the
//! configurations of the plan (approach, grasp, handover, tray) at the speed override; sensing and
//! gripper times are inputs. Outcomes are random draws: the bin pick succeeds with `p_bin_pick`
//! (else the isolation arm captures and tries again), the landing placement follows the drop
//! probabilities, the pick off the surface and each handover succeed with their mechanical
//! probabilities, and the kitting succeeds when a pose error drawn from the plan's covariance
//! (uncertainty model) keeps the footprint within the tray clearance.

use crate::arm::cell::StationKind;
use crate::arm::{JointMove, Joints};
use crate::regrasp::{Plan, RegraspGraph, SearchOptions, StepKind};
use crate::uncertainty::{lateral_displacement_m, sample_error, trace_plan, NoiseModel};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, RngExt, SeedableRng};

/// Inputs of the simulation (seconds, probabilities).
#[derive(Debug, Clone, PartialEq)]
pub struct PipelineParams {
    /// Speed override of every arm (0, 1].
    pub speed_scale: f64,
    /// 3-D capture over the bin, s (the paper: about 1 s).
    pub capture_3d_s: f64,
    /// Grasp-point detection in the depth image, s.
    pub grasp_detection_s: f64,
    /// Time for a dropped part to come to rest, s.
    pub settle_s: f64,
    /// 2-D pose estimation on the isolation surface, s.
    pub pose_2d_s: f64,
    /// Regrasp planning on the warm graph, s (measured by `cargo bench`; a few ms).
    pub planning_s: f64,
    /// Gripper closing, s.
    pub close_s: f64,
    /// Gripper opening, s.
    pub open_s: f64,
    /// Probability that one bin pick lifts exactly one part.
    pub p_bin_pick: f64,
    /// Probability that a pick off the surface holds (mechanically).
    pub p_surface_pick: f64,
    /// Probability that a handover holds (mechanically).
    pub p_handover: f64,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Random seed.
    pub seed: u64,
}

impl Default for PipelineParams {
    /// One simulated hour at 60 % speed; sensing 1 s + 0.3 s (3-D) and 0.3 s (2-D); gripper 0.3 / 0.2 s;
    /// p_bin_pick 0.97, p_surface_pick 0.995, p_handover 0.995 (our assumptions, see README).
    fn default() -> Self {
        PipelineParams {
            speed_scale: 0.6,
            capture_3d_s: 1.0,
            grasp_detection_s: 0.3,
            settle_s: 0.3,
            pose_2d_s: 0.3,
            planning_s: 0.005,
            close_s: 0.3,
            open_s: 0.2,
            p_bin_pick: 0.97,
            p_surface_pick: 0.995,
            p_handover: 0.995,
            duration_s: 3600.0,
            seed: 1,
        }
    }
}

/// What is wrong with the simulation inputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PipelineError {
    /// A parameter is out of range.
    #[error(transparent)]
    BadParameter(#[from] crate::param::ParamError),
    /// No part graphs.
    #[error("the pipeline needs at least one part graph")]
    NoParts,
    /// The layout lacks something the pipeline needs.
    #[error("the cell layout cannot run the pipeline: {0}")]
    Layout(String),
}

/// How a part's try ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Outcome {
    /// Seated in the tray.
    Kitted,
    /// Landed in a placement that is unstable or has no plan; swept off the surface.
    Unplannable,
    /// Slipped out of the gripper when picked off the surface.
    PickFailed,
    /// Dropped during a handover.
    HandoverFailed,
    /// Did not go into the tray pocket (pose error beyond the clearance).
    KittingFailed,
}

/// One part through the pipeline.
#[derive(Debug, Clone, PartialEq)]
pub struct PartRecord {
    /// Index of the part graph.
    pub part: usize,
    /// Time it landed on the isolation surface, s.
    pub landed_s: f64,
    /// Time it left the pipeline (kitted or lost), s.
    pub done_s: f64,
    /// Outcome.
    pub outcome: Outcome,
    /// Handovers in its plan.
    pub handovers: usize,
    /// Whether its plan satisfied the robustness rule.
    pub robust: bool,
    /// 2-sigma kitting error of its plan, m (NaN without plan).
    pub kitting_error_2sigma_m: f64,
}

/// An arm's activity, for the timeline.
#[derive(Debug, Clone, PartialEq)]
pub struct Activity {
    /// Arm index.
    pub arm: usize,
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// What.
    pub what: &'static str,
}

/// Simulation result.
#[derive(Debug, Clone, PartialEq)]
pub struct PipelineResult {
    /// Parts that reached the isolation surface.
    pub records: Vec<PartRecord>,
    /// Bin picks tried and succeeded.
    pub bin_picks: (usize, usize),
    /// Activities of every arm.
    pub activities: Vec<Activity>,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Busy time per arm, s.
    pub busy_s: Vec<f64>,
}

impl PipelineResult {
    /// Kitted parts per hour (Mean Picks Per Hour of the whole system).
    pub fn mpph(&self) -> f64 {
        self.records
            .iter()
            .filter(|r| r.outcome == Outcome::Kitted)
            .count() as f64
            * 3600.0
            / self.duration_s
    }
    /// Kitted / parts that reached the surface.
    pub fn success_rate(&self) -> f64 {
        let done: Vec<_> = self
            .records
            .iter()
            .filter(|r| r.done_s <= self.duration_s)
            .collect();
        done.iter().filter(|r| r.outcome == Outcome::Kitted).count() as f64
            / done.len().max(1) as f64
    }
    /// Mean time between consecutive parts leaving the pipeline (kitted or lost), s.
    pub fn mean_interval_s(&self) -> f64 {
        let mut t: Vec<f64> = self.records.iter().map(|r| r.done_s).collect();
        t.sort_by(f64::total_cmp);
        if t.len() < 2 {
            return f64::NAN;
        }
        (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64
    }
    /// Mean busy time per part of the busiest arm (the line's takt), s.
    pub fn bottleneck_cycle_s(&self) -> f64 {
        let n = self.records.len().max(1) as f64;
        self.busy_s.iter().copied().fold(0.0, f64::max) / n
    }
}

/// The isolation arm's fixed motions: home, bin approach, bin pick, surface drop.
struct IsolationMotions {
    to_bin_s: f64,
    descend_s: f64,
    to_surface_s: f64,
    home_s: f64,
}

fn tool_down(p: Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(p),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

/// Runs the pipeline over `graphs` (one per part type, all in the same four-arm layout), feeding the
/// part types in turn. `progress(t_s)` is called after every part.
pub fn simulate(
    graphs: &[RegraspGraph],
    params: &PipelineParams,
    noise: &NoiseModel,
    isolation_only: bool,
    progress: &mut dyn FnMut(f64),
) -> Result<PipelineResult, PipelineError> {
    let bad = crate::param::check;
    bad(
        "speed_scale",
        params.speed_scale,
        params.speed_scale > 0.0 && params.speed_scale <= 1.0,
        "0 < x <= 1",
    )?;
    bad(
        "duration_s",
        params.duration_s,
        params.duration_s > 0.0,
        "> 0",
    )?;
    for (name, p) in [
        ("p_bin_pick", params.p_bin_pick),
        ("p_surface_pick", params.p_surface_pick),
        ("p_handover", params.p_handover),
    ] {
        bad(name, p, p > 0.0 && p <= 1.0, "0 < p <= 1")?;
    }
    for (name, t) in [
        ("capture_3d_s", params.capture_3d_s),
        ("grasp_detection_s", params.grasp_detection_s),
        ("settle_s", params.settle_s),
        ("pose_2d_s", params.pose_2d_s),
        ("planning_s", params.planning_s),
        ("close_s", params.close_s),
        ("open_s", params.open_s),
    ] {
        bad(name, t, t >= 0.0, ">= 0")?;
    }
    let first = graphs.first().ok_or(PipelineError::NoParts)?;
    let layout = &first.layout;
    let station = |k| {
        layout
            .station_of(k)
            .map(|s| layout.stations[s].position_world_m.coords)
            .ok_or_else(|| PipelineError::Layout(format!("no {k:?} station")))
    };
    let (bin, surface) = (station(StationKind::Bin)?, station(StationKind::Surface)?);
    let iso_arm = layout.stations[layout.station_of(StationKind::Bin).unwrap_or(0)].arms[0];
    let iso = &layout.arms[iso_arm];
    let ik = |p: Vector3<f64>| {
        iso.ik_world(&tool_down(p))
            .ok_or_else(|| PipelineError::Layout(format!("the isolation arm cannot reach {p:?}")))
    };
    let q_bin_above = ik(bin + Vector3::new(0.0, 0.0, 0.10))?;
    let q_bin = ik(bin + Vector3::new(0.0, 0.0, 0.03))?;
    let q_drop = ik(surface + Vector3::new(0.0, 0.0, 0.06))?;
    let mv = |mount: &crate::arm::ArmMount, a: &Joints, b: &Joints| {
        JointMove::plan(&mount.params, a, b, params.speed_scale).duration_s
    };
    let iso_m = IsolationMotions {
        to_bin_s: mv(iso, &iso.home, &q_bin_above),
        descend_s: mv(iso, &q_bin_above, &q_bin),
        to_surface_s: mv(iso, &q_bin_above, &q_drop),
        home_s: mv(iso, &q_drop, &iso.home),
    };
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(params.seed);
    let n_arms = layout.arms.len();
    let mut free = vec![0.0f64; n_arms];
    let mut busy = vec![0.0f64; n_arms];
    let mut activities = Vec::new();
    let act = |acts: &mut Vec<Activity>, busy: &mut Vec<f64>, arm: usize, s: f64, e: f64, what| {
        busy[arm] += e - s;
        acts.push(Activity {
            arm,
            start_s: s,
            end_s: e,
            what,
        });
    };
    let mut surface_free = 0.0f64;
    let mut bin_clear = 0.0f64;
    let mut records = Vec::new();
    let mut bin_picks = (0usize, 0usize);
    let mut k = 0usize;
    let robust = SearchOptions::default();
    let plain = SearchOptions {
        robust: false,
        ..SearchOptions::default()
    };
    loop {
        // Isolation: the 3-D capture of the bin runs as soon as the arm has left the bin (in parallel
        // with carrying and dropping the previous part); pick when both the arm and the detection are
        // ready (retry on failure); carry; drop when the surface is free.
        let mut t = free[iso_arm];
        loop {
            let detected = bin_clear + params.capture_3d_s + params.grasp_detection_s;
            let s = t.max(detected);
            t = s + iso_m.to_bin_s + 2.0 * iso_m.descend_s + params.close_s;
            act(&mut activities, &mut busy, iso_arm, s, t, "bin pick");
            bin_clear = t;
            bin_picks.0 += 1;
            if rng.random_bool(params.p_bin_pick) {
                bin_picks.1 += 1;
                break;
            }
            let s = t;
            t += params.open_s;
            act(&mut activities, &mut busy, iso_arm, s, t, "bin pick failed");
        }
        if t > params.duration_s {
            break;
        }
        let s = t;
        t += iso_m.to_surface_s;
        act(
            &mut activities,
            &mut busy,
            iso_arm,
            s,
            t,
            "carry to surface",
        );
        let drop = if isolation_only {
            t
        } else {
            t.max(surface_free)
        };
        let s = drop;
        let landed = drop + params.open_s;
        act(&mut activities, &mut busy, iso_arm, s, landed, "drop");
        free[iso_arm] = landed + iso_m.home_s;
        act(
            &mut activities,
            &mut busy,
            iso_arm,
            landed,
            free[iso_arm],
            "return",
        );
        progress(landed.min(params.duration_s));
        if isolation_only {
            records.push(PartRecord {
                part: k % graphs.len(),
                landed_s: landed,
                done_s: landed,
                outcome: Outcome::Kitted,
                handovers: 0,
                robust: false,
                kitting_error_2sigma_m: f64::NAN,
            });
            k += 1;
            continue;
        }
        // Landing, pose estimation, planning.
        let graph = &graphs[k % graphs.len()];
        k += 1;
        let ready = landed + params.settle_s + params.pose_2d_s + params.planning_s;
        let pl = &graph.model.placements;
        let mut u = rng.random::<f64>();
        let landing = pl
            .iter()
            .position(|p| {
                u -= p.drop_probability;
                u <= 0.0
            })
            .unwrap_or(pl.len() - 1);
        let yaw = rng.random::<f64>() * std::f64::consts::TAU;
        let offset = Vector3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, 0.0) * 0.02;
        let pose =
            Translation3::from(surface + offset) * pl[landing].pose_surface_part(0.0, 0.0, yaw);
        let plan = if pl[landing].accepted() {
            graph
                .plan(&pose, &robust)
                .map(|p| (p, true))
                .or_else(|_| graph.plan(&pose, &plain).map(|p| (p, false)))
                .ok()
        } else {
            None
        };
        let arm1 = graph.arms.first().copied().unwrap_or(1);
        let Some((plan, is_robust)) = plan else {
            // The first regrasp arm sweeps the part off the surface.
            let mount = &layout.arms[arm1];
            let s = free[arm1].max(ready);
            let sweep = 2.0
                * mv(
                    mount,
                    &mount.home,
                    &q_drop_like(graph, arm1, &pose).unwrap_or(mount.home),
                );
            free[arm1] = s + sweep;
            act(&mut activities, &mut busy, arm1, s, free[arm1], "sweep off");
            surface_free = free[arm1];
            records.push(PartRecord {
                part: (k - 1) % graphs.len(),
                landed_s: landed,
                done_s: free[arm1],
                outcome: Outcome::Unplannable,
                handovers: 0,
                robust: false,
                kitting_error_2sigma_m: f64::NAN,
            });
            continue;
        };
        let trace = trace_plan(graph, &plan, landing, noise);
        let final_cov = trace.last().map(|e| e.cov).unwrap_or_default();
        let kit_err = trace.last().map_or(f64::NAN, |e| e.error_2sigma_m);
        let outcome = execute(
            graph,
            &plan,
            params,
            ready,
            &mut free,
            &mut surface_free,
            &mut rng,
            &mut |a, s, e, w| act(&mut activities, &mut busy, a, s, e, w),
        );
        let (mut outcome, done) = outcome;
        if outcome == Outcome::Kitted {
            let m = &graph.model;
            let slot = &m.placements[m.slot.placement];
            let e = sample_error(&final_cov, &mut rng);
            let mut pts = slot.facet_part_m.clone();
            pts.extend(m.hull_part_m.iter().copied());
            if lateral_displacement_m(&e, &pts, &slot.normal_part) > m.slot.clearance_m {
                outcome = Outcome::KittingFailed;
            }
        }
        records.push(PartRecord {
            part: (k - 1) % graphs.len(),
            landed_s: landed,
            done_s: done,
            outcome,
            handovers: plan.handovers(),
            robust: is_robust,
            kitting_error_2sigma_m: kit_err,
        });
    }
    records.retain(|r| r.done_s <= params.duration_s);
    Ok(PipelineResult {
        records,
        bin_picks,
        activities,
        duration_s: params.duration_s,
        busy_s: busy,
    })
}

/// Joints of `arm` above the part (for the sweep), if reachable.
fn q_drop_like(graph: &RegraspGraph, arm: usize, pose: &Isometry3<f64>) -> Option<Joints> {
    graph.layout.arms[arm].ik_world(&tool_down(
        pose.translation.vector + Vector3::new(0.0, 0.0, 0.05),
    ))
}

/// Times one plan through the regrasp arms (see the module doc). Returns the outcome (before the
/// kitting check) and the time the part leaves the pipeline.
#[allow(clippy::too_many_arguments)]
fn execute(
    graph: &RegraspGraph,
    plan: &Plan,
    params: &PipelineParams,
    ready_s: f64,
    free: &mut [f64],
    surface_free: &mut f64,
    rng: &mut impl Rng,
    act: &mut dyn FnMut(usize, f64, f64, &'static str),
) -> (Outcome, f64) {
    let layout = &graph.layout;
    let mv = |arm: usize, a: &Joints, b: &Joints| {
        JointMove::plan(&layout.arms[arm].params, a, b, params.speed_scale).duration_s
    };
    let nodes = &plan.nodes;
    // The first node: the pick off the surface.
    let a = nodes[0].arm;
    let home = layout.arms[a].home;
    let s = free[a].max(ready_s);
    let mut t = s
        + mv(a, &home, &nodes[0].q_approach)
        + mv(a, &nodes[0].q_approach, &nodes[0].q)
        + params.close_s;
    act(a, s, t, "pick");
    let s = t;
    t += mv(a, &nodes[0].q, &nodes[0].q_approach);
    act(a, s, t, "lift");
    *surface_free = t;
    if !rng.random_bool(params.p_surface_pick) {
        free[a] = t + mv(a, &nodes[0].q_approach, &home);
        return (Outcome::PickFailed, free[a]);
    }
    let mut holder = a;
    for i in 1..nodes.len() {
        let (prev, cur) = (&nodes[i - 1], &nodes[i]);
        match plan.steps[i] {
            StepKind::Transfer | StepKind::Pick => {
                let s = t;
                t += mv(holder, &prev.q_approach, &cur.q_approach)
                    + mv(holder, &cur.q_approach, &cur.q);
                act(holder, s, t, "transfer");
                let is_tray = cur.state != usize::MAX
                    && matches!(
                        graph.states[cur.state].kind,
                        crate::regrasp::StateKind::Tray { .. }
                    );
                if is_tray {
                    let s = t;
                    t += params.open_s;
                    act(holder, s, t, "kit");
                    let done = t;
                    free[holder] = t
                        + mv(holder, &cur.q, &cur.q_approach)
                        + mv(holder, &cur.q_approach, &layout.arms[holder].home);
                    act(holder, done, free[holder], "return");
                    return (Outcome::Kitted, done);
                }
            }
            StepKind::SurfaceRegrasp => {
                let s = t;
                t += params.open_s
                    + mv(holder, &prev.q, &prev.q_approach)
                    + mv(holder, &prev.q_approach, &cur.q_approach)
                    + mv(holder, &cur.q_approach, &cur.q)
                    + params.close_s;
                act(holder, s, t, "surface regrasp");
            }
            StepKind::Handover { .. } => {
                let r = cur.arm;
                let r_home = layout.arms[r].home;
                // The receiver pre-positions as soon as it is free; the handover starts when both are in place.
                let r_ready = free[r] + mv(r, &r_home, &cur.q_approach);
                act(r, free[r], r_ready, "to handover");
                let s = t.max(r_ready);
                let closed = s + mv(r, &cur.q_approach, &cur.q) + params.close_s;
                let released = closed + params.open_s;
                act(r, s, released, "handover (receive)");
                act(holder, t, released, "handover (give)");
                let g_home = layout.arms[holder].home;
                let back = released
                    + mv(holder, &prev.q, &prev.q_approach)
                    + mv(holder, &prev.q_approach, &g_home);
                act(holder, released, back, "return");
                free[holder] = back;
                holder = r;
                t = released;
                if !rng.random_bool(params.p_handover) {
                    free[r] = t + mv(r, &cur.q, &r_home);
                    return (Outcome::HandoverFailed, free[r]);
                }
            }
        }
    }
    free[holder] = t;
    (Outcome::KittingFailed, t)
}
