//! Feasibility summary of a regrasp graph: which search labels can still reach the tray, so that
//! [`RegraspGraph::plan`] proves "no plan" without a search and drops dead labels inside one, with
//! results identical to [`RegraspGraph::plan_exhaustive`].
//!
//! **Labels.** The search ([`super::search`]) runs over labels (node, stage, cross axis, last step).
//! Whether the tray can be reached does not depend on costs, so this module computes, once per
//! graph and rule, the labels from which it can (backward reachability from the goal labels over
//! the reversed search steps), with the cross axis replaced by an exact equivalence class:
//!
//! - Let C be the distinct cross axes a_g x a_r of the perpendicular handover edges
//!   (|a_g . a_r| <= sin(tol); the robustness rule of Wan et al., Sec. IV-B). A stage-1 label
//!   stores one c in C, and all the rule asks of it is, for the next handover's cross axis c',
//!   whether |c' . c| <= cos(min_cross_angle) (stage 1 -> 2). Stored axes with the same answer for
//!   every c' in C, i.e. equal rows of the C x C compatibility matrix, are interchangeable: stage 1
//!   needs one label per class of equal rows (K classes), not one per axis. The comparison is the
//!   search's own expression on the same bits, so classes are exact, not binned.
//! - Surface nodes carry the last step instead of a stage (their stage is always 0): a surface
//!   regrasp is only allowed right after a transfer put the part down.
//! - Tray labels below stage 2 (rule on) are dead ends: the search does not expand them.
//!
//! Edges marked invalid by lazy re-validation are left out. Every label of the search maps onto a
//! label here and every search step onto an edge here, so a query none of whose first transfers
//! reaches a good label has no plan: the search would exhaust its labels and end with
//! [`super::search::SearchError::NoPath`] (**early exit**).
//!
//! **Pruning.** Inside a search, a dead label (one that cannot reach the tray) never leads to the
//! plan, but it can still change the search: it takes the best-cost slot of its (node, stage,
//! 10 deg axis bin) and can turn away a later, costlier label of the same slot, and that label may
//! be live (a surface slot holds both "put down" and "regrasped" labels; an axis bin can hold axes
//! of different classes). So the search drops a label only when no label sharing a slot with it,
//! and nothing reachable from it, is live: `keep` is the backward closure from the goal labels
//! over the reversed steps *and* over slot-mates (the two surface labels of a node; classes with
//! axes in a common bin, transitively). A dropped label's successors are then dropped too, and
//! every slot a kept label can enter holds kept labels only, so the kept labels are created,
//! pushed and popped in the same order, with the same costs, as in the exhaustive search (its
//! heap ties break by push order, which dropping labels preserves): same plan, same cost, same
//! error.
//!
//! **Invalidation.** Removing edges only shrinks both sets, and an edge whose two end nodes are not
//! both good lies on no path to the tray, so `Feasibility::affected_by` tells exactly when an
//! invalidation needs a recomputation. (A summary computed before edges were removed is still
//! sound, only weaker.)
//!
//! Cost: O(|C|^2) for the classes; each backward pass visits each label once, sweeps each
//! (arm, grasp, station, slot) transfer group once and each handover edge once per target label
//! and class, O(|E| K); memory: (K + 2) flags per node and pass.

use super::graph::{Node, NodeKey, RegraspGraph, StateKind};
use super::search::{axis_bin, SearchOptions};
use nalgebra::Vector3;
use std::collections::HashMap;

/// The search options that decide whether a plan exists (costs and the heuristic weight do not).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Rule {
    robust: bool,
    allow_surface_regrasp: bool,
    /// Zero when the rule is off (the tolerances do not matter then).
    perpendicular_tol_rad: f64,
    /// Zero when the rule is off.
    min_cross_angle_rad: f64,
}

