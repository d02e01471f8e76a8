//! The 2-cable SpiRob body as a planar chain of rigid units joined by elastic joints (the paper's own
//! simulation model, serial elastic joints, Fig. S4), built from a [`SpiralDesign`]: unit masses and
//! inertias from the geometry and the TPU density, joint stiffness from the elastic layer, joint limits
//! where adjacent faces touch (both sides), the two cables' moment arms at every joint, optional
//! in-plane gravity, friction with the table the robot lies on, self-contact between the turns, and
//! contact with circular objects (fixed or free) with Coulomb friction.
//!
//! # Model
//!
//! Generalised coordinates: the joint angles q (rad, tip first, q > 0 curls left) and, for each free
//! object, its position and angle. The root unit is clamped at the base frame's origin with its axis
//! along +x. Every force is written with its Jacobian and stepped with the linearly implicit Euler
//! method (Baraff and Witkin 1998): (M + h D + h^2 K) dv = h (f - h K v), q += h (v + dv), where
//! K = -df/dq and D = -df/dv of the stiff terms (elastic joints, limits, taut cables, contacts,
//! regularised friction). It is unconditionally stable for the linearised stiff terms; the step is split
//! into sub-steps of at most `max_substep_s` (1 ms: one per firmware tick), and a sub-step that
//! diverges or turns a joint by more than 0.05 rad is redone in halves (down to 1/256). The method is
//! first order: the reaching current's level is 14 mA (15 %) above its converged value at 1 ms and
//! 4 mA at 0.25 ms (`free_reach_current_converges_with_the_sub_step`).
//!
//! - Elastic joints: tau = -k q - c q'. k = E I / l_h, the layer of thickness t (5 % of the width)
//!   and the body's depth bending over a hinge of l_h = factor x t.
//! - Joint limits: where the faces touch (q = +-limit, 30 deg for full units), a one-sided penalty
//!   with damping.
//! - Cables: path length through the body l(q) = runs inside the units + sum_j 2 d_j sin((limit_j -+ q_j)/2)
//!   (the hole-to-hole chord across each gap); tension from [`CableDrive::tension`]; generalised force
//!   -T dl/dq (the cable's moment arm at every joint).
//! - Contacts: Hunt-Crossley normal force F = k d (1 + lambda min(d', v_max)), regularised Coulomb friction
//!   mu F tanh(v_t / v_s).
//! - Table: each unit's weight on the table gives friction mu_table m g tanh(|v| / v_s) at its centre of
//!   mass (and on free objects, with a turning friction of 2/3 mu m g r).

mod chain;
pub(crate) mod contact;

use nalgebra::{DMatrix, DVector};
use spirob_design::geometry::{self, Pose2, Vec2};
use spirob_design::{Side, SpiralDesign};

use crate::spool::{CableDrive, CableTension};
use chain::{JointModel, Kinematics, Link};

/// Physical parameters of the body (defaults: TPU 95A, the robot lying on a table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyParams {
    /// Density of the printed TPU, kg/m^3.
    pub density_kg_m3: f64,
    /// Young's modulus of the elastic layer, Pa (TPU 95A: 20-50 MPa; 26 MPa used).
    pub elastic_modulus_pa: f64,
    /// Bending length of each hinge as a multiple of the layer thickness.
    pub hinge_length_factor: f64,
    /// Damping ratio of the elastic joints (TPU is lossy).
    pub joint_damping_ratio: f64,
    /// Cable tension at which the touching faces give `limit_penetration_rad`, N.
    pub limit_reference_force_n: f64,
    /// Face compression at the reference tension, rad.
    pub limit_penetration_rad: f64,
    /// Damping ratio of the touching faces.
    pub limit_damping_ratio: f64,
    /// Normal contact stiffness (units with objects and with each other), N/m.
    pub contact_stiffness_n_per_m: f64,
    /// Hunt-Crossley damping lambda, s/m: F = k d (1 + lambda d').
    pub contact_damping_s_per_m: f64,
    /// Approach speed above which the Hunt-Crossley term stops growing, m/s: F = k d (1 + lambda
    /// min(d', this)). Hunt-Crossley models impacts at the body's speeds (its 1 + lambda d' is 1.05 at
    /// 0.1 m/s); the tip units, pinched between a 10 mm object and the body under a 100+ N cable
    /// tension, were driven into the object at 5-12 m/s within one step, and the unbounded term (up
    /// to 7x the elastic force) fed that runaway until the step diverged even at 1/256 ms (the 10 mm
    /// grasp, for all of six noise seeds; `the_10_mm_grasp_is_stable_for_every_noise_seed`).
    pub contact_damping_max_speed_m_s: f64,
    /// Normal stiffness between units (self-contact), N/m.
    pub self_contact_stiffness_n_per_m: f64,
    /// Friction coefficient between units (self-contact).
    pub self_friction: f64,
    /// Whether non-adjacent units collide with each other.
    pub self_contact: bool,
    /// Speed below which friction is regularised (viscous), m/s.
    pub stiction_speed_m_s: f64,
    /// Friction coefficient between the body and the table (0: no table).
    pub table_friction: f64,
    /// Gravity pressing the body onto the table, m/s^2.
    pub table_gravity_m_s2: f64,
    /// Gravity in the plane of the body, m/s^2 (zero when lying on a table).
    pub gravity_m_s2: Vec2,
    /// Longest internal time step, s.
    pub max_substep_s: f64,
}

