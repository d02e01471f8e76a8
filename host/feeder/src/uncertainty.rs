//! Pose uncertainty along a regrasp plan: the error each grasp and release adds, and the errors the
//! jaws and surfaces take away (Wan et al., Sec. IV-B).
//!
//! The error of the part's pose relative to where the planner believes it is, delta = (dt, dtheta)
//! (translation of the centre of mass, small rotation; part frame; m, rad), is a zero-mean Gaussian
//! with covariance Sigma (6 x 6). Contacts are linear constraints C delta = 0:
//! - flat jaws of a grasp with centre c and closing axis a (part frame) centre the part along a,
//!   row [a^T, (c x a)^T], and, when the flat contact patch is long enough along the pad, align it,
//!   rows [0, x^T] and/or [0, z^T] (the pad's in-plane axes);
//! - a surface under facet normal n fixes the height, row [n^T, 0], and the tilt, rows [0, u^T], [0, w^T].
//!
//! A contact moves the part by the smallest correction that satisfies all constraints at once, in the
//! metric W = diag(1, 1, 1, L^2, L^2, L^2) (L the part radius):
//!   delta' = P delta,  P = I - W^-1 C^T (C W^-1 C^T)^+ C,  Sigma' = P Sigma P^T,
//! and then adds its own noise (slip, centring residual, release). Two flat-jaw grasps with
//! perpendicular closing axes a, b held together constrain everything except the translation along
//! a x b; a second such handover whose cross axis is not parallel removes that one too.
//!
//! The kitting error is the in-tray-plane displacement of the footprint corners r:
//! e(r) = (I - n n^T)(dt + dtheta x r); we report 2 sqrt(lambda_max(Cov e(r))) at the worst corner.

use crate::grasp::Grasp;
use crate::placement::Placement;
use crate::regrasp::{Plan, PlanNode, RegraspGraph, StateKind, StepKind};
use nalgebra::{DMatrix, Matrix3, Point3, SMatrix, SVector, Vector3};
use rand::{Rng, RngExt};

/// 6 x 6 covariance of (dt, dtheta).
pub type Cov6 = SMatrix<f64, 6, 6>;
type Row6 = SVector<f64, 6>;

/// Noise of each operation (standard deviations, m and rad).
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseModel {
    /// 2-D pose estimation on the isolation surface, in-plane translation.
    pub vision_m: f64,
    /// 2-D pose estimation, yaw.
    pub vision_rad: f64,
    /// Arm positioning (repeatability), translation.
    pub robot_m: f64,
    /// Arm positioning, rotation.
    pub robot_rad: f64,
    /// Residual along a constrained jaw direction (centring), translation.
    pub jaw_centre_m: f64,
    /// Residual about a constrained jaw direction (alignment), rotation.
    pub jaw_align_rad: f64,
    /// Slip in the free directions when picking a part off a surface, translation.
    pub pick_slip_m: f64,
    /// Slip about free axes when picking off a surface, rotation.
    pub pick_slip_rad: f64,
    /// Slip in the receiver's free directions during a handover (the giver still holds the part).
    pub handover_slip_m: f64,
    /// Handover slip, rotation.
    pub handover_slip_rad: f64,
    /// The part settling on a surface when the jaws open, in-plane translation.
    pub release_m: f64,
    /// Release on a surface, yaw.
    pub release_rad: f64,
    /// Release into the tray pocket (the part is set down, not dropped), translation.
    pub tray_release_m: f64,
    /// Release into the tray pocket, yaw.
    pub tray_release_rad: f64,
}

impl Default for NoiseModel {
    /// Our assumptions (not measured; see README): 0.15 mm / 0.3 deg vision, 0.02 mm robot
    /// repeatability, 0.4 mm / 1 deg slip when picking off a surface, 0.5 mm / 1.5 deg when a part
    /// is let go onto a surface, 0.05 mm / 0.1 deg slip in a handover.
    fn default() -> Self {
        let d = |x: f64| x.to_radians();
        NoiseModel {
            vision_m: 0.15e-3,
            vision_rad: d(0.3),
            robot_m: 0.02e-3,
            robot_rad: d(0.01),
            jaw_centre_m: 0.05e-3,
            jaw_align_rad: d(0.2),
            pick_slip_m: 0.4e-3,
            pick_slip_rad: d(1.0),
            handover_slip_m: 0.05e-3,
            handover_slip_rad: d(0.1),
            release_m: 0.5e-3,
            release_rad: d(1.5),
            tray_release_m: 0.1e-3,
            tray_release_rad: d(0.2),
        }
    }
}