impl Rule {
    pub(crate) fn of(opts: &SearchOptions) -> Rule {
        Rule {
            robust: opts.robust,
            allow_surface_regrasp: opts.allow_surface_regrasp,
            perpendicular_tol_rad: if opts.robust {
                opts.perpendicular_tol_rad
            } else {
                0.0
            },
            min_cross_angle_rad: if opts.robust {
                opts.min_cross_angle_rad
            } else {
                0.0
            },
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Surface,
    Air,
    Tray,
}

/// Which labels of one graph can still reach the tray under one rule.
#[derive(Debug, Clone)]
pub(crate) struct Feasibility {
    rule: Rule,
    /// Number K of stage-1 cross-axis classes (0 with the rule off).
    classes: usize,
    /// `compat[c * K + k]`: a handover with cross axis c takes a stage-1 label of class k to stage 2.
    compat: Vec<bool>,
    /// Handover edges the rule allows, as (giver node, cross-axis id), grouped by receiver and by
    /// the class of the cross axis: bucket `node * max(K, 1) + class` is
    /// `incoming[offsets[b]..offsets[b + 1]]`.
    incoming: Vec<(u32, u32)>,
    /// Bucket starts into `incoming`.
    offsets: Vec<u32>,
    /// Grasps of the part.
    n_grasps: usize,
    /// Class of the cross axis per (giver grasp, receiver grasp), or `NO_CLASS`.
    pair_class: Vec<u32>,
    /// Per class: the classes whose stage-1 labels can share a search slot with it.
    mates: Vec<Vec<u32>>,
    /// `good[node * slots + slot]`: the label can reach the tray. Slots: on a surface node 0 = put
    /// down by a transfer, 1 = after a surface regrasp; elsewhere 0 = stage 0, 1 + k = stage 1 with
    /// a cross axis of class k, K + 1 = stage 2 (rule on).
    good: Vec<bool>,
    /// Like `good`, closed under slot-mates as well: the labels the search must keep.
    keep: Vec<bool>,
}

fn bits_of(v: &Vector3<f64>) -> [u64; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

/// `pair_class` entry of a grasp pair without a perpendicular handover (or, for edges edited by
/// hand, with several cross axes).
const NO_CLASS: u32 = u32::MAX;

fn intern(ids: &mut HashMap<[u64; 3], u32>, axes: &mut Vec<Vector3<f64>>, c: Vector3<f64>) -> u32 {
    *ids.entry(bits_of(&c)).or_insert_with(|| {
        axes.push(c);
        (axes.len() - 1) as u32
    })
}

/// Labels marked by a backward pass, and the labels still to expand.
struct Marks<'a> {
    marked: Vec<bool>,
    work: Vec<usize>,
    slots: usize,
    /// For the pruning pass: node kinds and each class's slot-mates.
    mates: Option<(&'a [Kind], &'a [Vec<u32>])>,
}

impl Marks<'_> {
    fn set(&mut self, label: usize) {
        if !self.marked[label] {
            self.marked[label] = true;
            self.work.push(label);
        }
    }

    /// Marks `label`, and in the pruning pass every label that can share its search slot.
    fn mark(&mut self, label: usize) {
        if self.marked[label] {
            return;
        }
        self.set(label);
        if let Some((kind, mates)) = self.mates {
            let (m, s) = (label / self.slots, label % self.slots);
            if kind[m] == Kind::Surface {
                self.set(m * self.slots + (1 - s));
            } else if s >= 1 && s <= mates.len() {
                for &k in &mates[s - 1] {
                    self.set(m * self.slots + 1 + k as usize);
                }
            }
        }
    }
}

impl Feasibility {
    /// Summary of `g` (with its current invalid edges) under the rule of `opts`.
    pub(crate) fn new(g: &RegraspGraph, opts: &SearchOptions) -> Feasibility {
        let rule = Rule::of(opts);
        let sin_perp = rule.perpendicular_tol_rad.sin();
        let cos_cross = rule.min_cross_angle_rad.cos();
        let n_grasps = g.model.grasps.len();
        let mut ids: HashMap<[u64; 3], u32> = HashMap::new();
        let mut axes: Vec<Vector3<f64>> = Vec::new();
        // A handover's cross axis is a function of the two grasps; intern it once per grasp pair
        // (a pair whose edges disagree, possible only for edges edited by hand, gets NO_CLASS).
        const UNSET: u32 = u32::MAX - 1;
        let mut pair_axis = vec![UNSET; n_grasps * n_grasps];
        let mut raw: Vec<(u32, u32, u32)> = Vec::new(); // (receiver, giver, cross axis)
        for (p, edges) in g.handovers.iter().enumerate() {
            let giver = g.nodes[p].grasp * n_grasps;
            for e in edges {
                let a = if rule.robust {
                    // The search's test: skip handovers whose closing axes are not perpendicular.
                    if e.axes_cos > sin_perp {
                        continue;
                    }
                    let c = e.cross_axis_part;
                    let pair = &mut pair_axis[giver + g.nodes[e.to as usize].grasp];
                    match *pair {
                        UNSET => {
                            *pair = intern(&mut ids, &mut axes, c);
                            *pair
                        }
                        NO_CLASS => intern(&mut ids, &mut axes, c),
                        a if bits_of(&axes[a as usize]) == bits_of(&c) => a,
                        _ => {
                            *pair = NO_CLASS;
                            intern(&mut ids, &mut axes, c)
                        }
                    }
                } else {
                    0
                };
                raw.push((e.to, p as u32, a));
            }
        }
        // Rows of the compatibility matrix, |c . a| <= cos(min cross angle) with c the next
        // handover's axis and a the stored one, in the search's operand order; equal rows = a class.
        let words = axes.len().div_ceil(64);
        let mut class_of_row: HashMap<Vec<u64>, u32> = HashMap::new();
        let mut rows: Vec<Vec<u64>> = Vec::new();
        let mut axis_class = Vec::with_capacity(axes.len());
        for a in &axes {
            let mut row = vec![0u64; words];
            for (c, axis) in axes.iter().enumerate() {
                if axis.dot(a).abs() <= cos_cross {
                    row[c / 64] |= 1 << (c % 64);
                }
            }
            let next = rows.len() as u32;
            let k = *class_of_row.entry(row.clone()).or_insert_with(|| {
                rows.push(row);
                next
            });
            axis_class.push(k);
        }
        let classes = rows.len();
        let pair_class = pair_axis
            .iter()
            .map(|&a| match a {
                UNSET | NO_CLASS => NO_CLASS,
                a => axis_class[a as usize],
            })
            .collect();
        // Slot-mates: the search keeps one stage-1 label per node and 10 deg axis bin, so classes
        // whose axes share a bin (transitively) share slots.
        fn find(root: &mut [u32], k: u32) -> u32 {
            let mut k = k;
            while root[k as usize] != k {
                root[k as usize] = root[root[k as usize] as usize];
                k = root[k as usize];
            }
            k
        }
        let mut root: Vec<u32> = (0..classes as u32).collect();
        let mut bin_class: HashMap<u16, u32> = HashMap::new();
        for (a, axis) in axes.iter().enumerate() {
            let k = axis_class[a];
            let first = *bin_class.entry(axis_bin(axis)).or_insert(k);
            let (r1, r2) = (find(&mut root, k), find(&mut root, first));
            root[r1.max(r2) as usize] = r1.min(r2);
        }
        let mut members: Vec<Vec<u32>> = vec![Vec::new(); classes];
        for k in 0..classes as u32 {
            let r = find(&mut root, k);
            members[r as usize].push(k);
        }
        let mates: Vec<Vec<u32>> = (0..classes as u32)
            .map(|k| members[find(&mut root, k) as usize].clone())
            .collect();
        let mut compat = vec![false; axes.len() * classes];
        for (k, row) in rows.iter().enumerate() {
            for c in 0..axes.len() {
                compat[c * classes + k] = row[c / 64] >> (c % 64) & 1 == 1;
            }
        }
        // Incoming edges bucketed by (receiver, class of the cross axis), counting sort: a stage-1
        // target of class k has handover predecessors only through edges of class k.
        let buckets = classes.max(1);
        let bucket = |&(to, _, a): &(u32, u32, u32)| {
            to as usize * buckets
                + if rule.robust {
                    axis_class[a as usize] as usize
                } else {
                    0
                }
        };
        let mut offsets = vec![0u32; g.nodes.len() * buckets + 1];
        for e in &raw {
            offsets[bucket(e) + 1] += 1;
        }
        for i in 1..offsets.len() {
            offsets[i] += offsets[i - 1];
        }
        let mut fill = offsets.clone();
        let mut incoming = vec![(0u32, 0u32); raw.len()];
        for e in &raw {
            let b = &mut fill[bucket(e)];
            incoming[*b as usize] = (e.1, e.2);
            *b += 1;
        }
        let mut f = Feasibility {
            rule,
            classes,
            n_grasps,
            pair_class,
            mates,
            compat,
            offsets,
            incoming,
            good: Vec::new(),
            keep: Vec::new(),
        };
        f.refresh(g);
        f
    }