impl Default for BodyParams {
    fn default() -> Self {
        Self {
            density_kg_m3: spirob_design::design::TPU_95A_DENSITY_KG_M3,
            elastic_modulus_pa: 26e6,
            hinge_length_factor: 2.0,
            joint_damping_ratio: 0.3,
            limit_reference_force_n: 100.0,
            limit_penetration_rad: 2f64.to_radians(),
            limit_damping_ratio: 1.0,
            contact_stiffness_n_per_m: 1e5,
            contact_damping_s_per_m: 0.5,
            contact_damping_max_speed_m_s: 1.0,
            self_contact_stiffness_n_per_m: 2e4,
            self_friction: 0.5,
            self_contact: true,
            stiction_speed_m_s: 2e-3,
            table_friction: 0.2,
            table_gravity_m_s2: 9.81,
            gravity_m_s2: [0.0, 0.0],
            max_substep_s: 1e-3,
        }
    }
}

/// How an object is held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectMount {
    /// Fixed in place (a post, or an object held by someone).
    Fixed,
    /// Free on the table, with this friction coefficient to the table.
    Free {
        /// Object-table friction coefficient.
        table_friction: f64,
    },
}

/// A circular object in the body's plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectSpec {
    /// Diameter, m.
    pub diameter_m: f64,
    /// Mass, kg (used when free).
    pub mass_kg: f64,
    /// Initial centre in the base frame, m.
    pub centre_m: Vec2,
    /// Fixed or free.
    pub mount: ObjectMount,
    /// Friction coefficient with the body.
    pub friction: f64,
}

/// An object's state and its contact with the body at the last sub-step.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectState {
    /// The object.
    pub spec: ObjectSpec,
    /// Centre, base frame, m.
    pub centre_m: Vec2,
    /// Rotation, rad.
    pub angle_rad: f64,
    /// Velocity of the centre, m/s.
    pub velocity_m_s: Vec2,
    /// Angular velocity, rad/s.
    pub angular_velocity_rad_s: f64,
    /// External force applied to the centre (a load), N.
    pub applied_force_n: Vec2,
    /// Total force of the body on the object, N (normal and friction).
    pub contact_force_n: Vec2,
    /// Sum of the normal contact forces' magnitudes, N.
    pub contact_normal_n: f64,
    /// Units touching the object, tip first.
    pub touching_units: Vec<usize>,
}

impl ObjectState {
    /// Whether any unit touches the object.
    pub fn in_contact(&self) -> bool {
        !self.touching_units.is_empty()
    }
}

/// One cable's spool side for a step: its free length and how fast it changes (from the spool).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableInput {
    /// Free (unstretched) length of the whole cable, spool to tip knot, m.
    pub free_length_m: f64,
    /// Rate of change of the free length, m/s.
    pub free_rate_m_s: f64,
    /// Length of the cable's path outside the body (spool to the root unit's hole), m.
    pub routing_length_m: f64,
}

