//! The SpiRob station's physics: two GM6020 motors with cable spools (left and right cable), the 2-cable
//! body built from a design, and the objects in its plane. One `step(dt_s, [drive_left, drive_right])`
//! advances everything in lockstep; the firmware reads the per-motor feedback.
//!
//! Coupling per sub-step (at most the body's `max_substep_s`, 1 ms by default): each motor steps
//! against the load torque T r of its cable's last tension, then the body steps with the cables' free
//! lengths moving as the spools turned. The rotor-cable mode (about 15 Hz: the rotor's inertia on the
//! cable's stiffness) is far slower than a sub-step, so this explicit coupling is stable; the stiff
//! body-cable interaction is implicit inside the body step.
//!
//! Frames: the base frame has its origin at the root unit's root-side joint point, x along the
//! straight body towards the tip, y to the body's left. Positive rotor angle winds the cable in.

use spirob_design::geometry::{self, Vec2};
use spirob_design::{DesignError, DesignParams, Side, SpiralDesign};

use crate::gm6020::{Drive, Gm6020, Gm6020Feedback, Gm6020Params, MotorError};
use crate::spirob_body::{
    contact, BodyError, BodyParams, CableInput, ObjectMount, ObjectSpec, ObjectState, SpirobBody,
};
use crate::spool::{CableDrive, CableDriveParams};

/// Everything that defines a station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationParams {
    /// The body's design (the paper's 15 deg, 25 cm, 5.5 mm robot by default).
    pub design: DesignParams,
    /// The body's physics.
    pub body: BodyParams,
    /// Both motors.
    pub motor: Gm6020Params,
    /// Both spools and cables.
    pub cable: CableDriveParams,
    /// Cable length outside the body, spool to the root unit's hole, m (straight, always taut when the
    /// cable is).
    pub routing_length_m: f64,
    /// Seed of the motors' current-sensing noise (left uses `seed`, right `seed + 1`).
    pub seed: u64,
}

impl Default for StationParams {
    fn default() -> Self {
        Self {
            design: DesignParams::default(),
            body: BodyParams::default(),
            motor: Gm6020Params::default(),
            cable: CableDriveParams::default(),
            routing_length_m: 0.15,
            seed: 1,
        }
    }
}