    /// Search options with this summary's rule (and default costs).
    pub(crate) fn options(&self) -> SearchOptions {
        SearchOptions {
            robust: self.rule.robust,
            allow_surface_regrasp: self.rule.allow_surface_regrasp,
            perpendicular_tol_rad: self.rule.perpendicular_tol_rad,
            min_cross_angle_rad: self.rule.min_cross_angle_rad,
            ..SearchOptions::default()
        }
    }

    /// Whether this summary answers for `opts`.
    pub(crate) fn answers(&self, opts: &SearchOptions) -> bool {
        self.rule == Rule::of(opts)
    }

    fn slots(&self) -> usize {
        if self.rule.robust {
            self.classes + 2
        } else {
            2
        }
    }

    /// Recomputes the good and the kept labels from the graph's current invalid edges.
    pub(crate) fn refresh(&mut self, g: &RegraspGraph) {
        self.good = self.reach(g, false);
        self.keep = self.reach(g, true);
    }

    /// Class of the cross axis of a handover from grasp `giver` to grasp `receiver` (`u32::MAX`
    /// when unknown: such a stage-1 label is never pruned).
    pub(crate) fn pair_class(&self, giver: usize, receiver: usize) -> u32 {
        self.pair_class[giver * self.n_grasps + receiver]
    }

