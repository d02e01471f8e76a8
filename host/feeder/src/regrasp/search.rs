//! Shortest regrasp sequences on the graph, with the paper's robustness rule as a switch, and lazy
//! re-validation of edges whose motion fails.
//!
//! Cost: `regrasp_cost` per regrasp (handover or surface regrasp) plus `motion_cost_per_s` times the
//! slowest-joint travel time of each move, so the fewest regrasps win and motion breaks ties (the
//! paper's "smallest number of regrasps").
//!
//! Robustness rule (Sec. IV-B): every handover must use perpendicular closing axes (within
//! `perpendicular_tol_rad`), and the plan must contain two perpendicular handovers whose cross axes
//! (a_giver x a_receiver, the one translation such a handover leaves free) are at least
//! `min_cross_angle_rad` apart. The search runs over labels (node, stage, cross axis):
//! stage 0 before any handover, 1 after one (remembering the cross axis of the latest handover),
//! 2 once a handover whose cross axis is non-parallel to the remembered one followed. Putting the
//! part down on a surface resets the stage to 0. With the rule on, only stage-2 labels reach the
//! goal.
//!
//! [`RegraspGraph::plan`] uses the graph's feasibility summary ([`super::feasibility`]) for the
//! rule of its options: it returns "no plan" without a search when no first step can reach the
//! tray, and drops labels that cannot influence the result. [`RegraspGraph::plan_exhaustive`] is
//! the same search without the summary, the reference both are tested against.

use super::feasibility::Feasibility;
use super::graph::{NodeKey, RegraspGraph, StateKind};
use crate::arm::cell::StationKind;
use crate::arm::Joints;
use nalgebra::{Isometry3, Vector3};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Search options.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchOptions {
    /// Enforce the two non-parallel perpendicular handovers.
    pub robust: bool,
    /// Allow putting the part down on the surface and regrasping it.
    pub allow_surface_regrasp: bool,
    /// Tolerance on perpendicular closing axes, rad.
    pub perpendicular_tol_rad: f64,
    /// Smallest angle between the two handovers' cross axes, rad.
    pub min_cross_angle_rad: f64,
    /// Cost of one regrasp.
    pub regrasp_cost: f64,
    /// Cost per second of slowest-joint travel.
    pub motion_cost_per_s: f64,
    /// Weight w of the heuristic (f = g + w h). 1 gives the optimum; w > 1 finds a plan within a
    /// factor w of it much faster, and still with the fewest regrasps while
    /// (w - 1) (regrasps) + w (motion cost) < 1.
    pub heuristic_weight: f64,
}

impl Default for SearchOptions {
    /// Rule on, surface regrasps allowed, 10 deg perpendicular tolerance, cross axes >= 60 deg apart,
    /// heuristic weight 1.2.
    fn default() -> Self {
        SearchOptions {
            robust: true,
            allow_surface_regrasp: true,
            perpendicular_tol_rad: 10f64.to_radians(),
            min_cross_angle_rad: 60f64.to_radians(),
            regrasp_cost: 1.0,
            motion_cost_per_s: 0.05,
            heuristic_weight: 1.2,
        }
    }
}

/// What a step does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepKind {
    /// Pick the part up from the start pose.
    Pick,
    /// Carry the part with the same grasp to another state.
    Transfer,
    /// Put the part down on the surface and pick it up with another grasp.
    SurfaceRegrasp,
    /// Hand the part to another arm.
    Handover {
        /// |a_giver . a_receiver| of the closing axes.
        axes_cos: f64,
        /// Cross axis in the part frame.
        cross_axis_part: Vector3<f64>,
    },
}

/// A node of a plan, copied out of the graph (a start node has `state == usize::MAX`).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanNode {
    /// Arm.
    pub arm: usize,
    /// State index, or `usize::MAX` for the start pose.
    pub state: usize,
    /// Grasp index.
    pub grasp: usize,
    /// Part pose in the world.
    pub pose_world_part: Isometry3<f64>,
    /// Joints at the grasp.
    pub q: Joints,
    /// Joints at the approach pose.
    pub q_approach: Joints,
}

impl PlanNode {
    /// Identity of the node.
    pub fn key(&self) -> NodeKey {
        (self.arm, self.state, self.grasp)
    }
}