fn row(t: Vector3<f64>, r: Vector3<f64>) -> Row6 {
    Row6::from_column_slice(&[t.x, t.y, t.z, r.x, r.y, r.z])
}

/// Constraint rows of a flat-jaw grasp (module doc).
pub fn jaw_rows(g: &Grasp) -> Vec<Row6> {
    let c = g.pose_part_tcp.translation.vector;
    let r = g.pose_part_tcp.rotation;
    let (x, a, z) = (r * Vector3::x(), r * Vector3::y(), r * Vector3::z());
    let mut rows = vec![row(a, c.cross(&a))];
    if g.pads.blocks_rot_x {
        rows.push(row(Vector3::zeros(), x));
    }
    if g.pads.blocks_rot_z {
        rows.push(row(Vector3::zeros(), z));
    }
    rows
}

fn plane_axes(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let h = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = n.cross(&h).normalize();
    (u, n.cross(&u))
}

/// Constraint rows of a surface under the facet of `p` (module doc).
pub fn surface_rows(p: &Placement) -> Vec<Row6> {
    let n = p.normal_part;
    let (u, w) = plane_axes(&n);
    vec![
        row(n, Vector3::zeros()),
        row(Vector3::zeros(), u),
        row(Vector3::zeros(), w),
    ]
}

/// The W-metric projection P onto the null space of the stacked rows (module doc).
pub fn projection(rows: &[Row6], length_m: f64) -> Cov6 {
    let w_inv = Cov6::from_diagonal(&Row6::from_column_slice(&[
        1.0,
        1.0,
        1.0,
        1.0 / (length_m * length_m),
        1.0 / (length_m * length_m),
        1.0 / (length_m * length_m),
    ]));
    let c = DMatrix::from_fn(rows.len(), 6, |i, j| rows[i][j]);
    let w_inv_d = DMatrix::from_fn(6, 6, |i, j| w_inv[(i, j)]);
    let m = &c * &w_inv_d * c.transpose();
    let m_pinv = m
        .pseudo_inverse(1e-12)
        .unwrap_or_else(|_| DMatrix::zeros(rows.len(), rows.len()));
    let corr = &w_inv_d * c.transpose() * m_pinv * &c;
    Cov6::identity() - Cov6::from_fn(|i, j| corr[(i, j)])
}

fn diag_in(axes_t: &[(Vector3<f64>, f64)], axes_r: &[(Vector3<f64>, f64)]) -> Cov6 {
    let mut s = Cov6::zeros();
    for (a, sd) in axes_t {
        let r = row(*a, Vector3::zeros());
        s += r * r.transpose() * (sd * sd);
    }
    for (a, sd) in axes_r {
        let r = row(Vector3::zeros(), *a);
        s += r * r.transpose() * (sd * sd);
    }
    s
}

/// Isotropic noise: translation sd `t` and rotation sd `r` on every axis.
fn isotropic(t: f64, r: f64) -> Cov6 {
    Cov6::from_diagonal(&Row6::from_column_slice(&[
        t * t,
        t * t,
        t * t,
        r * r,
        r * r,
        r * r,
    ]))
}

/// Noise a grasp adds in its own frame: centring/alignment residual where the jaws constrain, slip
/// (`slip_m`, `slip_rad`) where they do not.
fn grasp_noise(g: &Grasp, noise: &NoiseModel, slip_m: f64, slip_rad: f64) -> Cov6 {
    let r = g.pose_part_tcp.rotation;
    let (x, a, z) = (r * Vector3::x(), r * Vector3::y(), r * Vector3::z());
    let rx = if g.pads.blocks_rot_x {
        noise.jaw_align_rad
    } else {
        slip_rad
    };
    let rz = if g.pads.blocks_rot_z {
        noise.jaw_align_rad
    } else {
        slip_rad
    };
    diag_in(
        &[(a, noise.jaw_centre_m), (x, slip_m), (z, slip_m)],
        &[(a, slip_rad), (x, rx), (z, rz)],
    )
}

/// The uncertainty propagator for one part.
#[derive(Debug, Clone)]
pub struct Propagator<'a> {
    /// Noise magnitudes.
    pub noise: &'a NoiseModel,
    /// Characteristic length of the metric, m (the part radius).
    pub length_m: f64,
}

