//! Wrist force/torque board messages: the six-axis sensor and the admittance law (belt paper,
//! section IV, equations 2-5).
//!
//! High-rate fields are fixed-point [`Le16`] in the units their names give: forces in 0.01 N, torques in
//! 0.001 N m, translations in 0.1 mm, rotations in 0.1 mrad. `wrench()`, `translation_m()` and similar
//! accessors return SI values.

use super::fixed::Le16;
use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

/// Scale of force fields, N per count.
pub const FORCE_SCALE_N: f32 = 0.01;
/// Scale of torque fields, N m per count.
pub const TORQUE_SCALE_NM: f32 = 0.001;
/// Scale of translation fields, m per count.
pub const TRANSLATION_SCALE_M: f32 = 1e-4;
/// Scale of rotation fields, rad per count.
pub const ROTATION_SCALE_RAD: f32 = 1e-4;
/// Scale of quaternion components, per count.
pub const QUATERNION_SCALE: f32 = 1.0 / 32767.0;

/// Admittance gains for all six axes (x, y, z, rx, ry, rz in the sensor frame):
/// mass (kg, kg m^2), damping (N s/m, N m s/rad), stiffness (N/m, N m/rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct AdmittanceGains {
    /// M per axis.
    pub mass: [f32; 6],
    /// D per axis.
    pub damping: [f32; 6],
    /// K per axis.
    pub stiffness: [f32; 6],
}

impl AdmittanceGains {
    /// The belt paper's gains (section VI-B): M = 2000 kg, D = 1600 N s/m, K = 20 N/m on the normal
    /// axis (sensor z, the approach direction), every other axis stiff (M = 0: no displacement). In
    /// free space `omega_n = sqrt(K / M) = 0.1 rad/s` and
    /// `zeta = D / (2 sqrt(K M)) = 4`: the tool creeps towards the coil at about `F_d / D` (12.5 mm/s
    /// at 20 N). In contact the coil's stiffness `k_c` adds to K (eq. 2 with `F_e = -k_c x`): with
    /// the simulated sponge and layers (2000 N/m) `omega_n = 1.0 rad/s`, `zeta = 0.40`, the 5 % band
    /// is reached in about `3 / (zeta omega_n) = 7.5 s`, and the steady force is
    /// `F_d k_c / (K + k_c)`, 99 % of the target measured from where the contact began.
    pub const PAPER: AdmittanceGains = AdmittanceGains {
        mass: [0.0, 0.0, 2000.0, 0.0, 0.0, 0.0],
        damping: [0.0, 0.0, 1600.0, 0.0, 0.0, 0.0],
        stiffness: [0.0, 0.0, 20.0, 0.0, 0.0, 0.0],
    };
}

/// A command to the wrist board, answered by a `CommandAck`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[non_exhaustive]
pub enum WristCommand {
    /// Take the current reading as the bias (tool at rest, no contact).
    Tare,
    /// Set all admittance gains.
    SetAdmittanceGains(AdmittanceGains),
    /// Tool mass (kg) and centre of mass in the sensor frame (m), for gravity compensation.
    SetToolMass {
        /// Mass.
        mass_kg: f32,
        /// Centre of mass.
        com_sensor_m: [f32; 3],
    },
    /// Start the admittance law (displacement output starts from zero).
    EnableAdmittance,
    /// Stop it (displacement decays to zero).
    DisableAdmittance,
}

/// Setpoints the host streams to the wrist board (100 Hz): the desired wrench of the admittance law and
/// the sensor's orientation in the world (for gravity compensation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct WristSetpoint {
    /// Desired force in the sensor frame, 0.01 N.
    pub force_cn: [Le16; 3],
    /// Desired torque in the sensor frame, 0.001 N m.
    pub torque_mnm: [Le16; 3],
    /// Sensor orientation in the world, unit quaternion (w, x, y, z), 1/32767 per count.
    pub orientation_world_sensor: [Le16; 4],
}

/// The measured wrench (bias-removed, gravity-compensated, filtered), sensor frame, 100 Hz.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct WristWrench {
    /// Force, 0.01 N.
    pub force_cn: [Le16; 3],
    /// Torque, 0.001 N m.
    pub torque_mnm: [Le16; 3],
}

/// The admittance displacement (translation and rotation, sensor frame) at 500 Hz: what the host adds
/// to the end-effector target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct WristDisplacement {
    /// Translation, 0.1 mm.
    pub translation_100um: [Le16; 3],
    /// Rotation vector, 0.1 mrad.
    pub rotation_100urad: [Le16; 3],
}

impl WristWrench {
    /// From SI (N, N m), saturating.
    pub fn from_si(force_n: [f32; 3], torque_nm: [f32; 3]) -> Self {
        WristWrench {
            force_cn: Le16::vec3_from_scaled(force_n, FORCE_SCALE_N),
            torque_mnm: Le16::vec3_from_scaled(torque_nm, TORQUE_SCALE_NM),
        }
    }

    /// Force (N) and torque (N m).
    pub fn to_si(&self) -> ([f32; 3], [f32; 3]) {
        (
            Le16::vec3_scaled(self.force_cn, FORCE_SCALE_N),
            Le16::vec3_scaled(self.torque_mnm, TORQUE_SCALE_NM),
        )
    }
}

impl WristDisplacement {
    /// From SI (m, rad), saturating.
    pub fn from_si(translation_m: [f32; 3], rotation_rad: [f32; 3]) -> Self {
        WristDisplacement {
            translation_100um: Le16::vec3_from_scaled(translation_m, TRANSLATION_SCALE_M),
            rotation_100urad: Le16::vec3_from_scaled(rotation_rad, ROTATION_SCALE_RAD),
        }
    }

    /// Translation (m) and rotation vector (rad).
    pub fn to_si(&self) -> ([f32; 3], [f32; 3]) {
        (
            Le16::vec3_scaled(self.translation_100um, TRANSLATION_SCALE_M),
            Le16::vec3_scaled(self.rotation_100urad, ROTATION_SCALE_RAD),
        )
    }
}

impl WristSetpoint {
    /// From SI: desired force (N), torque (N m), orientation quaternion (w, x, y, z).
    pub fn from_si(force_n: [f32; 3], torque_nm: [f32; 3], q_world_sensor: [f32; 4]) -> Self {
        WristSetpoint {
            force_cn: Le16::vec3_from_scaled(force_n, FORCE_SCALE_N),
            torque_mnm: Le16::vec3_from_scaled(torque_nm, TORQUE_SCALE_NM),
            orientation_world_sensor: q_world_sensor
                .map(|c| Le16::from_scaled(c, QUATERNION_SCALE)),
        }
    }

    /// Desired force (N), torque (N m), and the orientation quaternion (w, x, y, z).
    pub fn to_si(&self) -> ([f32; 3], [f32; 3], [f32; 4]) {
        (
            Le16::vec3_scaled(self.force_cn, FORCE_SCALE_N),
            Le16::vec3_scaled(self.torque_mnm, TORQUE_SCALE_NM),
            self.orientation_world_sensor
                .map(|c| c.scaled(QUATERNION_SCALE)),
        )
    }
}
