//! One-motor parallel gripper: a GM6020 ([`crate::gm6020`]) turns a pinion between two racks, each
//! carrying a jaw, so the jaw width is `w = w0 - 2 r phi` (`r` the pinion radius, `phi` the rotor
//! angle; positive rotation closes). A part between the jaws is a spring-damper across its width,
//! `F = max(0, k (w_p - w) - c w')` once the jaws touch it; the jaws meet at `w = 0` and open up to a
//! mechanical stop at `w_max`, both stiff springs. The motor feels the load `2 r F` (both racks push
//! back on the pinion); the jaws' mass adds `2 m r^2` of inertia and the rails' friction `2 r F_rail`
//! of Coulomb friction on the shaft.
//!
//! Numbers (our own gripper): pinion 10 mm, jaws 80 g each, rail friction 1.5 N per jaw, open stop at
//! 80 mm, stops 2e5 N/m, a firm part 2e4 N/m with 40 N s/m. The squeeze is `K_t i / (2 r)`, 37 N/A.
//! The coupling is explicit per sub-step (0.1 ms: the stiffest mode, rotor on the stops, is at
//! 550 rad/s, 0.055 rad per sub-step).

use crate::gm6020::{Drive, Gm6020, Gm6020Feedback, Gm6020Params, MotorError};

/// The gripper's build.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperParams {
    /// The motor.
    pub motor: Gm6020Params,
    /// Pinion radius, m.
    pub pinion_radius_m: f64,
    /// Mass of each jaw, kg.
    pub jaw_mass_kg: f64,
    /// Rail friction per jaw, N.
    pub rail_friction_n: f64,
    /// Width at the open stop, m.
    pub max_width_m: f64,
    /// Stiffness of the stops (jaws meeting, open stop), N/m.
    pub stop_stiffness_n_m: f64,
    /// Damping of the stops, N s/m.
    pub stop_damping_n_s_m: f64,
    /// Jaw width at power-up, m (unknown to the board until it homes).
    pub initial_width_m: f64,
    /// Physics sub-steps per call of `step` of 1 ms.
    pub substep_s: f64,
    /// Seed of the motor's current noise.
    pub seed: u64,
}

impl Default for GripperParams {
    fn default() -> Self {
        Self {
            motor: Gm6020Params::default(),
            pinion_radius_m: 0.01,
            jaw_mass_kg: 0.08,
            rail_friction_n: 1.5,
            max_width_m: 0.08,
            stop_stiffness_n_m: 2e5,
            stop_damping_n_s_m: 200.0,
            initial_width_m: 0.05,
            substep_s: 1e-4,
            seed: 11,
        }
    }
}

/// A part between the jaws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Part {
    /// Its width across the jaws, m.
    pub width_m: f64,
    /// Its stiffness across that width, N/m.
    pub stiffness_n_m: f64,
    /// Its damping, N s/m.
    pub damping_n_s_m: f64,
}

impl Part {
    /// A firm part (2e4 N/m, 40 N s/m) of this width.
    pub fn firm(width_m: f64) -> Part {
        Part {
            width_m,
            stiffness_n_m: 2e4,
            damping_n_s_m: 40.0,
        }
    }
}

/// Why the model refused.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GripperError {
    /// A parameter is out of range.
    #[error("gripper parameter {name} = {value} is invalid: {why}")]
    BadParam {
        /// Which.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        why: &'static str,
    },
    /// The motor refused a step.
    #[error("gripper motor: {0}")]
    Motor(#[from] MotorError),
}

/// The ground truth after a step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GripperTruth {
    /// Jaw width, m.
    pub width_m: f64,
    /// Width rate, m/s (negative closing).
    pub width_rate_m_s: f64,
    /// Squeeze on the part, N.
    pub squeeze_n: f64,
    /// Force on a stop, N (positive: jaws meeting; negative: open stop).
    pub stop_n: f64,
}

/// The gripper.
#[derive(Debug, Clone)]
pub struct Gripper {
    params: GripperParams,
    motor: Gm6020,
    part: Option<Part>,
    truth: GripperTruth,
}

impl Gripper {
    /// A gripper at its power-up width, motor at rest.
    pub fn new(params: GripperParams) -> Result<Gripper, GripperError> {
        for (name, v) in [
            ("pinion_radius_m", params.pinion_radius_m),
            ("max_width_m", params.max_width_m),
            ("stop_stiffness_n_m", params.stop_stiffness_n_m),
            ("substep_s", params.substep_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(GripperError::BadParam {
                    name,
                    value: v,
                    why: "must be finite and positive",
                });
            }
        }
        for (name, v) in [
            ("jaw_mass_kg", params.jaw_mass_kg),
            ("rail_friction_n", params.rail_friction_n),
            ("stop_damping_n_s_m", params.stop_damping_n_s_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(GripperError::BadParam {
                    name,
                    value: v,
                    why: "must be finite and not negative",
                });
            }
        }
        if !(0.0..=params.max_width_m).contains(&params.initial_width_m) {
            return Err(GripperError::BadParam {
                name: "initial_width_m",
                value: params.initial_width_m,
                why: "must be between closed (0) and the open stop",
            });
        }
        let r = params.pinion_radius_m;
        let mut mp = params.motor;
        mp.coulomb_nm += 2.0 * r * params.rail_friction_n;
        let motor =
            Gm6020::new(mp, params.seed).with_attached_inertia(2.0 * params.jaw_mass_kg * r * r);
        Ok(Gripper {
            truth: GripperTruth {
                width_m: params.initial_width_m,
                ..GripperTruth::default()
            },
            params,
            motor,
            part: None,
        })
    }

