//! The planar chain built from a design: link inertias, elastic joints and their limits, and the
//! kinematics and rigid-body dynamics of the chain (mass matrix, Coriolis and gravity forces).
//!
//! Order follows the design: unit 0 is the tip, the last unit is the root and is clamped to the base;
//! joint j rotates units 0..=j about the hinge at unit j's root-side joint point.

use spirob_design::geometry::{self, Pose2, Vec2};
use spirob_design::SpiralDesign;

use super::BodyParams;

/// Inertial and geometric data of one unit, in its local frame.
#[derive(Debug, Clone)]
pub(crate) struct Link {
    pub mass_kg: f64,
    /// Moment of inertia about the centre of mass (out of the plane), kg m^2.
    pub inertia_kg_m2: f64,
    pub com_local_m: Vec2,
    /// Outline, counter-clockwise (see `Unit::outline_m`).
    pub outline_m: [Vec2; 6],
    /// The two convex halves, counter-clockwise.
    pub halves_m: [[Vec2; 4]; 2],
    /// Radius of a circle about the centre of mass that holds the unit, m.
    pub bound_radius_m: f64,
}

/// One elastic joint.
#[derive(Debug, Clone)]
pub(crate) struct JointModel {
    /// Bending stiffness of the elastic layer, N m/rad.
    pub stiffness_nm_per_rad: f64,
    /// Viscous damping, N m s/rad.
    pub damping_nm_s_per_rad: f64,
    /// Angle at which the faces touch, rad (both sides).
    pub limit_rad: f64,
    /// Contact stiffness of the touching faces, N m/rad.
    pub limit_stiffness_nm_per_rad: f64,
    /// Damping of the touching faces, N m s/rad.
    pub limit_damping_nm_s_per_rad: f64,
    /// The joint of the design (cable gaps).
    pub design: spirob_design::Joint,
}

/// Builds links and joints. Joint stiffness k = E I / l_h of the elastic layer bending over a hinge of
/// length l_h = `hinge_length_factor` x its thickness t, with I = depth t^3 / 12. Damping and limit
/// damping are `2 zeta sqrt(k I_distal)` with I_distal the inertia of the units beyond the joint about
/// the hinge in the straight body. The limit stiffness closes the faces by `limit_penetration_rad`
/// under `limit_reference_force_n` of cable tension.
pub(crate) fn build(design: &SpiralDesign, p: &BodyParams) -> (Vec<Link>, Vec<JointModel>) {
    let depth = design.params.depth_m;
    let links: Vec<Link> = design
        .units
        .iter()
        .map(|u| {
            let mass = u.mass_kg(p.density_kg_m3, depth);
            let outline = u.outline_m();
            let com = u.area.centroid_m;
            let bound = outline
                .iter()
                .map(|v| geometry::norm(geometry::sub(*v, com)))
                .fold(0.0, f64::max);
            Link {
                mass_kg: mass,
                inertia_kg_m2: u.area.polar_moment_m4 * depth * p.density_kg_m3,
                com_local_m: com,
                outline_m: outline,
                halves_m: [u.left_half_m, u.right_half_m()],
                bound_radius_m: bound,
            }
        })
        .collect();
    let straight = design.straight_poses();
    let joints = design
        .joints
        .iter()
        .map(|j| {
            let t = j.elastic_thickness_m;
            let second_moment = depth * t * t * t / 12.0;
            let k = p.elastic_modulus_pa * second_moment / (p.hinge_length_factor * t);
            let hinge = straight[j.index].origin_m;
            let distal: f64 = (0..=j.index)
                .map(|i| {
                    let c = straight[i].apply(links[i].com_local_m);
                    let r = geometry::sub(c, hinge);
                    links[i].inertia_kg_m2 + links[i].mass_kg * geometry::dot(r, r)
                })
                .sum();
            let k_lim = p.limit_reference_force_n * j.cable_arm_m / p.limit_penetration_rad;
            JointModel {
                stiffness_nm_per_rad: k,
                damping_nm_s_per_rad: 2.0 * p.joint_damping_ratio * (k * distal).sqrt(),
                limit_rad: j.limit_rad,
                limit_stiffness_nm_per_rad: k_lim,
                limit_damping_nm_s_per_rad: 2.0 * p.limit_damping_ratio * (k_lim * distal).sqrt(),
                design: j.clone(),
            }
        })
        .collect();
    (links, joints)
}

/// Positions and velocities of every unit for one state.
#[derive(Debug, Clone, Default)]
pub(crate) struct Kinematics {
    pub poses: Vec<Pose2>,
    /// Centres of mass, world, m.
    pub com_m: Vec<Vec2>,
    /// Angular velocity of each unit, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// Velocity of each unit's frame origin (its root-side joint), m/s.
    pub origin_vel_m_s: Vec<Vec2>,
}

