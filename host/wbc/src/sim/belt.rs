//! Contact model of the belt stack on the bobbin (our model, not the paper's; the paper gives only
//! the bobbin's size): the coil surface is a cylinder of radius `belt_radius_m` about the bobbin
//! axis, between the two sides. The tool pressing into it by a depth d (sponge on the fingers plus
//! the compliance of the belt layers) feels a normal force `k d - c d-dot` outwards (unilateral),
//! and the top layer dragged along the coil resists with inter-layer Coulomb friction `mu_2 F_N`
//! opposite the tangential tool velocity (smoothed by tanh(v / 5 mm/s)).

use nalgebra::Vector3;

/// The bobbin and its belt coil (paper section VI-B: inner / outer radius 36.5 / 66.5 cm, width
/// 38 cm, robot 95 cm from its centre).
#[derive(Debug, Clone, PartialEq)]
pub struct Bobbin {
    /// A point on the axis, the centre between the sides (world, m).
    pub centre_world_m: Vector3<f64>,
    /// Axis direction (world, unit).
    pub axis_world: Vector3<f64>,
    /// Hub radius (m).
    pub inner_radius_m: f64,
    /// Side radius (m).
    pub outer_radius_m: f64,
    /// Width between the sides (m).
    pub width_m: f64,
    /// Radius of the belt coil's surface (m): our choice, a nearly full bobbin.
    pub belt_radius_m: f64,
    /// Normal contact stiffness (N/m): sponge on the fingers plus the belt layers.
    pub stiffness_n_m: f64,
    /// Normal contact damping (N s/m).
    pub damping_n_s_m: f64,
    /// Friction coefficient between belt layers, mu_2 of section IV-A.
    pub interlayer_friction: f64,
}

impl Bobbin {
    /// The paper's bobbin standing on its sides, axis along world y, 95 cm in front of the robot, with
    /// our coil and contact numbers (60 cm coil radius, 2000 N/m, 30 N s/m, mu_2 = 0.3).
    pub fn paper() -> Self {
        Self {
            centre_world_m: Vector3::new(0.95, 0.0, 0.665),
            axis_world: Vector3::y(),
            inner_radius_m: 0.365,
            outer_radius_m: 0.665,
            width_m: 0.38,
            belt_radius_m: 0.60,
            stiffness_n_m: 2000.0,
            damping_n_s_m: 30.0,
            interlayer_friction: 0.3,
        }
    }

    /// Point on the coil surface at elevation `theta_rad` above the horizontal, on the robot's side
    /// (towards world -x), at lateral offset `y_m` along the axis.
    pub fn surface_point(&self, theta_rad: f64, y_m: f64) -> Vector3<f64> {
        self.centre_world_m
            + Vector3::new(-theta_rad.cos(), 0.0, theta_rad.sin()) * self.belt_radius_m
            + self.axis_world * y_m
    }

    /// Unit vector from a surface point towards the axis at elevation `theta_rad`.
    pub fn inward_normal(&self, theta_rad: f64) -> Vector3<f64> {
        Vector3::new(theta_rad.cos(), 0.0, -theta_rad.sin())
    }

    /// Force of the belt on the tool at `tool_world_m` moving at `tool_vel_m_s` (world, N), zero
    /// when not touching.
    pub fn force_on_tool(
        &self,
        tool_world_m: &Vector3<f64>,
        tool_vel_m_s: &Vector3<f64>,
    ) -> Vector3<f64> {
        let d = tool_world_m - self.centre_world_m;
        let along = d.dot(&self.axis_world);
        let radial = d - self.axis_world * along;
        let r = radial.norm();
        let depth = self.belt_radius_m - r;
        if depth <= 0.0 || along.abs() > self.width_m / 2.0 || r < 1e-9 {
            return Vector3::zeros();
        }
        let out = radial / r;
        let depth_rate = -tool_vel_m_s.dot(&out);
        let fn_n = (self.stiffness_n_m * depth + self.damping_n_s_m * depth_rate).max(0.0);
        let vt = tool_vel_m_s
            - out * tool_vel_m_s.dot(&out)
            - self.axis_world * tool_vel_m_s.dot(&self.axis_world);
        let speed = vt.norm();
        let friction = if speed > 1e-9 {
            -vt / speed * (self.interlayer_friction * fn_n * (speed / 0.005).tanh())
        } else {
            Vector3::zeros()
        };
        out * fn_n + friction
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn normal_force_is_stiffness_times_depth_and_friction_opposes_sliding() {
        let b = Bobbin::paper();
        let p = b.surface_point(0.5, 0.0) + b.inward_normal(0.5) * 0.01;
        let f = b.force_on_tool(&p, &Vector3::zeros());
        assert_relative_eq!(f.norm(), 20.0, epsilon = 1e-9);
        assert_relative_eq!(f.dot(&b.inward_normal(0.5)), -20.0, epsilon = 1e-9);
        // Sliding down the coil (decreasing theta): friction points back up.
        let tangent_down = Vector3::new(-(0.5f64).sin(), 0.0, -(0.5f64).cos());
        let f = b.force_on_tool(&p, &(tangent_down * 0.1));
        assert!(f.dot(&tangent_down) < -0.29 * 20.0);
        // Outside the coil, or beyond the sides: nothing.
        assert_eq!(
            b.force_on_tool(&b.surface_point(0.5, 0.0), &Vector3::zeros()),
            Vector3::zeros()
        );
        assert_eq!(
            b.force_on_tool(&(p + Vector3::y() * 0.3), &Vector3::zeros()),
            Vector3::zeros()
        );
    }
}