    /// Puts a part between the jaws (None: takes it away).
    pub fn set_part(&mut self, part: Option<Part>) -> Result<(), GripperError> {
        if let Some(p) = part {
            let ok = p.width_m.is_finite()
                && p.width_m > 0.0
                && p.width_m <= self.params.max_width_m
                && p.stiffness_n_m.is_finite()
                && p.stiffness_n_m > 0.0
                && p.damping_n_s_m.is_finite()
                && p.damping_n_s_m >= 0.0;
            if !ok {
                return Err(GripperError::BadParam {
                    name: "part",
                    value: p.width_m,
                    why: "width within the jaws' opening, stiffness positive, damping not negative",
                });
            }
        }
        self.part = part;
        Ok(())
    }

    /// The part.
    pub fn part(&self) -> Option<Part> {
        self.part
    }

    /// Width at rotor angle `phi` and its rate at speed `w`.
    fn width(&self, phi: f64, w: f64) -> (f64, f64) {
        let r = self.params.pinion_radius_m;
        (self.params.initial_width_m - 2.0 * r * phi, -2.0 * r * w)
    }

    fn forces(&self, width: f64, rate: f64) -> (f64, f64) {
        let p = &self.params;
        let squeeze = self.part.map_or(0.0, |part| {
            let pen = part.width_m - width;
            if pen > 0.0 {
                (part.stiffness_n_m * pen - part.damping_n_s_m * rate).max(0.0)
            } else {
                0.0
            }
        });
        let stop = if width < 0.0 {
            (-p.stop_stiffness_n_m * width - p.stop_damping_n_s_m * rate).max(0.0)
        } else if width > p.max_width_m {
            (-p.stop_stiffness_n_m * (width - p.max_width_m) - p.stop_damping_n_s_m * rate).min(0.0)
        } else {
            0.0
        };
        (squeeze, stop)
    }

    /// Advances `dt_s` with the motor's drive.
    pub fn step(&mut self, dt_s: f64, drive: Drive) -> Result<GripperTruth, GripperError> {
        let n = (dt_s / self.params.substep_s).ceil().max(1.0) as usize;
        let h = dt_s / n as f64;
        let r = self.params.pinion_radius_m;
        for _ in 0..n {
            let fb = self.motor.feedback();
            let (width, rate) = self.width(fb.angle_rad, fb.speed_rad_s);
            let (squeeze, stop) = self.forces(width, rate);
            self.motor.step(h, drive, 2.0 * r * (squeeze + stop))?;
        }
        let fb = self.motor.feedback();
        let (width, rate) = self.width(fb.angle_rad, fb.speed_rad_s);
        let (squeeze, stop) = self.forces(width, rate);
        self.truth = GripperTruth {
            width_m: width,
            width_rate_m_s: rate,
            squeeze_n: squeeze,
            stop_n: stop,
        };
        Ok(self.truth)
    }

    /// The motor's feedback (what its 1 kHz frame carries, and the true state).
    pub fn motor_feedback(&self) -> Gm6020Feedback {
        self.motor.feedback()
    }

    /// The last step's truth.
    pub fn truth(&self) -> GripperTruth {
        self.truth
    }

    /// The parameters.
    pub fn params(&self) -> &GripperParams {
        &self.params
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_steady_current_squeezes_with_kt_i_over_2r_less_the_rail_friction() {
        let mut g = Gripper::new(GripperParams::default()).unwrap();
        g.set_part(Some(Part::firm(0.03))).unwrap();
        let mut t = GripperTruth::default();
        for _ in 0..2000 {
            t = g.step(1e-3, Drive::Current(0.5)).unwrap();
        }
        // 0.741 * 0.5 / 0.02 = 18.5 N; the jaws stopped, so static friction takes up to
        // 2 r (1.5 N) + 0.02 N m of it.
        let ideal = 0.741 * 0.5 / 0.02;
        assert!(
            t.squeeze_n <= ideal + 1e-6 && t.squeeze_n > ideal - 3.0,
            "{t:?}"
        );
        assert_relative_eq!(t.width_m, 0.03 - t.squeeze_n / 2e4, epsilon = 1e-4);
        // Open against the stop.
        for _ in 0..3000 {
            t = g.step(1e-3, Drive::Current(-0.5)).unwrap();
        }
        assert!(t.width_m > 0.08 && t.width_m < 0.08012, "{t:?}");
        assert!(t.stop_n < -10.0);
        assert!(g.set_part(Some(Part::firm(0.2))).is_err());
    }
}