impl Kinematics {
    /// Forward kinematics from the root (clamped at the identity pose).
    pub fn update(&mut self, links: &[Link], joints: &[JointModel], q: &[f64], qd: &[f64]) {
        let n = links.len();
        self.poses.resize(n, Pose2::default());
        self.com_m.resize(n, [0.0; 2]);
        self.omega_rad_s.resize(n, 0.0);
        self.origin_vel_m_s.resize(n, [0.0; 2]);
        self.poses[n - 1] = Pose2::default();
        self.omega_rad_s[n - 1] = 0.0;
        self.origin_vel_m_s[n - 1] = [0.0; 2];
        for j in (0..n - 1).rev() {
            let parent = self.poses[j + 1];
            let origin = parent.apply(joints[j].design.hinge_in_parent_m);
            self.poses[j] = Pose2 {
                origin_m: origin,
                angle_rad: parent.angle_rad + q[j],
            };
            let w_parent = self.omega_rad_s[j + 1];
            let r = geometry::sub(origin, parent.origin_m);
            self.origin_vel_m_s[j] = geometry::add(self.origin_vel_m_s[j + 1], perp(r, w_parent));
            self.omega_rad_s[j] = w_parent + qd[j];
        }
        for ((com, pose), link) in self.com_m.iter_mut().zip(&self.poses).zip(links) {
            *com = pose.apply(link.com_local_m);
        }
    }

    /// Velocity of a world point `p` moving with unit `i`, m/s.
    pub fn point_velocity(&self, i: usize, p: Vec2) -> Vec2 {
        geometry::add(
            self.origin_vel_m_s[i],
            perp(
                geometry::sub(p, self.poses[i].origin_m),
                self.omega_rad_s[i],
            ),
        )
    }

    /// Hinge of joint j (unit j's root-side joint point), world, m.
    pub fn hinge(&self, j: usize) -> Vec2 {
        self.poses[j].origin_m
    }
}

/// w z x r: the velocity of a point at r from a centre turning at w.
pub(crate) fn perp(r: Vec2, w: f64) -> Vec2 {
    [-w * r[1], w * r[0]]
}

/// Joint-space matrix sum_i w_i J_i^T J_i + I_i z^T z over the units' centres of mass (row-major,
/// n x n): M_jk = sum_{i <= min(j,k)} w_i (c_i - o_j).(c_i - o_k) + I_i, from prefix sums of w, w c and
/// w |c|^2 + I (the planar composite-rigid-body form). With (mass, inertia) weights it is the mass
/// matrix; with (damping, 0) it is the damping matrix of forces -c v at the centres of mass.
pub(crate) fn weighted_composite(weights: &[(f64, f64)], kin: &Kinematics, out: &mut [f64]) {
    let n = weights.len() - 1;
    let (mut s, mut v, mut qsum) = (0.0, [0.0; 2], 0.0);
    let mut prefix = Vec::with_capacity(n);
    for (i, &(w, inertia)) in weights.iter().enumerate().take(n) {
        let c = kin.com_m[i];
        s += w;
        v = geometry::add(v, geometry::scale(c, w));
        qsum += w * geometry::dot(c, c) + inertia;
        prefix.push((s, v, qsum));
    }
    for j in 0..n {
        for k in j..n {
            let (s, v, q) = prefix[j];
            let (oj, ok) = (kin.hinge(j), kin.hinge(k));
            let m = q - geometry::dot(v, geometry::add(oj, ok)) + s * geometry::dot(oj, ok);
            out[j * n + k] = m;
            out[k * n + j] = m;
        }
    }
}

/// Generalised forces of gravity and of the velocity-product (Coriolis, centrifugal) terms, added to
/// `f`: f_j += sum_{i <= j} (c_i - o_j) x m_i (g - a_i), with a_i the acceleration of unit i's centre
/// of mass at zero joint accelerations (recursion from the clamped root).
pub(crate) fn add_bias_forces(links: &[Link], kin: &Kinematics, gravity: Vec2, f: &mut [f64]) {
    let n_units = links.len();
    let mut acc_origin = [0.0; 2];
    let mut forces = vec![[0.0; 2]; n_units];
    for i in (0..n_units - 1).rev() {
        let parent = i + 1;
        let w_parent = kin.omega_rad_s[parent];
        let r = geometry::sub(kin.poses[i].origin_m, kin.poses[parent].origin_m);
        acc_origin = geometry::sub(acc_origin, geometry::scale(r, w_parent * w_parent));
        let w = kin.omega_rad_s[i];
        let rc = geometry::sub(kin.com_m[i], kin.poses[i].origin_m);
        let acc = geometry::sub(acc_origin, geometry::scale(rc, w * w));
        forces[i] = geometry::scale(geometry::sub(gravity, acc), links[i].mass_kg);
    }
    let (mut moment, mut total) = (0.0, [0.0; 2]);
    for j in 0..n_units - 1 {
        moment += geometry::cross(kin.com_m[j], forces[j]);
        total = geometry::add(total, forces[j]);
        f[j] += moment - geometry::cross(kin.hinge(j), total);
    }
}