/// What can go wrong in the station.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StationError {
    /// Bad design parameters.
    #[error("design: {0}")]
    Design(#[from] DesignError),
    /// Bad body input or a diverged body step.
    #[error("body: {0}")]
    Body(#[from] BodyError),
    /// Bad motor input.
    #[error("motor: {0}")]
    Motor(#[from] MotorError),
    /// Bad station parameter.
    #[error("station parameter {name} = {value} is invalid")]
    BadParam {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

/// One cable's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableState {
    /// Free (unstretched) length from the spool to the tip knot, m.
    pub free_length_m: f64,
    /// Path length from the spool through the body to the tip knot, m.
    pub path_length_m: f64,
    /// Tension, N.
    pub tension_n: f64,
}

/// The station.
#[derive(Debug, Clone)]
pub struct SpirobStation {
    params: StationParams,
    body: SpirobBody,
    motors: [Gm6020; 2],
    drives: [CableDrive; 2],
    time_s: f64,
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

impl SpirobStation {
    /// A station with the body straight at rest and both cables just taut (zero tension).
    pub fn new(params: StationParams, objects: Vec<ObjectSpec>) -> Result<Self, StationError> {
        if !(params.routing_length_m.is_finite() && params.routing_length_m >= 0.0) {
            return Err(StationError::BadParam {
                name: "routing_length_m",
                value: params.routing_length_m,
            });
        }
        for (name, value) in [
            ("cable.spool_radius_m", params.cable.spool_radius_m),
            ("cable.axial_stiffness_n", params.cable.axial_stiffness_n),
            ("cable.min_free_length_m", params.cable.min_free_length_m),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(StationError::BadParam { name, value });
            }
        }
        let design = SpiralDesign::new(params.design)?;
        let body = SpirobBody::new(design, params.body, objects)?;
        let motor = |seed| {
            Gm6020::new(params.motor, seed).with_attached_inertia(params.cable.spool_inertia_kg_m2)
        };
        let path = |side| params.routing_length_m + body.cable_path_m(side);
        let drives = [
            CableDrive::new(params.cable, path(Side::Left)),
            CableDrive::new(params.cable, path(Side::Right)),
        ];
        Ok(Self {
            params,
            body,
            motors: [motor(params.seed), motor(params.seed.wrapping_add(1))],
            drives,
            time_s: 0.0,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &StationParams {
        &self.params
    }

    /// The body (unit poses, joint angles, tip, objects and their contacts).
    pub fn body(&self) -> &SpirobBody {
        &self.body
    }

    /// The body, mutable (to set a shape or an object's load).
    pub fn body_mut(&mut self) -> &mut SpirobBody {
        &mut self.body
    }

    /// The objects and their contact state.
    pub fn objects(&self) -> &[ObjectState] {
        self.body.objects()
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Tip of the body's axis in the base frame, m.
    pub fn tip_position_m(&self) -> Vec2 {
        self.body.tip_position_m()
    }

    /// A motor's feedback after the last step.
    pub fn motor(&self, side: Side) -> Gm6020Feedback {
        self.motors[side_index(side)].feedback()
    }

    /// A motor's model (parameters, inertia).
    pub fn motor_model(&self, side: Side) -> &Gm6020 {
        &self.motors[side_index(side)]
    }

    /// A cable's lengths and its tension in the current state.
    pub fn cable(&self, side: Side) -> CableState {
        let k = side_index(side);
        let rotor = self.motors[k].feedback();
        let free = self.drives[k].free_length_m(rotor.angle_rad);
        let path = self.params.routing_length_m + self.body.cable_path_m(side);
        let tension = self.drives[k].tension(
            path,
            self.body.cable_path_rate_m_s(side),
            free,
            self.drives[k].free_length_rate_m_s(rotor.angle_rad, rotor.speed_rad_s),
        );
        CableState {
            free_length_m: free,
            path_length_m: path,
            tension_n: tension.tension_n,
        }
    }

    /// Puts the body in the Packing state: all joints at their left limit, at rest, the left cable
    /// stretched to `left_tension_n` and the right cable to `right_tension_n` (0: just taut). The
    /// rotors are at angle 0; the cables' free lengths are set to give these tensions.
    pub fn set_packed_left(
        &mut self,
        left_tension_n: f64,
        right_tension_n: f64,
    ) -> Result<(), StationError> {
        for (name, value) in [
            ("left_tension_n", left_tension_n),
            ("right_tension_n", right_tension_n),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(StationError::BadParam { name, value });
            }
        }
        let design = self.body.design();
        let n = design.joint_count();
        let stiffness = self.body.joint_stiffness_nm_per_rad();
        // Static balance at the limit: faces compressed by the net cable moment minus the layer's.
        let q: Vec<f64> = design
            .joints
            .iter()
            .zip(&stiffness)
            .map(|(j, &k)| {
                let arm = j.cable_arm_m;
                let moment = (left_tension_n - right_tension_n) * arm - k * j.limit_rad;
                let k_lim = self.params.body.limit_reference_force_n * arm
                    / self.params.body.limit_penetration_rad;
                j.limit_rad + (moment / k_lim).max(0.0)
            })
            .collect();
        self.body.set_joint_state(&q, &vec![0.0; n])?;
        for (k, (side, tension)) in [(Side::Left, left_tension_n), (Side::Right, right_tension_n)]
            .into_iter()
            .enumerate()
        {
            let path = self.params.routing_length_m + self.body.cable_path_m(side);
            // T = EA / L (path - L)  =>  L = EA path / (EA + T).
            let ea = self.params.cable.axial_stiffness_n;
            self.drives[k].free_length_at_zero_m = ea * path / (ea + tension);
            self.motors[k].set_rotor(0.0, 0.0);
        }
        Ok(())
    }

    /// Advances the station by `dt_s` with the motors' drives `[left, right]`.
    pub fn step(&mut self, dt_s: f64, drives: [Drive; 2]) -> Result<(), StationError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(StationError::Body(BodyError::BadTimeStep { dt_s }));
        }
        let n = (dt_s / self.params.body.max_substep_s).ceil().max(1.0) as usize;
        let h = dt_s / n as f64;
        for _ in 0..n {
            let tensions = self.body.cable_tensions_n();
            let mut inputs = [CableInput {
                free_length_m: 1.0,
                free_rate_m_s: 0.0,
                routing_length_m: 0.0,
            }; 2];
            for k in 0..2 {
                let before = self.drives[k].free_length_m(self.motors[k].feedback().angle_rad);
                let load = self.drives[k].load_torque_nm(tensions[k]);
                let fb = self.motors[k].step(h, drives[k], load)?;
                let after = self.drives[k].free_length_m(fb.angle_rad);
                inputs[k] = CableInput {
                    free_length_m: before,
                    free_rate_m_s: (after - before) / h,
                    routing_length_m: self.params.routing_length_m,
                };
            }
            self.body.step(h, inputs, &self.drives)?;
            self.time_s += h;
        }
        Ok(())
    }
}

/// A free reach (no object) from the Packing state, recorded to calibrate against and to place objects
/// on: the right cable pulled at constant speed by a PI speed loop on the right motor's current, the
/// left motor holding a constant current. This is the paper's calibration run.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeReach {
    /// Holding tension the left motor's current is set for, N.
    pub holding_tension_n: f64,
    /// Right cable speed, m/s.
    pub cable_speed_m_s: f64,
    /// Tip positions every millisecond, base frame, m.
    pub tip_path_m: Vec<Vec2>,
    /// Unit outlines at the start (the packed body), base frame, m.
    pub start_outlines_m: Vec<[Vec2; 6]>,
    /// Right motor's measured current every millisecond, A.
    pub right_current_a: Vec<f64>,
}

/// A plain PI speed loop on a motor's current (0.5 A per rad/s, 10 A per rad, clamped to a current
/// limit with anti-windup): the scenario driver of [`record_free_reach`] and of open-loop tests. It
/// stands in for no firmware: the board's own loops live in the firmware crate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedPi {
    integral_a: f64,
    limit_a: f64,
}

impl SpeedPi {
    /// A loop at rest clamped to `limit_a`.
    pub fn new(limit_a: f64) -> Self {
        Self {
            integral_a: 0.0,
            limit_a,
        }
    }

    /// Current command, A, for a rotor speed target and measurement (rad/s) over `dt_s`.
    pub fn current_a(&mut self, target_rad_s: f64, speed_rad_s: f64, dt_s: f64) -> f64 {
        let (kp, ki) = (0.5, 10.0);
        let e = target_rad_s - speed_rad_s;
        if (kp * e + self.integral_a + ki * e * dt_s).abs() < self.limit_a {
            self.integral_a += ki * e * dt_s;
        }
        (kp * e + self.integral_a).clamp(-self.limit_a, self.limit_a)
    }
}

/// Runs a [`FreeReach`] for `duration_s` in 1 ms steps, the right motor on a [`SpeedPi`].
pub fn record_free_reach(
    params: StationParams,
    holding_tension_n: f64,
    cable_speed_m_s: f64,
    duration_s: f64,
) -> Result<FreeReach, StationError> {
    for (name, value) in [
        ("cable_speed_m_s", cable_speed_m_s),
        ("duration_s", duration_s),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(StationError::BadParam { name, value });
        }
    }
    let mut station = SpirobStation::new(params, Vec::new())?;
    station.set_packed_left(holding_tension_n, 0.5)?;
    let start_outlines_m = station.body().unit_outlines_m();
    let kt = params.motor.torque_constant_nm_per_a;
    let hold_a = holding_tension_n * params.cable.spool_radius_m / kt;
    let speed_ref = cable_speed_m_s / params.cable.spool_radius_m;
    let mut speed_loop = SpeedPi::new(params.motor.current_limit_a);
    let steps = (duration_s * 1e3).round() as usize;
    let (mut tip_path_m, mut right_current_a) =
        (Vec::with_capacity(steps), Vec::with_capacity(steps));
    for _ in 0..steps {
        let right = speed_loop.current_a(speed_ref, station.motor(Side::Right).speed_rad_s, 1e-3);
        station.step(1e-3, [Drive::Current(hold_a), Drive::Current(right)])?;
        tip_path_m.push(station.tip_position_m());
        right_current_a.push(station.motor(Side::Right).current_measured_a);
    }
    Ok(FreeReach {
        holding_tension_n,
        cable_speed_m_s,
        tip_path_m,
        start_outlines_m,
        right_current_a,
    })
}

/// Where to put an object of `diameter_m` so that the reach recorded in `reach` runs into it head-on
/// with the coil, as in the paper's Fig. 4C: the body unrolls from the root like a carpet and the
/// still-packed coil rolls forward with the tip at its centre. The object goes on the tip's path,
/// half-way (by path length) to where the tip came farthest from the base, then outwards along the
/// path until it clears the packed body by 5 mm. Base frame, m.
pub fn object_on_reach_m(reach: &FreeReach, diameter_m: f64) -> Vec2 {
    let r = 0.5 * diameter_m;
    let clearance = |c: Vec2| {
        reach
            .start_outlines_m
            .iter()
            .flat_map(|o| {
                (0..6).map(move |k| contact::closest_on_segment(o[k], o[(k + 1) % 6], c).1)
            })
            .fold(f64::INFINITY, f64::min)
    };
    let path = &reach.tip_path_m;
    if path.is_empty() {
        return [0.0, 0.0];
    }
    let far = (0..path.len()).fold(0, |best, k| {
        if geometry::norm(path[k]) > geometry::norm(path[best]) {
            k
        } else {
            best
        }
    });
    let along: Vec<f64> = std::iter::once(0.0)
        .chain(path.windows(2).scan(0.0, |acc, w| {
            *acc += geometry::norm(geometry::sub(w[1], w[0]));
            Some(*acc)
        }))
        .collect();
    let half = 0.5 * along[far];
    let mut k = along.iter().position(|&s| s >= half).unwrap_or(0);
    while k + 1 < path.len() && clearance(path[k]) <= r + 0.005 {
        k += 1;
    }
    let mut c = path[k];
    if clearance(c) <= r + 0.005 {
        let dir = geometry::scale(c, 1.0 / geometry::norm(c).max(1e-12));
        for _ in 0..10_000 {
            if clearance(c) > r + 0.005 {
                break;
            }
            c = geometry::add(c, geometry::scale(dir, 0.001));
        }
    }
    c
}

/// A fixed object at `centre_m` with friction 0.6 against the body.
pub fn fixed_object(diameter_m: f64, mass_kg: f64, centre_m: Vec2) -> ObjectSpec {
    ObjectSpec {
        diameter_m,
        mass_kg,
        centre_m,
        mount: ObjectMount::Fixed,
        friction: 0.6,
    }
}