impl Propagator<'_> {
    /// Covariance right after the 2-D pose estimate of the part resting in placement `p`.
    pub fn vision(&self, p: &Placement) -> Cov6 {
        let (u, w) = plane_axes(&p.normal_part);
        diag_in(
            &[(u, self.noise.vision_m), (w, self.noise.vision_m)],
            &[(p.normal_part, self.noise.vision_rad)],
        )
    }

    /// Picking the part off a surface (placement `p`) with grasp `g`.
    pub fn pick_from_surface(&self, s: &Cov6, g: &Grasp, p: &Placement) -> Cov6 {
        let mut rows = jaw_rows(g);
        rows.extend(surface_rows(p));
        let pr = projection(&rows, self.length_m);
        let s = s + isotropic(self.noise.robot_m, self.noise.robot_rad);
        pr * s * pr.transpose()
            + grasp_noise(
                g,
                self.noise,
                self.noise.pick_slip_m,
                self.noise.pick_slip_rad,
            )
    }

    /// Handing the part from grasp `giver` to grasp `receiver` (both held at once, then the giver opens).
    pub fn handover(&self, s: &Cov6, giver: &Grasp, receiver: &Grasp) -> Cov6 {
        let mut rows = jaw_rows(giver);
        rows.extend(jaw_rows(receiver));
        let pr = projection(&rows, self.length_m);
        let s = s + isotropic(self.noise.robot_m, self.noise.robot_rad);
        pr * s * pr.transpose()
            + grasp_noise(
                receiver,
                self.noise,
                self.noise.handover_slip_m,
                self.noise.handover_slip_rad,
            )
    }

    /// Letting the part go onto a surface in placement `p` (`tray`: set down into the tray pocket).
    pub fn release(&self, s: &Cov6, p: &Placement, tray: bool) -> Cov6 {
        let pr = projection(&surface_rows(p), self.length_m);
        let (u, w) = plane_axes(&p.normal_part);
        let (t, r) = if tray {
            (self.noise.tray_release_m, self.noise.tray_release_rad)
        } else {
            (self.noise.release_m, self.noise.release_rad)
        };
        let s = s + isotropic(self.noise.robot_m, self.noise.robot_rad);
        pr * s * pr.transpose() + diag_in(&[(u, t), (w, t)], &[(p.normal_part, r)])
    }
}

/// 2-sigma bound of the worst point's displacement, m: max over `points` of
/// `2 sqrt(lambda_max(Q J Sigma J^T Q^T))`, `J = [I, -[r]x]`, `Q = I - n n^T` (or I when `plane_normal` is None).
pub fn worst_point_2sigma_m(
    s: &Cov6,
    points: &[Point3<f64>],
    plane_normal: Option<&Vector3<f64>>,
) -> f64 {
    let q = plane_normal.map_or(Matrix3::identity(), |n| {
        Matrix3::identity() - n * n.transpose()
    });
    points
        .iter()
        .map(|r| {
            let mut j = SMatrix::<f64, 3, 6>::zeros();
            j.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&Matrix3::identity());
            j.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&(-r.coords.cross_matrix()));
            let c = q * j * s * j.transpose() * q.transpose();
            let l = c.symmetric_eigenvalues().max().max(0.0);
            2.0 * l.sqrt()
        })
        .fold(0.0, f64::max)
}

/// One entry of an uncertainty trace.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceEntry {
    /// What happened.
    pub label: String,
    /// Covariance after it.
    pub cov: Cov6,
    /// 2-sigma worst-vertex displacement after it, m.
    pub error_2sigma_m: f64,
}