/// What is wrong with the body's inputs or state.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BodyError {
    /// The design is not the 2-cable planar body.
    #[error("the body model is planar and needs a 2-cable design, got {cables} cables")]
    NotPlanar {
        /// Cables of the design.
        cables: u8,
    },
    /// Time step not positive or not finite.
    #[error("body time step {dt_s} s is invalid: it must be finite and positive")]
    BadTimeStep {
        /// The rejected step, s.
        dt_s: f64,
    },
    /// A cable input that is not finite or not positive.
    #[error(
        "{side:?} cable input is invalid (free length {free_length_m} m, rate {free_rate_m_s} m/s)"
    )]
    BadCable {
        /// Which cable.
        side: Side,
        /// Its free length, m.
        free_length_m: f64,
        /// Its rate, m/s.
        free_rate_m_s: f64,
    },
    /// An object with a bad diameter, mass, position or friction.
    #[error("object {index} is invalid: {what}")]
    BadObject {
        /// Index of the object.
        index: usize,
        /// What is wrong.
        what: String,
    },
    /// A joint-angle vector of the wrong length or with non-finite values.
    #[error("joint state is invalid: {what}")]
    BadJointState {
        /// What is wrong.
        what: String,
    },
    /// The solver produced a non-finite state (the step is rolled back).
    #[error("the body step diverged at t = {time_s} s (state rolled back)")]
    Diverged {
        /// Simulated time, s.
        time_s: f64,
    },
    /// A body parameter out of range.
    #[error("body parameter {name} = {value} is invalid")]
    BadParam {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

/// The cables' geometry: fixed runs through the units, per side.
#[derive(Debug, Clone, Copy)]
struct CableRuns {
    inside_units_m: f64,
}

/// The body, its objects and their state.
#[derive(Debug, Clone)]
pub struct SpirobBody {
    design: SpiralDesign,
    params: BodyParams,
    links: Vec<Link>,
    joints: Vec<JointModel>,
    runs: CableRuns,
    q: Vec<f64>,
    qd: Vec<f64>,
    objects: Vec<ObjectState>,
    /// Index of each free object's first coordinate.
    object_dof: Vec<Option<usize>>,
    kin: Kinematics,
    tensions: [f64; 2],
    /// Drag at the tip (a feather brushing it), N.
    tip_drag_n: f64,
    time_s: f64,
}

/// A contact between a "pusher" (pushed along -normal) and a "pushed" body (along +normal).
#[derive(Debug, Clone, Copy)]
enum Party {
    Unit(usize),
    Object(usize),
}

/// Sink of the implicit system: A = M + h D + h^2 K, f and K v.
struct System {
    h: f64,
    n: usize,
    /// Column-major N x N.
    a: DMatrix<f64>,
    f: DVector<f64>,
    kv: DVector<f64>,
    v: DVector<f64>,
    nonzero: Vec<usize>,
}

impl System {
    /// Adds a scalar spring-damper along the Jacobian row `row`: A += (h c + h^2 k) r r^T,
    /// K v += k r (r . v), and the generalised force `force` r.
    fn add_term(&mut self, row: &[f64], force: f64, k: f64, c: f64) {
        let w = self.h * c + self.h * self.h * k;
        self.nonzero.clear();
        self.nonzero.extend((0..self.n).filter(|&i| row[i] != 0.0));
        let v = self.v.as_slice();
        let rv: f64 = self.nonzero.iter().map(|&i| row[i] * v[i]).sum();
        let a = self.a.as_mut_slice();
        for &i in &self.nonzero {
            let ri = row[i];
            self.f[i] += force * ri;
            self.kv[i] += k * ri * rv;
            let col = i * self.n;
            for &j in &self.nonzero {
                a[col + j] += w * ri * row[j];
            }
        }
    }

    /// Adds a diagonal spring-damper on coordinate `i` with generalised force `force`.
    fn add_diagonal(&mut self, i: usize, force: f64, k: f64, c: f64) {
        self.f[i] += force;
        self.kv[i] += k * self.v[i];
        self.a[(i, i)] += self.h * c + self.h * self.h * k;
    }
}

impl SpirobBody {
    /// A straight body at rest with the given objects.
    pub fn new(
        design: SpiralDesign,
        params: BodyParams,
        objects: Vec<ObjectSpec>,
    ) -> Result<Self, BodyError> {
        if design.params.cables != 2 {
            return Err(BodyError::NotPlanar {
                cables: design.params.cables,
            });
        }
        for (name, value) in [
            ("density_kg_m3", params.density_kg_m3),
            ("elastic_modulus_pa", params.elastic_modulus_pa),
            ("hinge_length_factor", params.hinge_length_factor),
            ("limit_reference_force_n", params.limit_reference_force_n),
            ("limit_penetration_rad", params.limit_penetration_rad),
            (
                "contact_stiffness_n_per_m",
                params.contact_stiffness_n_per_m,
            ),
            (
                "self_contact_stiffness_n_per_m",
                params.self_contact_stiffness_n_per_m,
            ),
            ("stiction_speed_m_s", params.stiction_speed_m_s),
            ("max_substep_s", params.max_substep_s),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(BodyError::BadParam { name, value });
            }
        }
        for (name, value) in [
            ("joint_damping_ratio", params.joint_damping_ratio),
            ("limit_damping_ratio", params.limit_damping_ratio),
            ("contact_damping_s_per_m", params.contact_damping_s_per_m),
            (
                "contact_damping_max_speed_m_s",
                params.contact_damping_max_speed_m_s,
            ),
            ("self_friction", params.self_friction),
            ("table_friction", params.table_friction),
            ("table_gravity_m_s2", params.table_gravity_m_s2),
            ("gravity_m_s2[0]", params.gravity_m_s2[0].abs()),
            ("gravity_m_s2[1]", params.gravity_m_s2[1].abs()),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(BodyError::BadParam { name, value });
            }
        }
        let (links, joints) = chain::build(&design, &params);
        let runs = CableRuns {
            inside_units_m: design.units.iter().map(|u| u.cable_run_m()).sum(),
        };
        let n = joints.len();
        let mut body = Self {
            design,
            params,
            links,
            joints,
            runs,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            objects: Vec::new(),
            object_dof: Vec::new(),
            kin: Kinematics::default(),
            tensions: [0.0; 2],
            tip_drag_n: 0.0,
            time_s: 0.0,
        };
        for spec in objects {
            body.add_object(spec)?;
        }
        body.refresh_kinematics();
        Ok(body)
    }

    /// Adds an object; returns its index.
    pub fn add_object(&mut self, spec: ObjectSpec) -> Result<usize, BodyError> {
        let index = self.objects.len();
        let bad = |what: &str| BodyError::BadObject {
            index,
            what: what.to_string(),
        };
        if !(spec.diameter_m.is_finite() && spec.diameter_m > 0.0) {
            return Err(bad("diameter must be finite and positive"));
        }
        if !(spec.mass_kg.is_finite() && spec.mass_kg > 0.0) {
            return Err(bad("mass must be finite and positive"));
        }
        if !(spec.centre_m[0].is_finite() && spec.centre_m[1].is_finite()) {
            return Err(bad("centre must be finite"));
        }
        if !(spec.friction.is_finite() && spec.friction >= 0.0) {
            return Err(bad("friction must be finite and non-negative"));
        }
        if let ObjectMount::Free { table_friction } = spec.mount {
            if !(table_friction.is_finite() && table_friction >= 0.0) {
                return Err(bad("table friction must be finite and non-negative"));
            }
        }
        let dof = match spec.mount {
            ObjectMount::Fixed => None,
            ObjectMount::Free { .. } => {
                Some(self.joints.len() + 3 * self.object_dof.iter().flatten().count())
            }
        };
        self.object_dof.push(dof);
        self.objects.push(ObjectState {
            spec,
            centre_m: spec.centre_m,
            angle_rad: 0.0,
            velocity_m_s: [0.0; 2],
            angular_velocity_rad_s: 0.0,
            applied_force_n: [0.0; 2],
            contact_force_n: [0.0; 2],
            contact_normal_n: 0.0,
            touching_units: Vec::new(),
        });
        Ok(index)
    }

    /// The design the body is built from.
    pub fn design(&self) -> &SpiralDesign {
        &self.design
    }

    /// The parameters.
    pub fn params(&self) -> &BodyParams {
        &self.params
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Joint angles, rad, tip first (q > 0 curls left).
    pub fn joint_angles_rad(&self) -> &[f64] {
        &self.q
    }

    /// Joint speeds, rad/s, tip first.
    pub fn joint_speeds_rad_s(&self) -> &[f64] {
        &self.qd
    }

    /// Sets the joint angles and speeds (e.g. an initial shape).
    pub fn set_joint_state(&mut self, q: &[f64], qd: &[f64]) -> Result<(), BodyError> {
        let n = self.joints.len();
        if q.len() != n || qd.len() != n {
            return Err(BodyError::BadJointState {
                what: format!("expected {n} angles and speeds"),
            });
        }
        if q.iter().chain(qd).any(|v| !v.is_finite()) {
            return Err(BodyError::BadJointState {
                what: "values must be finite".into(),
            });
        }
        self.q.copy_from_slice(q);
        self.qd.copy_from_slice(qd);
        self.refresh_kinematics();
        Ok(())
    }

    /// Bending stiffness of every joint's elastic layer, N m/rad, tip first.
    pub fn joint_stiffness_nm_per_rad(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.stiffness_nm_per_rad).collect()
    }

    /// Mass of every unit, kg, tip first.
    pub fn unit_masses_kg(&self) -> Vec<f64> {
        self.links.iter().map(|l| l.mass_kg).collect()
    }

    /// Unit poses in the base frame, tip first (each at its root-side joint, x along its axis).
    pub fn unit_poses(&self) -> &[Pose2] {
        &self.kin.poses
    }

    /// Outline of every unit in the base frame, m, tip first.
    pub fn unit_outlines_m(&self) -> Vec<[Vec2; 6]> {
        self.world_shapes().0
    }

    /// Tip of the central axis in the base frame, m.
    pub fn tip_position_m(&self) -> Vec2 {
        self.kin.poses[0].apply(self.design.units[0].left_half_m[1])
    }

    /// Path length of a cable through the body (root unit's hole to the tip knot), m.
    pub fn cable_path_m(&self, side: Side) -> f64 {
        self.runs.inside_units_m
            + self
                .joints
                .iter()
                .zip(&self.q)
                .map(|(j, &q)| j.design.cable_gap_m(q, side))
                .sum::<f64>()
    }

    /// Rate of change of a cable's path length, m/s.
    pub fn cable_path_rate_m_s(&self, side: Side) -> f64 {
        self.joints
            .iter()
            .zip(self.q.iter().zip(&self.qd))
            .map(|(j, (&q, &qd))| j.design.cable_gap_rate_m_per_rad(q, side) * qd)
            .sum()
    }

    /// Cable tension at the last sub-step, N: [left, right].
    pub fn cable_tensions_n(&self) -> [f64; 2] {
        self.tensions
    }

    /// The objects with their contact state.
    pub fn objects(&self) -> &[ObjectState] {
        &self.objects
    }

    /// Sets a drag at the tip, N: a force of this size against the tip's velocity (regularised
    /// Coulomb, like the table friction), as a feather brushing the tip exerts. 0 removes it.
    pub fn set_tip_drag(&mut self, force_n: f64) -> Result<(), BodyError> {
        if !(force_n.is_finite() && force_n >= 0.0) {
            return Err(BodyError::BadParam {
                name: "tip_drag_n",
                value: force_n,
            });
        }
        self.tip_drag_n = force_n;
        Ok(())
    }

    /// The drag at the tip, N.
    pub fn tip_drag_n(&self) -> f64 {
        self.tip_drag_n
    }

    /// Lets go of a fixed object: from now on it is free on the table with `table_friction`, at rest
    /// where it was (someone who held it in place lets go, or lifts it so that it hangs in the wrap
    /// with `table_friction` 0). A free object keeps its motion and takes the new table friction.
    pub fn release_object(&mut self, index: usize, table_friction: f64) -> Result<(), BodyError> {
        let bad = |what: &str| BodyError::BadObject {
            index,
            what: what.to_string(),
        };
        if !(table_friction.is_finite() && table_friction >= 0.0) {
            return Err(bad("table friction must be finite and non-negative"));
        }
        let o = self
            .objects
            .get_mut(index)
            .ok_or_else(|| bad("no such object"))?;
        if let ObjectMount::Fixed = o.spec.mount {
            o.velocity_m_s = [0.0; 2];
            o.angular_velocity_rad_s = 0.0;
        }
        o.spec.mount = ObjectMount::Free { table_friction };
        // Free objects' coordinates follow the joints in object order.
        let mut next = self.joints.len();
        for (o, dof) in self.objects.iter().zip(self.object_dof.iter_mut()) {
            *dof = match o.spec.mount {
                ObjectMount::Fixed => None,
                ObjectMount::Free { .. } => {
                    next += 3;
                    Some(next - 3)
                }
            };
        }
        Ok(())
    }

    /// Sets the external force on an object's centre (a load to hold), N.
    pub fn set_object_force(&mut self, index: usize, force_n: Vec2) -> Result<(), BodyError> {
        if !(force_n[0].is_finite() && force_n[1].is_finite()) {
            return Err(BodyError::BadObject {
                index,
                what: "applied force must be finite".into(),
            });
        }
        let o = self.objects.get_mut(index).ok_or(BodyError::BadObject {
            index,
            what: "no such object".into(),
        })?;
        o.applied_force_n = force_n;
        Ok(())
    }

    fn refresh_kinematics(&mut self) {
        self.kin
            .update(&self.links, &self.joints, &self.q, &self.qd);
    }

    fn dof_count(&self) -> usize {
        self.joints.len() + 3 * self.object_dof.iter().flatten().count()
    }

    fn check_cables(cables: &[CableInput; 2]) -> Result<(), BodyError> {
        for (c, side) in cables.iter().zip([Side::Left, Side::Right]) {
            if !(c.free_length_m.is_finite()
                && c.free_length_m > 0.0
                && c.free_rate_m_s.is_finite()
                && c.routing_length_m.is_finite()
                && c.routing_length_m >= 0.0)
            {
                return Err(BodyError::BadCable {
                    side,
                    free_length_m: c.free_length_m,
                    free_rate_m_s: c.free_rate_m_s,
                });
            }
        }
        Ok(())
    }

    /// Advances the body by `dt_s` (split into sub-steps of at most `max_substep_s`), with the cables'
    /// free lengths moving linearly from their given values at the rates given. Returns the cable
    /// tensions at the end, N: [left, right].
    pub fn step(
        &mut self,
        dt_s: f64,
        cables: [CableInput; 2],
        drives: &[CableDrive; 2],
    ) -> Result<[f64; 2], BodyError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(BodyError::BadTimeStep { dt_s });
        }
        Self::check_cables(&cables)?;
        let n = (dt_s / self.params.max_substep_s).ceil().max(1.0) as usize;
        let h = dt_s / n as f64;
        let saved = self.snapshot();
        let start = self.time_s;
        for s in 0..n {
            if self
                .adaptive_substep(start + h * s as f64, h, start, &cables, drives, 0)
                .is_err()
            {
                self.restore(saved);
                return Err(BodyError::Diverged {
                    time_s: self.time_s,
                });
            }
        }
        Ok(self.tensions)
    }

    fn snapshot(&self) -> (Vec<f64>, Vec<f64>, Vec<ObjectState>, f64, [f64; 2]) {
        (
            self.q.clone(),
            self.qd.clone(),
            self.objects.clone(),
            self.time_s,
            self.tensions,
        )
    }

    fn restore(&mut self, s: (Vec<f64>, Vec<f64>, Vec<ObjectState>, f64, [f64; 2])) {
        (self.q, self.qd, self.objects, self.time_s, self.tensions) = s;
        self.refresh_kinematics();
    }

    /// One sub-step from time `t` of length `h`, halved (up to 8 times) where it diverges or turns a
    /// joint by more than 0.05 rad: deep, fast contacts are then resolved at finer steps.
    fn adaptive_substep(
        &mut self,
        t: f64,
        h: f64,
        start: f64,
        cables: &[CableInput; 2],
        drives: &[CableDrive; 2],
        depth: u32,
    ) -> Result<(), ()> {
        let input = cables.map(|c| CableInput {
            free_length_m: (c.free_length_m + c.free_rate_m_s * (t + h - start)).max(1e-3),
            ..c
        });
        let saved = self.snapshot();
        let ok = self.substep(h, &input, drives).is_ok()
            && self
                .q
                .iter()
                .zip(&saved.0)
                .all(|(a, b)| (a - b).abs() <= 0.05);
        if ok {
            return Ok(());
        }
        if depth >= 8 {
            return Err(());
        }
        self.restore(saved);
        self.adaptive_substep(t, 0.5 * h, start, cables, drives, depth + 1)?;
        self.adaptive_substep(t + 0.5 * h, 0.5 * h, start, cables, drives, depth + 1)
    }

    fn substep(
        &mut self,
        h: f64,
        cables: &[CableInput; 2],
        drives: &[CableDrive; 2],
    ) -> Result<(), ()> {
        let nj = self.joints.len();
        let ndof = self.dof_count();
        // The kinematics are current: every change of state refreshes them.
        let mut v = DVector::zeros(ndof);
        for j in 0..nj {
            v[j] = self.qd[j];
        }
        for (o, dof) in self.objects.iter().zip(&self.object_dof) {
            if let Some(d) = *dof {
                v[d] = o.velocity_m_s[0];
                v[d + 1] = o.velocity_m_s[1];
                v[d + 2] = o.angular_velocity_rad_s;
            }
        }
        let mut sys = System {
            h,
            n: ndof,
            a: DMatrix::zeros(ndof, ndof),
            f: DVector::zeros(ndof),
            kv: DVector::zeros(ndof),
            v,
            nonzero: Vec::with_capacity(ndof),
        };
        // Inertia and rigid-body forces.
        let m = self.mass_matrix();
        for i in 0..nj {
            for j in 0..nj {
                sys.a[(i, j)] = m[i * nj + j];
            }
        }
        let mut bias = vec![0.0; nj];
        chain::add_bias_forces(&self.links, &self.kin, self.params.gravity_m_s2, &mut bias);
        for (j, b) in bias.iter().enumerate() {
            sys.f[j] += b;
        }
        for (o, dof) in self.objects.iter().zip(&self.object_dof) {
            if let Some(d) = *dof {
                let mass = o.spec.mass_kg;
                let r = 0.5 * o.spec.diameter_m;
                sys.a[(d, d)] += mass;
                sys.a[(d + 1, d + 1)] += mass;
                sys.a[(d + 2, d + 2)] += 0.5 * mass * r * r;
                sys.f[d] += o.applied_force_n[0] + mass * self.params.gravity_m_s2[0];
                sys.f[d + 1] += o.applied_force_n[1] + mass * self.params.gravity_m_s2[1];
            }
        }
        let mut row = vec![0.0; ndof];
        // Elastic joints and their limits.
        for (j, jm) in self.joints.iter().enumerate() {
            let (q, qd) = (self.q[j], self.qd[j]);
            let (k, c) = (jm.stiffness_nm_per_rad, jm.damping_nm_s_per_rad);
            sys.add_diagonal(j, -k * q - c * qd, k, c);
            let excess = if q > jm.limit_rad {
                q - jm.limit_rad
            } else if q < -jm.limit_rad {
                q + jm.limit_rad
            } else {
                0.0
            };
            if excess != 0.0 {
                let (kl, cl) = (jm.limit_stiffness_nm_per_rad, jm.limit_damping_nm_s_per_rad);
                let push = kl * excess + cl * qd;
                // The faces push apart only.
                if push * excess > 0.0 {
                    sys.add_diagonal(j, -push, kl, cl);
                }
            }
        }
        // Cables.
        for (k, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            row.iter_mut().for_each(|r| *r = 0.0);
            for (j, jm) in self.joints.iter().enumerate() {
                row[j] = jm.design.cable_gap_rate_m_per_rad(self.q[j], side);
            }
            let path = cables[k].routing_length_m + self.cable_path_m(side);
            let rate = self.cable_path_rate_m_s(side);
            let CableTension {
                tension_n,
                stiffness_n_per_m,
                damping_n_s_per_m,
            } = drives[k].tension(path, rate, cables[k].free_length_m, cables[k].free_rate_m_s);
            self.tensions[k] = tension_n;
            if tension_n > 0.0 {
                sys.add_term(&row, -tension_n, stiffness_n_per_m, damping_n_s_per_m);
            }
        }
        self.add_contacts(&mut sys, &mut row);
        self.add_table_friction(&mut sys, &mut row);
        self.add_tip_drag(&mut sys, &mut row);
        // Solve (M + h D + h^2 K) dv = h (f - h K v).
        let rhs = (&sys.f - &sys.kv * h) * h;
        let dv = sys
            .a
            .clone()
            .cholesky()
            .map(|c| c.solve(&rhs))
            .or_else(|| sys.a.clone().lu().solve(&rhs))
            .ok_or(())?;
        let v_new = &sys.v + dv;
        if v_new.iter().any(|x| !x.is_finite()) {
            return Err(());
        }
        for j in 0..nj {
            self.qd[j] = v_new[j];
            self.q[j] += h * v_new[j];
        }
        for (o, dof) in self.objects.iter_mut().zip(&self.object_dof) {
            if let Some(d) = *dof {
                o.velocity_m_s = [v_new[d], v_new[d + 1]];
                o.angular_velocity_rad_s = v_new[d + 2];
                o.centre_m = geometry::add(o.centre_m, geometry::scale(o.velocity_m_s, h));
                o.angle_rad += h * o.angular_velocity_rad_s;
            }
        }
        self.time_s += h;
        self.refresh_kinematics();
        Ok(())
    }

    /// Velocity of a party's material point at `p`, m/s.
    fn party_velocity(&self, party: Party, p: Vec2) -> Vec2 {
        match party {
            Party::Unit(i) => self.kin.point_velocity(i, p),
            Party::Object(k) => {
                let o = &self.objects[k];
                geometry::add(
                    o.velocity_m_s,
                    chain::perp(geometry::sub(p, o.centre_m), o.angular_velocity_rad_s),
                )
            }
        }
    }

    /// Adds `sign x` the Jacobian row of a party's point `p` along `dir` into `row`.
    fn add_party_row(&self, party: Party, p: Vec2, dir: Vec2, sign: f64, row: &mut [f64]) {
        match party {
            Party::Unit(i) => {
                for (j, r) in row.iter_mut().enumerate().take(self.joints.len()).skip(i) {
                    *r += sign * geometry::cross(geometry::sub(p, self.kin.hinge(j)), dir);
                }
            }
            Party::Object(k) => {
                if let Some(d) = self.object_dof[k] {
                    let o = &self.objects[k];
                    row[d] += sign * dir[0];
                    row[d + 1] += sign * dir[1];
                    row[d + 2] += sign * geometry::cross(geometry::sub(p, o.centre_m), dir);
                }
            }
        }
    }

    /// World outlines and halves of every unit (one rotation per unit).
    fn world_shapes(&self) -> (Vec<[Vec2; 6]>, Vec<[[Vec2; 4]; 2]>) {
        let mut outlines = Vec::with_capacity(self.links.len());
        let mut halves = Vec::with_capacity(self.links.len());
        for (pose, link) in self.kin.poses.iter().zip(&self.links) {
            let (sin, cos) = pose.angle_rad.sin_cos();
            let map = |v: Vec2| {
                [
                    pose.origin_m[0] + cos * v[0] - sin * v[1],
                    pose.origin_m[1] + sin * v[0] + cos * v[1],
                ]
            };
            outlines.push(link.outline_m.map(map));
            halves.push(link.halves_m.map(|h| h.map(map)));
        }
        (outlines, halves)
    }

    /// All current penetrations: (pusher, pushed, penetration). The pusher is pushed along -normal.
    fn penetrations(&self) -> Vec<(Party, Party, contact::Penetration)> {
        let (outlines, halves) = self.world_shapes();
        let mut out = Vec::new();
        let within = |a: Vec2, b: Vec2, r: f64| {
            let d = geometry::sub(a, b);
            geometry::dot(d, d) <= r * r
        };
        for (k, o) in self.objects.iter().enumerate() {
            let r = 0.5 * o.spec.diameter_m;
            for i in 0..self.links.len() {
                if !within(
                    o.centre_m,
                    self.kin.com_m[i],
                    self.links[i].bound_radius_m + r,
                ) {
                    continue;
                }
                if let Some(pen) = contact::circle_vs_unit(&outlines[i], &halves[i], o.centre_m, r)
                {
                    out.push((Party::Unit(i), Party::Object(k), pen));
                }
            }
        }
        if self.params.self_contact {
            let n = self.links.len();
            for a in 0..n {
                for b in a + 2..n {
                    let reach = self.links[a].bound_radius_m + self.links[b].bound_radius_m;
                    if !within(self.kin.com_m[a], self.kin.com_m[b], reach) {
                        continue;
                    }
                    for (owner, visitor) in [(a, b), (b, a)] {
                        let (centre, radius) =
                            (self.kin.com_m[owner], self.links[owner].bound_radius_m);
                        for &v in &outlines[visitor] {
                            if !within(v, centre, radius) {
                                continue;
                            }
                            if let Some(pen) =
                                contact::vertex_in_unit(&outlines[owner], &halves[owner], v)
                            {
                                out.push((Party::Unit(owner), Party::Unit(visitor), pen));
                            }
                        }
                    }
                }
            }
        }
        out
    }

    fn add_contacts(&mut self, sys: &mut System, row: &mut [f64]) {
        for o in &mut self.objects {
            o.contact_force_n = [0.0; 2];
            o.contact_normal_n = 0.0;
            o.touching_units.clear();
        }
        let p = self.params;
        for (pusher, pushed, pen) in self.penetrations() {
            let n = pen.normal;
            let t = [-n[1], n[0]];
            let rel = geometry::sub(
                self.party_velocity(pusher, pen.point_m),
                self.party_velocity(pushed, pen.point_m),
            );
            let depth_rate = geometry::dot(n, rel);
            let k = match pushed {
                Party::Object(_) => p.contact_stiffness_n_per_m,
                Party::Unit(_) => p.self_contact_stiffness_n_per_m,
            };
            // Hunt-Crossley's damping grows with the approach speed only up to
            // `contact_damping_max_speed_m_s` (beyond it dF/dd' = 0).
            let damped = depth_rate < p.contact_damping_max_speed_m_s;
            let lambda = p.contact_damping_s_per_m;
            let normal = (k
                * pen.depth_m
                * (1.0 + lambda * depth_rate.min(p.contact_damping_max_speed_m_s)))
            .max(0.0);
            if normal <= 0.0 {
                continue;
            }
            let mu = match pushed {
                Party::Object(k) => self.objects[k].spec.friction,
                Party::Unit(_) => p.self_friction,
            };
            // Normal: d(depth)/dx = n . (J_pusher - J_pushed).
            row.iter_mut().for_each(|r| *r = 0.0);
            self.add_party_row(pusher, pen.point_m, n, 1.0, row);
            self.add_party_row(pushed, pen.point_m, n, -1.0, row);
            let damping = if damped {
                k * lambda * pen.depth_m
            } else {
                0.0
            };
            sys.add_term(row, -normal, k, damping);
            // Friction against the slip of the pusher relative to the pushed body.
            let slip = geometry::dot(t, rel);
            let x = slip / p.stiction_speed_m_s;
            let friction = mu * normal * x.tanh();
            let slope = mu * normal / p.stiction_speed_m_s / x.cosh().powi(2);
            row.iter_mut().for_each(|r| *r = 0.0);
            self.add_party_row(pusher, pen.point_m, t, 1.0, row);
            self.add_party_row(pushed, pen.point_m, t, -1.0, row);
            sys.add_term(row, -friction, 0.0, slope);
            if let (Party::Unit(i), Party::Object(k)) = (pusher, pushed) {
                let o = &mut self.objects[k];
                let force = geometry::add(geometry::scale(n, normal), geometry::scale(t, friction));
                o.contact_force_n = geometry::add(o.contact_force_n, force);
                o.contact_normal_n += normal;
                if !o.touching_units.contains(&i) {
                    o.touching_units.push(i);
                }
            }
        }
        for o in &mut self.objects {
            o.touching_units.sort_unstable();
        }
    }

    /// The tip drag, regularised Coulomb: F = -F_d tanh(|v| / v_s) v / |v| at the tip point, written
    /// as a secant damping along x and y (as the table friction).
    fn add_tip_drag(&self, sys: &mut System, row: &mut [f64]) {
        if self.tip_drag_n <= 0.0 {
            return;
        }
        let tip = self.tip_position_m();
        let v = self.kin.point_velocity(0, tip);
        let speed = geometry::norm(v);
        let vs = self.params.stiction_speed_m_s;
        let c = if speed > 1e-9 {
            self.tip_drag_n * (speed / vs).tanh() / speed
        } else {
            self.tip_drag_n / vs
        };
        for (axis, vel) in [([1.0, 0.0], v[0]), ([0.0, 1.0], v[1])] {
            row.iter_mut().for_each(|r| *r = 0.0);
            self.add_party_row(Party::Unit(0), tip, axis, 1.0, row);
            sys.add_term(row, -c * vel, 0.0, c);
        }
    }

    fn add_table_friction(&self, sys: &mut System, row: &mut [f64]) {
        let p = self.params;
        // Isotropic regularised Coulomb friction, F = -mu N tanh(|v| / v_s) v / |v|, written as a secant
        // damping c = mu N tanh(|v| / v_s) / |v| along x and y.
        let secant = |normal: f64, speed: f64| {
            if speed > 1e-9 {
                normal * (speed / p.stiction_speed_m_s).tanh() / speed
            } else {
                normal / p.stiction_speed_m_s
            }
        };
        if p.table_friction > 0.0 {
            // sum_i c_i J_i^T J_i over the units' centres of mass: the composite form of the mass
            // matrix with the dampings as weights; its force is -D v.
            let nj = self.joints.len();
            let weights: Vec<(f64, f64)> = (0..self.links.len())
                .map(|i| {
                    let speed = geometry::norm(self.kin.point_velocity(i, self.kin.com_m[i]));
                    (
                        secant(
                            p.table_friction * self.links[i].mass_kg * p.table_gravity_m_s2,
                            speed,
                        ),
                        0.0,
                    )
                })
                .collect();
            let mut d = vec![0.0; nj * nj];
            chain::weighted_composite(&weights, &self.kin, &mut d);
            for i in 0..nj {
                let force: f64 = (0..nj).map(|j| d[i * nj + j] * sys.v[j]).sum();
                sys.f[i] -= force;
                for j in 0..nj {
                    sys.a[(i, j)] += sys.h * d[i * nj + j];
                }
            }
        }
        for (o, dof) in self.objects.iter().zip(&self.object_dof) {
            if let (Some(d), ObjectMount::Free { table_friction }) = (*dof, o.spec.mount) {
                let weight = table_friction * o.spec.mass_kg * p.table_gravity_m_s2;
                let damping = secant(weight, geometry::norm(o.velocity_m_s));
                let r = 0.5 * o.spec.diameter_m;
                let spin = secant(weight * 2.0 / 3.0 * r, (o.angular_velocity_rad_s * r).abs()) * r;
                let terms = [
                    (d, damping, o.velocity_m_s[0]),
                    (d + 1, damping, o.velocity_m_s[1]),
                    (d + 2, spin, o.angular_velocity_rad_s),
                ];
                for (dof, c, vel) in terms {
                    row.iter_mut().for_each(|r| *r = 0.0);
                    row[dof] = 1.0;
                    sys.add_term(row, -c * vel, 0.0, c);
                }
            }
        }
    }

    /// Joint-space mass matrix in the current state (row-major, joints x joints), kg m^2.
    fn mass_matrix(&self) -> Vec<f64> {
        let nj = self.joints.len();
        let mut m = vec![0.0; nj * nj];
        let masses: Vec<(f64, f64)> = self
            .links
            .iter()
            .map(|l| (l.mass_kg, l.inertia_kg_m2))
            .collect();
        chain::weighted_composite(&masses, &self.kin, &mut m);
        m
    }

    /// Mechanical energy of the body and objects, J: kinetic, elastic joints, joint-limit and contact
    /// penalties, in-plane gravity, and the cables' strain for the given free lengths.
    pub fn energy_j(&self, cables: &[CableInput; 2], drives: &[CableDrive; 2]) -> f64 {
        let nj = self.joints.len();
        let m = self.mass_matrix();
        let mut e = 0.0;
        for i in 0..nj {
            for j in 0..nj {
                e += 0.5 * self.qd[i] * m[i * nj + j] * self.qd[j];
            }
        }
        for (jm, &q) in self.joints.iter().zip(&self.q) {
            e += 0.5 * jm.stiffness_nm_per_rad * q * q;
            let excess = (q.abs() - jm.limit_rad).max(0.0);
            e += 0.5 * jm.limit_stiffness_nm_per_rad * excess * excess;
        }
        for (i, l) in self.links.iter().enumerate() {
            e -= l.mass_kg * geometry::dot(self.params.gravity_m_s2, self.kin.com_m[i]);
        }
        for o in &self.objects {
            if let ObjectMount::Free { .. } = o.spec.mount {
                let r = 0.5 * o.spec.diameter_m;
                e += 0.5 * o.spec.mass_kg * geometry::dot(o.velocity_m_s, o.velocity_m_s);
                e += 0.25 * o.spec.mass_kg * r * r * o.angular_velocity_rad_s.powi(2);
                e -= o.spec.mass_kg * geometry::dot(self.params.gravity_m_s2, o.centre_m);
            }
        }
        for (_, pushed, pen) in self.penetrations() {
            let k = match pushed {
                Party::Object(_) => self.params.contact_stiffness_n_per_m,
                Party::Unit(_) => self.params.self_contact_stiffness_n_per_m,
            };
            e += 0.5 * k * pen.depth_m * pen.depth_m;
        }
        for (k, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            e += drives[k].energy_j(
                cables[k].routing_length_m + self.cable_path_m(side),
                cables[k].free_length_m,
            );
        }
        e
    }
}
