//! Synchronised joint-space point-to-point moves with trapezoidal velocity profiles.
//!
//! All joints follow one normalised profile s(t) in [0, 1], q(t) = q0 + s(t) (q1 - q0). Its peak
//! speed V and acceleration A are the largest every joint can follow: V = min_i v_i / |dq_i|,
//! A = min_i a_i / |dq_i| (v, a scaled by the speed override). The duration of the unit move is
//! T = 2 sqrt(1 / A) when 1 <= V^2 / A (triangle), else T = 1 / V + V / A (trapezoid).

use super::kinematics::{ArmParams, Joints};

/// A planned joint move.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMove {
    /// Start configuration, rad.
    pub q0: Joints,
    /// End configuration, rad.
    pub q1: Joints,
    /// Peak normalised speed, 1/s.
    pub v_norm: f64,
    /// Peak normalised acceleration, 1/s^2.
    pub a_norm: f64,
    /// Duration, s.
    pub duration_s: f64,
}

impl JointMove {
    /// Plans the move from `q0` to `q1` for `arm` at speed override `speed_scale` (0, 1].
    pub fn plan(arm: &ArmParams, q0: &Joints, q1: &Joints, speed_scale: f64) -> JointMove {
        let mut v = f64::INFINITY;
        let mut a = f64::INFINITY;
        for i in 0..6 {
            let d = (q1[i] - q0[i]).abs();
            if d > 1e-12 {
                v = v.min(arm.qd_max_rad_s[i] * speed_scale / d);
                a = a.min(arm.qdd_max_rad_s2[i] * speed_scale / d);
            }
        }
        let duration_s = if !v.is_finite() {
            0.0
        } else if v * v / a >= 1.0 {
            2.0 / a.sqrt()
        } else {
            1.0 / v + v / a
        };
        JointMove {
            q0: *q0,
            q1: *q1,
            v_norm: v,
            a_norm: a,
            duration_s,
        }
    }

    /// Normalised position s(t) and speed ds/dt at time t (clamped to the move).
    pub fn profile(&self, t_s: f64) -> (f64, f64) {
        if self.duration_s <= 0.0 {
            return (1.0, 0.0);
        }
        let t = t_s.clamp(0.0, self.duration_s);
        let tri = self.v_norm * self.v_norm / self.a_norm >= 1.0;
        let (ta, vp) = if tri {
            let ta = self.duration_s / 2.0;
            (ta, self.a_norm * ta)
        } else {
            (self.v_norm / self.a_norm, self.v_norm)
        };
        let a = self.a_norm;
        if t < ta {
            (0.5 * a * t * t, a * t)
        } else if t <= self.duration_s - ta {
            (0.5 * a * ta * ta + vp * (t - ta), vp)
        } else {
            let r = self.duration_s - t;
            (1.0 - 0.5 * a * r * r, a * r)
        }
    }

    /// Configuration at time t, rad.
    pub fn at(&self, t_s: f64) -> Joints {
        let (s, _) = self.profile(t_s);
        std::array::from_fn(|i| self.q0[i] + s * (self.q1[i] - self.q0[i]))
    }

    /// Joint speeds at time t, rad/s.
    pub fn velocity(&self, t_s: f64) -> Joints {
        let (_, ds) = self.profile(t_s);
        std::array::from_fn(|i| ds * (self.q1[i] - self.q0[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    proptest! {
        /// The move ends where planned, never exceeds a joint's speed limit, and its speeds
        /// integrate to the displacement.
        #[test]
        fn moves_respect_limits(q0 in prop::array::uniform6(-2.0f64..2.0),
                                q1 in prop::array::uniform6(-2.0f64..2.0),
                                scale in 0.1f64..1.0) {
            let arm = ArmParams::default();
            let m = JointMove::plan(&arm, &q0, &q1, scale);
            let end = m.at(m.duration_s);
            for i in 0..6 { prop_assert!((end[i] - q1[i]).abs() < 1e-9); }
            let n = 400;
            let dt = m.duration_s / n as f64;
            let mut integral = [0.0; 6];
            for k in 0..n {
                let t = (k as f64 + 0.5) * dt;
                let v = m.velocity(t);
                for i in 0..6 {
                    prop_assert!(v[i].abs() <= arm.qd_max_rad_s[i] * scale * (1.0 + 1e-9));
                    integral[i] += v[i] * dt;
                }
            }
            for i in 0..6 {
                prop_assert!((integral[i] - (q1[i] - q0[i])).abs() < 1e-3 * (1.0 + (q1[i] - q0[i]).abs()));
            }
        }
    }

    #[test]
    fn single_joint_trapezoid_duration() {
        let arm = ArmParams::default();
        let mut q1 = [0.0; 6];
        q1[0] = 3.0; // 3 rad at 3.4 rad/s, 10 rad/s^2: trapezoid, T = 3/3.4 + 3.4/10.
        let m = JointMove::plan(&arm, &[0.0; 6], &q1, 1.0);
        assert_relative_eq!(m.duration_s, 3.0 / 3.4 + 0.34, epsilon = 1e-12);
        q1[0] = 0.5; // 0.5 < v^2/a = 1.156: triangle, T = 2 sqrt(0.5 / 10).
        let m = JointMove::plan(&arm, &[0.0; 6], &q1, 1.0);
        assert_relative_eq!(m.duration_s, 2.0 * (0.05f64).sqrt(), epsilon = 1e-12);
    }
}