/// Error trace of a plan, from the vision estimate to the seat in the tray. `start_placement` is the
/// placement the part rests in at the start. The last entry's error is the kitting error (in the
/// tray plane, at the footprint corners).
pub fn trace_plan(
    graph: &RegraspGraph,
    plan: &Plan,
    start_placement: usize,
    noise: &NoiseModel,
) -> Vec<TraceEntry> {
    let m = &graph.model;
    let prop = Propagator {
        noise,
        length_m: m.part.radius_m(),
    };
    let placement_of = |n: &PlanNode| match n.state {
        usize::MAX => Some(start_placement),
        s => match graph.states[s].kind {
            StateKind::Surface { placement, .. } => Some(placement),
            StateKind::Tray { .. } => Some(m.slot.placement),
            StateKind::Air { .. } => None,
        },
    };
    let hull = &m.hull_part_m;
    let entry = |label: String, cov: Cov6| TraceEntry {
        error_2sigma_m: worst_point_2sigma_m(&cov, hull, None),
        label,
        cov,
    };
    let start = &m.placements[start_placement];
    let mut s = prop.vision(start);
    let mut out = vec![entry("2-D pose estimate".to_string(), s)];
    for (i, (node, step)) in plan.nodes.iter().zip(&plan.steps).enumerate() {
        let g = &m.grasps[node.grasp];
        let arm = &graph.layout.arms[node.arm].name;
        match step {
            StepKind::Pick => {
                s = prop.pick_from_surface(&s, g, start);
                out.push(entry(format!("{arm} picks"), s));
            }
            StepKind::Transfer => {
                let kind = if node.state == usize::MAX {
                    None
                } else {
                    Some(graph.states[node.state].kind)
                };
                match (kind, placement_of(node)) {
                    (Some(StateKind::Tray { .. }), Some(p)) => {
                        s = prop.release(&s, &m.placements[p], true);
                        let n = m.placements[p].normal_part;
                        let footprint = &m.placements[p].facet_part_m;
                        let mut pts = footprint.clone();
                        pts.extend(hull.iter().copied());
                        out.push(TraceEntry {
                            label: format!("{arm} kits"),
                            error_2sigma_m: worst_point_2sigma_m(&s, &pts, Some(&n)),
                            cov: s,
                        });
                    }
                    (Some(StateKind::Surface { .. }), Some(p)) => {
                        s = prop.release(&s, &m.placements[p], false);
                        out.push(entry(format!("{arm} puts it down"), s));
                    }
                    _ => {
                        s += isotropic(noise.robot_m, noise.robot_rad);
                    }
                }
            }
            StepKind::SurfaceRegrasp => {
                if let Some(p) = placement_of(node) {
                    s = prop.pick_from_surface(&s, g, &m.placements[p]);
                    out.push(entry(format!("{arm} regrasps"), s));
                }
            }
            StepKind::Handover { .. } => {
                let giver = &m.grasps[plan.nodes[i - 1].grasp];
                s = prop.handover(&s, giver, g);
                out.push(entry(format!("handover to {arm}"), s));
            }
        }
    }
    out
}

/// Draws one pose error from N(0, Sigma) (eigen-decomposition; Sigma may be singular).
pub fn sample_error(s: &Cov6, rng: &mut impl Rng) -> Row6 {
    let eig = s.symmetric_eigen();
    let mut z = Row6::zeros();
    for i in 0..6 {
        let sd = eig.eigenvalues[i].max(0.0).sqrt();
        // Box-Muller.
        let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random::<f64>());
        let n = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        z += eig.eigenvectors.column(i) * (sd * n);
    }
    z
}