/// A regrasp plan: nodes and the steps between consecutive nodes (`steps[i]` leads to `nodes[i]`;
/// `steps[0]` is the pick at the start).
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Visited nodes.
    pub nodes: Vec<PlanNode>,
    /// Step into each node.
    pub steps: Vec<StepKind>,
    /// Search cost.
    pub cost: f64,
}

impl Plan {
    /// Number of handovers.
    pub fn handovers(&self) -> usize {
        self.steps
            .iter()
            .filter(|s| matches!(s, StepKind::Handover { .. }))
            .count()
    }
    /// Number of surface regrasps.
    pub fn surface_regrasps(&self) -> usize {
        self.steps
            .iter()
            .filter(|s| matches!(s, StepKind::SurfaceRegrasp))
            .count()
    }
}

/// Why no plan was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SearchError {
    /// No grasp is feasible at the start pose.
    #[error("no feasible grasp of the part at its start pose on the isolation surface")]
    NoStartGrasp,
    /// The graph has no path from the start to the tray.
    #[error("no regrasp sequence reaches the tray{}", if *.robust { " with two non-parallel perpendicular handovers" } else { "" })]
    NoPath {
        /// Whether the robustness rule was on.
        robust: bool,
    },
    /// Re-validation kept failing.
    #[error("gave up after {0} plans whose motions failed validation")]
    ValidationExhausted(usize),
}

#[derive(Clone)]
struct Label {
    node: usize, // index into the node table (graph nodes, then start nodes)
    stage: u8,
    axis: Vector3<f64>,
    /// Class of `axis` in the feasibility summary the search prunes with (stage 1), else
    /// `u32::MAX`.
    class: u32,
    cost: f64,
    parent: Option<usize>,
    step: StepKind,
}

#[derive(PartialEq)]
struct Entry(f64, usize);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// Best cost found per (node, stage), and per cross-axis bin in stage 1.
struct Best {
    stage0: Vec<f64>,
    stage1: Vec<Vec<(u16, f64)>>,
    stage2: Vec<f64>,
}

impl Best {
    fn slot(&mut self, l: &Label) -> &mut f64 {
        match l.stage {
            0 => &mut self.stage0[l.node],
            2 => &mut self.stage2[l.node],
            _ => {
                let bin = axis_bin(&l.axis);
                let v = &mut self.stage1[l.node];
                let i = match v.iter().position(|e| e.0 == bin) {
                    Some(i) => i,
                    None => {
                        v.push((bin, f64::INFINITY));
                        v.len() - 1
                    }
                };
                &mut v[i].1
            }
        }
    }
}

/// Direction bin of a unit axis up to sign (10 deg cells in polar angle and azimuth).
pub(crate) fn axis_bin(a: &Vector3<f64>) -> u16 {
    let a = if a.z < 0.0 || (a.z == 0.0 && (a.y < 0.0 || (a.y == 0.0 && a.x < 0.0))) {
        -a
    } else {
        *a
    };
    let theta = a.z.clamp(-1.0, 1.0).acos(); // 0..pi/2
    let phi = a.y.atan2(a.x) + std::f64::consts::PI; // 0..2pi
    let t = (theta.to_degrees() / 10.0) as u16;
    let p = (phi.to_degrees() / 10.0) as u16;
    t * 40 + p
}

impl RegraspGraph {
    /// Start nodes for the part resting at `pose_world_part` on the isolation surface.
    pub fn start_nodes(&self, pose_world_part: &Isometry3<f64>) -> Vec<super::graph::Node> {
        let Some(surface) = self.layout.station_of(StationKind::Surface) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for &arm in &self.arms {
            if !self.layout.serves(arm, surface) {
                continue;
            }
            for g in 0..self.model.grasps.len() {
                if let Some(n) = self.make_node(arm, usize::MAX, g, pose_world_part) {
                    out.push(n);
                }
            }
        }
        out
    }

