//! Kinematics of our 6-DoF industrial arm: an ortho-parallel arm with a spherical wrist, so the
//! inverse kinematics is analytic (up to eight solutions) — the structure of Brandstötter, Angerer and
//! Hofbaur, "An analytical solution of the inverse kinematics problem of industrial serial
//! manipulators with an ortho-parallel basis and a spherical wrist" (2014), with our own parameters
//! and zero lateral offset.
//!
//! Forward kinematics (base frame, z up; R_y, R_z elementary rotations):
//!   shoulder   S = R_z(q1) (a1, 0, c1)
//!   elbow      E = S + R_z(q1) R_y(q2) (0, 0, c2)
//!   wrist      W = E + R_03 (a2, 0, c3),            R_03 = R_z(q1) R_y(q2 + q3)
//!   flange     F = W + R_06 (0, 0, c4),             R_06 = R_03 R_z(q4) R_y(q5) R_z(q6)
//! At q = 0 the upper arm and the forearm point straight up. Inverse: q1 from the wrist centre's
//! azimuth (or azimuth + pi), q3 from the law of cosines in the arm plane,
//! |W - S|^2 = c2^2 + k^2 + 2 c2 k cos(q3 + psi) with k = sqrt(a2^2 + c3^2), psi = atan2(a2, c3),
//! q2 = atan2(d_x, d_z) - atan2(k sin(q3 + psi), c2 + k cos(q3 + psi)), and (q4, q5, q6) as the
//! ZYZ Euler angles of R_03^T R_06 (two wrist solutions).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;

/// Joint vector, rad.
pub type Joints = [f64; 6];

/// Geometry and limits of one arm (metres, radians, seconds).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmParams {
    /// Shoulder offset from the base axis, m.
    pub a1_m: f64,
    /// Elbow offset (perpendicular to the forearm), m.
    pub a2_m: f64,
    /// Shoulder height above the base, m.
    pub c1_m: f64,
    /// Upper arm length, m.
    pub c2_m: f64,
    /// Forearm length (elbow to wrist centre), m.
    pub c3_m: f64,
    /// Wrist centre to flange, m.
    pub c4_m: f64,
    /// Flange to gripper TCP along the flange z axis, m.
    pub tool_m: f64,
    /// Joint lower limits, rad.
    pub q_min_rad: Joints,
    /// Joint upper limits, rad.
    pub q_max_rad: Joints,
    /// Joint speed limits, rad/s.
    pub qd_max_rad_s: Joints,
    /// Joint acceleration limits, rad/s^2.
    pub qdd_max_rad_s2: Joints,
}

impl Default for ArmParams {
    /// Our small 6-DoF arm: about 0.75 m reach at the TCP, speeds of a 3 kg-class industrial arm.
    fn default() -> Self {
        let d = |x: f64| x.to_radians();
        ArmParams {
            a1_m: 0.05,
            a2_m: 0.03,
            c1_m: 0.35,
            c2_m: 0.30,
            c3_m: 0.30,
            c4_m: 0.08,
            tool_m: 0.075,
            q_min_rad: [
                d(-170.0),
                d(-100.0),
                d(-160.0),
                d(-190.0),
                d(-120.0),
                d(-360.0),
            ],
            q_max_rad: [d(170.0), d(135.0), d(160.0), d(190.0), d(120.0), d(360.0)],
            qd_max_rad_s: [3.4, 2.8, 3.4, 5.2, 5.2, 7.0],
            qdd_max_rad_s2: [10.0, 8.0, 10.0, 20.0, 20.0, 25.0],
        }
    }
}

fn rz(a: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), a)
}

fn ry(a: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), a)
}

/// Wraps an angle to (-pi, pi].
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w - 2.0 * PI
    } else {
        w
    }
}

impl ArmParams {
    /// Flange pose in the base frame (forward kinematics above).
    pub fn fk_flange(&self, q: &Joints) -> Isometry3<f64> {
        let r01 = rz(q[0]);
        let s = r01 * Vector3::new(self.a1_m, 0.0, self.c1_m);
        let e = s + r01 * ry(q[1]) * Vector3::new(0.0, 0.0, self.c2_m);
        let r03 = r01 * ry(q[1] + q[2]);
        let w = e + r03 * Vector3::new(self.a2_m, 0.0, self.c3_m);
        let r06 = r03 * rz(q[3]) * ry(q[4]) * rz(q[5]);
        let f = w + r06 * Vector3::new(0.0, 0.0, self.c4_m);
        Isometry3::from_parts(
            Translation3::from(f),
            UnitQuaternion::from_rotation_matrix(&r06),
        )
    }

    /// TCP pose in the base frame: flange * Trans(0, 0, tool).
    pub fn fk_tcp(&self, q: &Joints) -> Isometry3<f64> {
        self.fk_flange(q) * Isometry3::translation(0.0, 0.0, self.tool_m)
    }

    /// True when every joint is within its limits.
    pub fn within_limits(&self, q: &Joints) -> bool {
        (0..6).all(|i| q[i] >= self.q_min_rad[i] - 1e-12 && q[i] <= self.q_max_rad[i] + 1e-12)
    }