/// Largest in-plane displacement (m) of `points` for a pose error `e` seated on a plane of normal `n`.
pub fn lateral_displacement_m(e: &Row6, points: &[Point3<f64>], n: &Vector3<f64>) -> f64 {
    let dt = Vector3::new(e[0], e[1], e[2]);
    let dr = Vector3::new(e[3], e[4], e[5]);
    points
        .iter()
        .map(|r| {
            let d = dt + dr.cross(&r.coords);
            (d - n * n.dot(&d)).norm()
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn grasp_with_axis(axis: Vector3<f64>, approach: Vector3<f64>) -> Grasp {
        let y = axis.normalize();
        let z = approach.normalize();
        let x = y.cross(&z);
        let r = nalgebra::Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
        Grasp {
            pose_part_tcp: nalgebra::Isometry3::from_parts(
                nalgebra::Translation3::identity(),
                nalgebra::UnitQuaternion::from_rotation_matrix(&r),
            ),
            width_m: 0.01,
            opening_m: 0.016,
            alignment: 1.0,
            pads: crate::grasp::PadConstraint {
                blocks_rot_x: true,
                blocks_rot_z: true,
            },
            contact_pair: 0,
        }
    }

    #[test]
    fn projection_is_idempotent_and_kills_the_constraints() {
        let g = grasp_with_axis(Vector3::x(), Vector3::z());
        let rows = jaw_rows(&g);
        let p = projection(&rows, 0.02);
        assert_relative_eq!(p * p, p, epsilon = 1e-9);
        for r in &rows {
            assert!((r.transpose() * p).norm() < 1e-9);
        }
    }

    #[test]
    fn perpendicular_handover_leaves_only_the_cross_axis() {
        // Flat-jaw grasps along x and y held together: only translation along z = x X y survives.
        let a = grasp_with_axis(Vector3::x(), Vector3::z());
        let b = grasp_with_axis(Vector3::y(), Vector3::z());
        let mut rows = jaw_rows(&a);
        rows.extend(jaw_rows(&b));
        let p = projection(&rows, 0.02);
        let s = p * isotropic(1e-3, 0.05) * p.transpose();
        assert_relative_eq!(s[(2, 2)], 1e-6, max_relative = 1e-9);
        assert!(s.norm() - s[(2, 2)] < 1e-15);
        // A parallel handover keeps three free directions.
        let c = grasp_with_axis(Vector3::x(), Vector3::y());
        let mut rows = jaw_rows(&a);
        rows.extend(jaw_rows(&c));
        let p = projection(&rows, 0.02);
        let rank = (p * isotropic(1.0, 1.0) * p.transpose()).rank(1e-9);
        assert_eq!(rank, 3);
    }

    #[test]
    fn sampled_errors_have_the_covariance() {
        let s = isotropic(1e-3, 0.01) + diag_in(&[(Vector3::x(), 2e-3)], &[]);
        let mut rng = <rand::rngs::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(3);
        let n = 20000;
        let mut acc = 0.0;
        for _ in 0..n {
            let e = sample_error(&s, &mut rng);
            acc += e[0] * e[0];
        }
        assert_relative_eq!(acc / n as f64, s[(0, 0)], max_relative = 0.05);
    }
}

/// Error traces of the same part kitted by the four-arm cell with the robustness rule (two
/// non-parallel perpendicular handovers) and by a single arm that regrasps on the surface, both
/// starting from placement `start` (chosen different from the tray placement, so the single arm has
/// to regrasp unless its wrist can turn the part over in the air).
pub fn single_vs_two_handovers(
    four_arm: &RegraspGraph,
    single_arm: &RegraspGraph,
    start: usize,
    yaw_rad: f64,
    noise: &NoiseModel,
) -> Result<Comparison, crate::regrasp::SearchError> {
    let pose = |g: &RegraspGraph| {
        g.surface_pose(start, yaw_rad)
            .ok_or(crate::regrasp::SearchError::NoStartGrasp)
    };
    let robust = crate::regrasp::SearchOptions::default();
    let two = four_arm.plan(&pose(four_arm)?, &robust)?;
    let single_opts = crate::regrasp::SearchOptions {
        robust: false,
        ..robust
    };
    let one = single_arm.plan(&pose(single_arm)?, &single_opts)?;
    Ok(Comparison {
        two_handovers: trace_plan(four_arm, &two, start, noise),
        single_arm: trace_plan(single_arm, &one, start, noise),
        single_arm_regrasps: one.surface_regrasps(),
    })
}

/// Kitting errors (m) of both plans of [`single_vs_two_handovers`] as the slip of a pick off the
/// surface grows (translation `slips_m`, rotation scaled in proportion to the default): rows of
/// (slip, two-handover error, single-arm error).
pub fn slip_sweep(
    four_arm: &RegraspGraph,
    single_arm: &RegraspGraph,
    start: usize,
    yaw_rad: f64,
    noise: &NoiseModel,
    slips_m: &[f64],
) -> Result<Vec<(f64, f64, f64)>, crate::regrasp::SearchError> {
    slips_m
        .iter()
        .map(|&slip| {
            let n = NoiseModel {
                pick_slip_m: slip,
                pick_slip_rad: noise.pick_slip_rad * slip / noise.pick_slip_m.max(1e-12),
                ..noise.clone()
            };
            let (two, one) = single_vs_two_handovers(four_arm, single_arm, start, yaw_rad, &n)?
                .kitting_errors_m();
            Ok((slip, two, one))
        })
        .collect()
}

/// Error traces of one start, kitted two ways ([`single_vs_two_handovers`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Four arms, two non-parallel perpendicular handovers.
    pub two_handovers: Vec<TraceEntry>,
    /// One arm, regrasping on the surface.
    pub single_arm: Vec<TraceEntry>,
    /// Surface regrasps in the single-arm plan.
    pub single_arm_regrasps: usize,
}

impl Comparison {
    /// Final (kitting) errors, m: (two handovers, single arm).
    pub fn kitting_errors_m(&self) -> (f64, f64) {
        let last = |t: &[TraceEntry]| t.last().map_or(f64::NAN, |e| e.error_2sigma_m);
        (last(&self.two_handovers), last(&self.single_arm))
    }
}