    /// Fewest handovers from each arm to an arm that works at the tray (usize::MAX if none).
    pub fn handovers_to_tray(&self) -> Vec<usize> {
        let n = self.layout.arms.len();
        let mut d = vec![usize::MAX; n];
        let mut frontier: Vec<usize> = (0..n)
            .filter(|&a| {
                self.states.iter().enumerate().any(|(s, st)| {
                    matches!(st.kind, StateKind::Tray { .. })
                        && self.layout.serves(a, self.station(s))
                })
            })
            .collect();
        for &a in &frontier {
            d[a] = 0;
        }
        while let Some(a) = frontier.pop() {
            for &(_, giver, receiver) in &self.layout.handovers {
                if receiver == a && d[giver] > d[a] + 1 {
                    d[giver] = d[a] + 1;
                    frontier.insert(0, giver);
                }
            }
        }
        d
    }

    /// Shortest plan from the part resting at `pose_world_part` (on the isolation surface) to the tray:
    /// Weighted A* over labels (module doc) with the admissible, consistent heuristic
    /// h = regrasp_cost * max(handovers the arm is away from the tray, handovers the rule still needs).
    ///
    /// When the graph holds a feasibility summary for the rule of `opts` (the default rule's is built
    /// with the graph, others by [`RegraspGraph::prepare_feasibility`]), a query none of whose first
    /// steps can reach the tray returns [`SearchError::NoPath`] without a search, and the search
    /// skips labels that can neither reach the tray nor share a best-cost slot with one that can
    /// (see [`super::feasibility`]). The result is always the one of
    /// [`RegraspGraph::plan_exhaustive`].
    pub fn plan(
        &self,
        pose_world_part: &Isometry3<f64>,
        opts: &SearchOptions,
    ) -> Result<Plan, SearchError> {
        let starts = self.start_nodes(pose_world_part);
        if starts.is_empty() {
            return Err(SearchError::NoStartGrasp);
        }
        let summary = self.feasibility_for(opts);
        if let Some(f) = summary {
            if !f.start_may_reach(self, &starts) {
                return Err(SearchError::NoPath {
                    robust: opts.robust,
                });
            }
        }
        self.search(pose_world_part, &starts, opts, summary)
    }

    /// The search of [`RegraspGraph::plan`] without the feasibility summary (no early exit, no
    /// pruning): the reference `plan` is tested against. It proves "no plan" by exhausting every
    /// label.
    pub fn plan_exhaustive(
        &self,
        pose_world_part: &Isometry3<f64>,
        opts: &SearchOptions,
    ) -> Result<Plan, SearchError> {
        let starts = self.start_nodes(pose_world_part);
        if starts.is_empty() {
            return Err(SearchError::NoStartGrasp);
        }
        self.search(pose_world_part, &starts, opts, None)
    }

    /// What the summary says about a query under the rule of `opts`: `Some(false)` when no plan
    /// exists (proved without a search), `Some(true)` when the summary's label graph reaches the
    /// tray (the search then decides: keeping one stage-1 label per node and 10 deg axis bin, it can
    /// still miss such a path), `None` when there is no start grasp or no summary for this rule.
    pub fn plan_may_exist(
        &self,
        pose_world_part: &Isometry3<f64>,
        opts: &SearchOptions,
    ) -> Option<bool> {
        let f = self.feasibility_for(opts)?;
        let starts = self.start_nodes(pose_world_part);
        if starts.is_empty() {
            return None;
        }
        Some(f.start_may_reach(self, &starts))
    }