    /// False when the search may drop a label at graph node `node` with `stage` (and, in stage 1,
    /// the class of its cross axis) without changing its result (module doc, "Pruning").
    pub(crate) fn keeps(&self, node: usize, stage: u8, class: u32) -> bool {
        let slot = if !self.rule.robust || stage == 0 {
            0
        } else if stage >= 2 {
            self.classes + 1
        } else if class == NO_CLASS {
            return true;
        } else {
            1 + class as usize
        };
        self.keep[node * self.slots() + slot]
    }

    /// True when removing the edge `from -> to` (node ids) can change the summary: only an edge
    /// between two nodes that both have a good label can lie on a path to the tray.
    pub(crate) fn affected_by(&self, from: u32, to: u32) -> bool {
        let l = self.slots();
        let any = |n: u32| self.good[n as usize * l..(n as usize + 1) * l].contains(&true);
        any(from) && any(to)
    }

    /// False when no first transfer from any of `starts` (the pick at a query's start pose, stage 0)
    /// reaches a good label: then the search cannot find a plan.
    pub(crate) fn start_may_reach(&self, g: &RegraspGraph, starts: &[Node]) -> bool {
        let l = self.slots();
        let n_grasps = g.model.grasps.len();
        starts.iter().any(|s| {
            let from = (s.arm, s.state, s.grasp);
            g.arm_grasp_nodes[s.arm * n_grasps + s.grasp]
                .iter()
                .any(|&m| {
                    let to_surface = matches!(
                        g.states[g.nodes[m as usize].state].kind,
                        StateKind::Surface { .. }
                    );
                    (self.rule.allow_surface_regrasp || !to_surface)
                        && self.good[m as usize * l]
                        && !g.is_invalid(from, g.key(m))
                })
        })
    }