    /// All joint solutions (within limits) reaching the TCP pose `pose_base_tcp` (equations above).
    pub fn ik_tcp(&self, pose_base_tcp: &Isometry3<f64>) -> Vec<Joints> {
        let flange = pose_base_tcp * Isometry3::translation(0.0, 0.0, -self.tool_m);
        self.ik_flange(&flange)
    }

    /// All joint solutions (within limits) reaching the flange pose.
    pub fn ik_flange(&self, pose_base_flange: &Isometry3<f64>) -> Vec<Joints> {
        let r06: Matrix3<f64> = *pose_base_flange.rotation.to_rotation_matrix().matrix();
        let w = pose_base_flange.translation.vector - r06 * Vector3::new(0.0, 0.0, self.c4_m);
        let k = (self.a2_m * self.a2_m + self.c3_m * self.c3_m).sqrt();
        let psi = self.a2_m.atan2(self.c3_m);
        let rho = (w.x * w.x + w.y * w.y).sqrt();
        let mut out = Vec::with_capacity(8);
        for (q1, r) in [(w.y.atan2(w.x), rho), (w.y.atan2(w.x) + PI, -rho)] {
            let dx = r - self.a1_m;
            let dz = w.z - self.c1_m;
            let cos_b = (dx * dx + dz * dz - self.c2_m * self.c2_m - k * k) / (2.0 * self.c2_m * k);
            if !(-1.0 - 1e-12..=1.0 + 1e-12).contains(&cos_b) {
                continue;
            }
            let b0 = cos_b.clamp(-1.0, 1.0).acos();
            for beta in [b0, -b0] {
                let q3 = beta - psi;
                let q2 = dx.atan2(dz) - (k * beta.sin()).atan2(self.c2_m + k * beta.cos());
                let r03 = rz(q1) * ry(q2 + q3);
                let m = r03.matrix().transpose() * r06;
                let s5 = (m[(0, 2)].powi(2) + m[(1, 2)].powi(2)).sqrt();
                let wrists: Vec<[f64; 3]> = if s5 < 1e-9 {
                    // q5 = 0: only q4 + q6 is defined; take q4 = 0.
                    vec![[0.0, 0.0, m[(1, 0)].atan2(m[(0, 0)])]]
                } else {
                    let q5 = s5.atan2(m[(2, 2)]);
                    let q4 = m[(1, 2)].atan2(m[(0, 2)]);
                    let q6 = m[(2, 1)].atan2(-m[(2, 0)]);
                    vec![[q4, q5, q6], [q4 + PI, -q5, q6 + PI]]
                };
                for [q4, q5, q6] in wrists {
                    let q = [wrap(q1), wrap(q2), wrap(q3), wrap(q4), q5, wrap(q6)];
                    if self.within_limits(&q) {
                        out.push(q);
                    }
                }
            }
        }
        out
    }

    /// The IK solution nearest to `reference` (largest joint travel weighted by joint speed).
    pub fn ik_nearest(&self, pose_base_tcp: &Isometry3<f64>, reference: &Joints) -> Option<Joints> {
        self.ik_tcp(pose_base_tcp).into_iter().min_by(|a, b| {
            self.travel_s(reference, a)
                .total_cmp(&self.travel_s(reference, b))
        })
    }

    /// Slowest single-joint travel time at full speed, max_i |dq_i| / qd_max_i, s (a cheap distance).
    pub fn travel_s(&self, a: &Joints, b: &Joints) -> f64 {
        (0..6)
            .map(|i| (a[i] - b[i]).abs() / self.qd_max_rad_s[i])
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn zero_pose_is_straight_up() {
        let a = ArmParams::default();
        let f = a.fk_flange(&[0.0; 6]);
        assert_relative_eq!(
            f.translation.vector,
            Vector3::new(a.a1_m + a.a2_m, 0.0, a.c1_m + a.c2_m + a.c3_m + a.c4_m),
            epsilon = 1e-12
        );
    }

    proptest! {
        /// IK inverts FK: the configuration that produced a pose is among the solutions, and every
        /// solution reproduces the pose.
        #[test]
        fn ik_inverts_fk(q in prop::array::uniform6(-1.5f64..1.5)) {
            let a = ArmParams::default();
            let mut q = q;
            q[4] = if q[4].abs() < 0.05 { 0.3 } else { q[4] };
            let pose = a.fk_tcp(&q);
            let sols = a.ik_tcp(&pose);
            prop_assert!(!sols.is_empty());
            let mut found = false;
            for s in &sols {
                let p = a.fk_tcp(s);
                prop_assert!((p.translation.vector - pose.translation.vector).norm() < 1e-9);
                prop_assert!(p.rotation.angle_to(&pose.rotation) < 1e-9);
                if (0..6).all(|i| wrap(s[i] - q[i]).abs() < 1e-6) { found = true; }
            }
            prop_assert!(found, "{:?} not in {:?}", q, sols);
        }
    }

    #[test]
    fn unreachable_pose_has_no_solution() {
        let a = ArmParams::default();
        assert!(a.ik_tcp(&Isometry3::translation(2.0, 0.0, 0.3)).is_empty());
    }
}