    fn search(
        &self,
        pose_world_part: &Isometry3<f64>,
        starts: &[super::graph::Node],
        opts: &SearchOptions,
        prune: Option<&Feasibility>,
    ) -> Result<Plan, SearchError> {
        let n_graph = self.nodes.len();
        let n_all = n_graph + starts.len();
        let node = |i: usize| {
            if i < n_graph {
                &self.nodes[i]
            } else {
                &starts[i - n_graph]
            }
        };
        let key_of = |i: usize| {
            let n = node(i);
            (n.arm, n.state, n.grasp)
        };
        let to_tray = self.handovers_to_tray();
        let h = |arm: usize, stage: u8| {
            let rule = if opts.robust {
                2 - stage.min(2) as usize
            } else {
                0
            };
            opts.regrasp_cost * to_tray[arm].max(rule) as f64
        };
        let n_grasps = self.model.grasps.len();
        let sin_perp = opts.perpendicular_tol_rad.sin();
        let cos_cross = opts.min_cross_angle_rad.cos();
        let mut labels: Vec<Label> = Vec::new();
        let mut best = Best {
            stage0: vec![f64::INFINITY; n_all],
            stage1: vec![Vec::new(); n_all],
            stage2: vec![f64::INFINITY; n_all],
        };
        let mut heap = BinaryHeap::new();
        let push =
            |best: &mut Best, labels: &mut Vec<Label>, heap: &mut BinaryHeap<Entry>, l: Label| {
                let slot = best.slot(&l);
                if *slot <= l.cost {
                    return;
                }
                *slot = l.cost;
                let f = l.cost + opts.heuristic_weight * h(node(l.node).arm, l.stage);
                heap.push(Entry(f, labels.len()));
                labels.push(l);
            };
        for (k, s) in starts.iter().enumerate() {
            let mount = &self.layout.arms[s.arm];
            let cost = opts.motion_cost_per_s * mount.params.travel_s(&mount.home, &s.q);
            push(
                &mut best,
                &mut labels,
                &mut heap,
                Label {
                    node: n_graph + k,
                    stage: 0,
                    axis: Vector3::zeros(),
                    class: u32::MAX,
                    cost,
                    parent: None,
                    step: StepKind::Pick,
                },
            );
        }
        let is_surface = |i: usize| {
            let n = node(i);
            n.state == usize::MAX || matches!(self.states[n.state].kind, StateKind::Surface { .. })
        };
        while let Some(Entry(_, li)) = heap.pop() {
            let l = labels[li].clone();
            if l.cost > *best.slot(&l) {
                continue;
            }
            let n = node(l.node);
            if n.state != usize::MAX && matches!(self.states[n.state].kind, StateKind::Tray { .. })
            {
                if opts.robust && l.stage != 2 {
                    continue;
                }
                return Ok(self.reconstruct(&labels, li, starts, pose_world_part));
            }
            let mount = &self.layout.arms[n.arm];
            let from_key = key_of(l.node);
            let relax = |best: &mut Best,
                         labels: &mut Vec<Label>,
                         heap: &mut BinaryHeap<Entry>,
                         to: usize,
                         extra: f64,
                         stage: u8,
                         axis: Vector3<f64>,
                         class: u32,
                         step: StepKind| {
                if prune.is_some_and(|f| !f.keeps(to, stage, class)) {
                    return;
                }
                if self.is_invalid(from_key, key_of(to)) {
                    return;
                }
                let next = node(to);
                let motion = if next.arm == n.arm {
                    mount.params.travel_s(&n.q, &next.q)
                } else {
                    let receiver = &self.layout.arms[next.arm];
                    receiver.params.travel_s(&receiver.home, &next.q)
                };
                push(
                    best,
                    labels,
                    heap,
                    Label {
                        node: to,
                        stage,
                        axis,
                        class,
                        cost: l.cost + extra + opts.motion_cost_per_s * motion,
                        parent: Some(li),
                        step,
                    },
                );
            };
            // Transfers with the same grasp.
            for &m in &self.arm_grasp_nodes[n.arm * n_grasps + n.grasp] {
                let m = m as usize;
                if m == l.node
                    || (n.state != usize::MAX
                        && self.station(self.nodes[m].state) == self.station(n.state))
                {
                    continue;
                }
                let to_surface = matches!(
                    self.states[self.nodes[m].state].kind,
                    StateKind::Surface { .. }
                );
                if to_surface && !opts.allow_surface_regrasp {
                    continue;
                }
                let stage = if to_surface { 0 } else { l.stage };
                relax(
                    &mut best,
                    &mut labels,
                    &mut heap,
                    m,
                    0.0,
                    stage,
                    l.axis,
                    l.class,
                    StepKind::Transfer,
                );
            }
            // Surface regrasp: right after the part was put down on the surface.
            if opts.allow_surface_regrasp
                && is_surface(l.node)
                && matches!(l.step, StepKind::Transfer)
            {
                for &m in &self.state_nodes[n.state] {
                    let m = m as usize;
                    if m != l.node && self.nodes[m].arm == n.arm {
                        relax(
                            &mut best,
                            &mut labels,
                            &mut heap,
                            m,
                            opts.regrasp_cost,
                            0,
                            Vector3::zeros(),
                            u32::MAX,
                            StepKind::SurfaceRegrasp,
                        );
                    }
                }
            }
            // Handovers.
            if l.node < n_graph {
                for e in &self.handovers[l.node] {
                    let step = StepKind::Handover {
                        axes_cos: e.axes_cos,
                        cross_axis_part: e.cross_axis_part,
                    };
                    let (stage, axis) = if opts.robust {
                        if e.axes_cos > sin_perp {
                            continue;
                        }
                        match l.stage {
                            0 => (1, e.cross_axis_part),
                            1 if e.cross_axis_part.dot(&l.axis).abs() <= cos_cross => {
                                (2, e.cross_axis_part)
                            }
                            1 => (1, e.cross_axis_part),
                            _ => (2, e.cross_axis_part),
                        }
                    } else {
                        (l.stage, l.axis)
                    };
                    let class = match prune {
                        Some(f) if opts.robust => {
                            f.pair_class(n.grasp, self.nodes[e.to as usize].grasp)
                        }
                        _ => l.class,
                    };
                    relax(
                        &mut best,
                        &mut labels,
                        &mut heap,
                        e.to as usize,
                        opts.regrasp_cost,
                        stage,
                        axis,
                        class,
                        step,
                    );
                }
            }
        }
        Err(SearchError::NoPath {
            robust: opts.robust,
        })
    }