    /// Backward reachability from the goal labels over the reversed search steps: the good labels,
    /// or with `with_mates` the kept labels (closed under slot-mates as well).
    fn reach(&self, g: &RegraspGraph, with_mates: bool) -> Vec<bool> {
        let n = g.nodes.len();
        let l = self.slots();
        let k_n = self.classes;
        let stage2 = k_n + 1;
        let robust = self.rule.robust;
        let allow = self.rule.allow_surface_regrasp;
        let n_grasps = g.model.grasps.len();
        let n_stations = g.layout.stations.len();
        let kind: Vec<Kind> = g
            .nodes
            .iter()
            .map(|nd| match g.states[nd.state].kind {
                StateKind::Surface { .. } => Kind::Surface,
                StateKind::Air { .. } => Kind::Air,
                StateKind::Tray { .. } => Kind::Tray,
            })
            .collect();
        let station: Vec<usize> = g.nodes.iter().map(|nd| g.station(nd.state)).collect();
        // Invalid edges into each graph node, by the key of the node they come from.
        let mut blocked: HashMap<u32, Vec<NodeKey>> = HashMap::new();
        for &(from, to) in g.invalid_edges() {
            if let Some(id) = g.node_id(to) {
                blocked.entry(id).or_default().push(from);
            }
        }
        let mut marks = Marks {
            marked: vec![false; n * l],
            work: Vec::new(),
            slots: l,
            mates: None,
        };
        if with_mates {
            marks.mates = Some((&kind, &self.mates));
        }
        for m in (0..n).filter(|&m| kind[m] == Kind::Tray) {
            marks.mark(m * l + if robust { stage2 } else { 0 });
        }
        // Transfer groups (arm, grasp, station of the target, slot) already swept in full.
        let mut swept = vec![false; g.arm_grasp_nodes.len() * n_stations * l];
        while let Some(label) = marks.work.pop() {
            let (m, s) = (label / l, label % l);
            let nm = &g.nodes[m];
            let into = blocked.get(&(m as u32));
            let is_blocked = |p: usize| into.is_some_and(|v| v.contains(&g.key(p as u32)));
            // Transfers into m: same arm and grasp, from another station; the tray does not expand.
            // Putting the part down (into a surface node) resets the stage, so every label of the
            // carrying node leads to slot 0; elsewhere the stage is kept.
            if kind[m] != Kind::Surface || (allow && s == 0) {
                let group = nm.arm * n_grasps + nm.grasp;
                let memo = (group * n_stations + station[m]) * l + s;
                if into.is_some() || !swept[memo] {
                    if into.is_none() {
                        swept[memo] = true;
                    }
                    for &p in &g.arm_grasp_nodes[group] {
                        let p = p as usize;
                        if station[p] == station[m] || kind[p] == Kind::Tray || is_blocked(p) {
                            continue;
                        }
                        match (kind[m], kind[p]) {
                            (_, Kind::Surface) if kind[m] == Kind::Surface || s == 0 => {
                                marks.mark(p * l);
                                marks.mark(p * l + 1);
                            }
                            (_, Kind::Surface) => {}
                            (Kind::Surface, _) if robust => {
                                for q in 0..l {
                                    marks.mark(p * l + q);
                                }
                            }
                            _ => marks.mark(p * l + s),
                        }
                    }
                }
            }
            // Surface regrasp into m: the same arm put the part down here with another grasp.
            if kind[m] == Kind::Surface && allow && s == 1 {
                for &p in &g.state_nodes[nm.state] {
                    let p = p as usize;
                    if p != m && g.nodes[p].arm == nm.arm && !is_blocked(p) {
                        marks.mark(p * l);
                    }
                }
            }
            // Handovers into m. Rule on (module doc): stage 0 -> 1 (class of c); stage 1 (class k)
            // -> 2 when compatible, else -> 1 (class of c); stage 2 -> 2.
            if kind[m] != Kind::Surface && !(robust && s == 0) {
                let buckets = k_n.max(1);
                let (lo, hi) = if robust && s != stage2 {
                    (m * buckets + s - 1, m * buckets + s)
                } else {
                    (m * buckets, (m + 1) * buckets)
                };
                let edges = &self.incoming[self.offsets[lo] as usize..self.offsets[hi] as usize];
                for &(p, c) in edges {
                    let p = p as usize;
                    if is_blocked(p) {
                        continue;
                    }
                    if !robust {
                        if s == 0 {
                            marks.mark(p * l);
                        }
                        continue;
                    }
                    let c = c as usize;
                    let row = &self.compat[c * k_n..(c + 1) * k_n];
                    if s == stage2 {
                        marks.mark(p * l + stage2);
                        for (k, &ok) in row.iter().enumerate() {
                            if ok {
                                marks.mark(p * l + 1 + k);
                            }
                        }
                    } else {
                        marks.mark(p * l);
                        for (k, &ok) in row.iter().enumerate() {
                            if !ok {
                                marks.mark(p * l + 1 + k);
                            }
                        }
                    }
                }
            }
        }
        marks.marked
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::CellLayout;
    use crate::grasp::{GraspParams, Gripper};
    use crate::regrasp::{GraphParams, PartModel};
    use std::collections::{BTreeSet, HashSet};

    /// The search's steps out of summary label `(m, slot)`, written forwards and independently of
    /// the backward pass (rule on, surface regrasps allowed), with class representatives for the
    /// cross-axis test. Returns the successor labels.
    fn successors(
        g: &RegraspGraph,
        f: &Feasibility,
        reps: &HashMap<u32, Vector3<f64>>,
        m: usize,
        slot: usize,
    ) -> Vec<usize> {
        let l = f.slots();
        let stage2 = f.classes + 1;
        let kind = |i: usize| g.states[g.nodes[i].state].kind;
        let surface = |i: usize| matches!(kind(i), StateKind::Surface { .. });
        let nm = &g.nodes[m];
        let mut out = Vec::new();
        if matches!(kind(m), StateKind::Tray { .. }) {
            return out;
        }
        for &t in &g.arm_grasp_nodes[nm.arm * g.model.grasps.len() + nm.grasp] {
            let t = t as usize;
            if g.station(g.nodes[t].state) == g.station(nm.state)
                || g.is_invalid(g.key(m as u32), g.key(t as u32))
            {
                continue;
            }
            out.push(if surface(t) || surface(m) {
                t * l
            } else {
                t * l + slot
            });
        }
        if surface(m) {
            if slot == 0 {
                for &t in &g.state_nodes[nm.state] {
                    let t = t as usize;
                    if t != m
                        && g.nodes[t].arm == nm.arm
                        && !g.is_invalid(g.key(m as u32), g.key(t as u32))
                    {
                        out.push(t * l + 1);
                    }
                }
            }
            return out;
        }
        let opts = f.options();
        for e in &g.handovers[m] {
            let t = e.to as usize;
            if e.axes_cos > opts.perpendicular_tol_rad.sin()
                || g.is_invalid(g.key(m as u32), g.key(e.to))
            {
                continue;
            }
            let c = f.pair_class(nm.grasp, g.nodes[t].grasp);
            let next = if slot == 0 {
                1 + c as usize
            } else if slot == stage2 {
                stage2
            } else {
                let stored = reps[&((slot - 1) as u32)];
                if e.cross_axis_part.dot(&stored).abs() <= opts.min_cross_angle_rad.cos() {
                    stage2
                } else {
                    1 + c as usize
                }
            };
            out.push(t * l + next);
        }
        out
    }

    #[test]
    fn backward_passes_match_the_forward_steps() {
        let part = crate::parts::catalog_part("cam_lever").unwrap();
        let model = PartModel::new(part, Gripper::default(), &GraspParams::default()).unwrap();
        let mut g =
            RegraspGraph::build(model, CellLayout::four_arm(), GraphParams::default()).unwrap();
        // Some invalid edges of each kind: every 7th handover edge, and transfers out of one node.
        let mut bad = Vec::new();
        for (i, es) in g.handovers.iter().enumerate() {
            for e in es.iter().step_by(7) {
                bad.push((g.key(i as u32), g.key(e.to)));
            }
        }
        let n0 = g.nodes[0].clone();
        for &t in &g.arm_grasp_nodes[n0.arm * g.model.grasps.len() + n0.grasp] {
            bad.push((g.key(0), g.key(t)));
        }
        g.invalidate_edges(bad);
        let f = g
            .feasibility_for(&SearchOptions::default())
            .unwrap()
            .clone();
        assert!(f.classes >= 2, "{} classes", f.classes);
        let l = f.slots();
        let stage2 = f.classes + 1;
        // Class representatives and the classes found in each axis bin.
        let mut reps = HashMap::new();
        let mut bins: HashMap<u16, BTreeSet<u32>> = HashMap::new();
        for (i, es) in g.handovers.iter().enumerate() {
            for e in es {
                let c = f.pair_class(g.nodes[i].grasp, g.nodes[e.to as usize].grasp);
                if c != NO_CLASS {
                    reps.entry(c).or_insert(e.cross_axis_part);
                    bins.entry(axis_bin(&e.cross_axis_part))
                        .or_default()
                        .insert(c);
                }
            }
        }
        assert_eq!(reps.len(), f.classes);
        let mut goals = HashSet::new();
        for m in 0..g.nodes.len() {
            if matches!(g.states[g.nodes[m].state].kind, StateKind::Tray { .. }) {
                goals.insert(m * l + stage2);
            }
        }
        let surface =
            |m: usize| matches!(g.states[g.nodes[m].state].kind, StateKind::Surface { .. });
        let (mut good_count, mut keep_count) = (0, 0);
        for m in 0..g.nodes.len() {
            let slots = if surface(m) { 0..2 } else { 0..l };
            for s in slots {
                let x = m * l + s;
                let succ = successors(&g, &f, &reps, m, s);
                // Closed under predecessors ...
                for &y in &succ {
                    assert!(
                        !f.good[y] || f.good[x],
                        "good {y} but not its predecessor {x}"
                    );
                    assert!(
                        !f.keep[y] || f.keep[x],
                        "kept {y} but not its predecessor {x}"
                    );
                }
                // ... and good only for a reason.
                if f.good[x] {
                    assert!(goals.contains(&x) || succ.iter().any(|&y| f.good[y]));
                    good_count += 1;
                }
                assert!(f.keep[x] || !f.good[x], "good but not kept: {x}");
                keep_count += f.keep[x] as usize;
            }
            // Slot-mates are kept together.
            if surface(m) {
                assert_eq!(f.keep[m * l], f.keep[m * l + 1]);
            } else {
                for classes in bins.values() {
                    let v: BTreeSet<bool> = classes
                        .iter()
                        .map(|&k| f.keep[m * l + 1 + k as usize])
                        .collect();
                    assert!(
                        v.len() <= 1,
                        "node {m}: classes {classes:?} of one bin split"
                    );
                }
            }
        }
        assert!(good_count > 0 && keep_count >= good_count);
        // A fresh summary from the same invalid edges is the same.
        let fresh = Feasibility::new(&g, &SearchOptions::default());
        assert_eq!(fresh.good, f.good);
        assert_eq!(fresh.keep, f.keep);
    }
}