    fn reconstruct(
        &self,
        labels: &[Label],
        mut li: usize,
        starts: &[super::graph::Node],
        start_pose: &Isometry3<f64>,
    ) -> Plan {
        let cost = labels[li].cost;
        let mut nodes = Vec::new();
        let mut steps = Vec::new();
        loop {
            let l = &labels[li];
            let n = if l.node < self.nodes.len() {
                &self.nodes[l.node]
            } else {
                &starts[l.node - self.nodes.len()]
            };
            nodes.push(PlanNode {
                arm: n.arm,
                state: n.state,
                grasp: n.grasp,
                pose_world_part: if n.state == usize::MAX {
                    *start_pose
                } else {
                    self.states[n.state].pose_world_part
                },
                q: n.q,
                q_approach: n.q_approach,
            });
            steps.push(l.step);
            match l.parent {
                Some(p) => li = p,
                None => break,
            }
        }
        nodes.reverse();
        steps.reverse();
        Plan { nodes, steps, cost }
    }

    /// Plans, validates every step with `motion_ok(from, to)`, and on a failure marks that edge
    /// invalid and plans again (lazy re-validation), at most `max_attempts` times. Returns the plan
    /// and the number of plans that failed validation.
    pub fn plan_validated(
        &mut self,
        pose_world_part: &Isometry3<f64>,
        opts: &SearchOptions,
        max_attempts: usize,
        motion_ok: &mut dyn FnMut(&RegraspGraph, &PlanNode, &PlanNode) -> bool,
    ) -> Result<(Plan, usize), SearchError> {
        for attempt in 0..max_attempts {
            let plan = self.plan(pose_world_part, opts)?;
            let bad = plan
                .nodes
                .windows(2)
                .find(|w| !motion_ok(self, &w[0], &w[1]))
                .map(|w| (w[0].key(), w[1].key()));
            match bad {
                None => return Ok((plan, attempt)),
                Some((a, b)) => self.invalidate(a, b),
            }
        }
        Err(SearchError::ValidationExhausted(max_attempts))
    }

    /// The default motion check: the move between the approach poses of two consecutive nodes of
    /// the same arm, timed as a joint move, keeps the gripper and the held part above the surfaces
    /// (world z >= 0). Handovers (different arms) move only along the approach axis and pass.
    pub fn motion_clear_of_surfaces(&self, a: &PlanNode, b: &PlanNode) -> bool {
        if a.arm != b.arm {
            return true;
        }
        let mount = &self.layout.arms[a.arm];
        let mv = crate::arm::JointMove::plan(&mount.params, &a.q_approach, &b.q_approach, 1.0);
        let g = &self.model.grasps[a.grasp];
        let inv = g.pose_part_tcp.inverse();
        let mut points: Vec<nalgebra::Point3<f64>> =
            self.model.hull_part_m.iter().map(|p| inv * p).collect();
        points.extend(
            self.model.grasp_corners_part[a.grasp]
                .iter()
                .map(|p| inv * p),
        );
        crate::arm::cell::lowest_point_along(mount, &mv, &points, 16) >= -1.0e-3
    }
}
