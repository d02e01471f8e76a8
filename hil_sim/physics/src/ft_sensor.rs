//! Six-axis force/torque sensor: a hexapod (Stewart-platform) strain structure whose six legs carry
//! strain gauges, read by a 24-bit converter.
//!
//! The tool plate (the sensor frame's origin, z along the tool's approach axis) is held by six legs
//! from the wrist plate. A wrench `w = (f, tau)` on the tool plate (what the tool side exerts on the
//! sensor, torque about the origin) is carried by the legs' axial forces `l`, `w = A l`, where leg
//! `i`'s column of `A` is `(u_i, p_i x u_i)` (`u_i` its unit direction, `p_i` its attachment on the tool
//! plate). Each gauge reads `n_i = g l_i + b_i + noise`, so `n = S w + b + noise` with the sensitivity
//! `S = g A^-1`; the factory calibration is `C = S^-1 = A / g` (wrench per count), the matrix the board
//! uses. The bias `b` drifts as a random walk; counts saturate at the converter's full scale;
//! a channel can be made stuck for fault tests.
//!
//! Numbers (our own design, of the size of a commercial mini sensor): tool-plate radius 25 mm, wrist
//! plate 30 mm, 20 mm high, leg pairs 20 deg apart; gain 16 000 counts per newton of leg force, so
//! the converter's 2^23 counts are 524 N of leg force; gauge noise 160 counts (0.01 N of leg force)
//! rms, which makes about 0.02 N and 4e-4 N m of wrench noise; drift 80 counts/sqrt(s).

use nalgebra::{Matrix6, Vector3, Vector6};
use rand::{RngExt as _, SeedableRng as _};
use rand_distr::StandardNormal;
use rand_xorshift::XorShiftRng;

/// Largest count of a 24-bit converter.
pub const FULL_SCALE_24_BIT: i32 = (1 << 23) - 1;

/// The sensor's build and electronics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FtSensorParams {
    /// Radius of the legs' attachments on the tool plate, m.
    pub tool_radius_m: f64,
    /// Radius of their attachments on the wrist plate, m.
    pub wrist_radius_m: f64,
    /// Height between the plates, m.
    pub height_m: f64,
    /// Half the angle between the two legs of a pair on the tool plate, rad.
    pub pair_half_angle_rad: f64,
    /// Gauge gain, counts per newton of leg force.
    pub counts_per_n: f64,
    /// Gauge noise, counts rms per sample.
    pub noise_counts: f64,
    /// Bias drift, counts per sqrt(s) (random walk).
    pub drift_counts_per_sqrt_s: f64,
    /// Initial bias per channel, counts.
    pub bias_counts: [f64; 6],
    /// Converter full scale, counts.
    pub full_scale_counts: i32,
    /// Seed of the noise and drift.
    pub seed: u64,
}

impl Default for FtSensorParams {
    fn default() -> Self {
        Self {
            tool_radius_m: 0.025,
            wrist_radius_m: 0.030,
            height_m: 0.020,
            pair_half_angle_rad: 10f64.to_radians(),
            counts_per_n: 16_000.0,
            noise_counts: 160.0,
            drift_counts_per_sqrt_s: 80.0,
            bias_counts: [12_000.0, -8_000.0, 5_000.0, -15_000.0, 9_000.0, 3_000.0],
            full_scale_counts: FULL_SCALE_24_BIT,
            seed: 7,
        }
    }
}

/// Why a sensor cannot be built or read.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FtSensorError {
    /// A parameter is not finite or not positive where it must be.
    #[error("F/T sensor parameter {name} = {value} is invalid: {why}")]
    BadParam {
        /// Which.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        why: &'static str,
    },
    /// The legs do not span all six wrench directions.
    #[error("the F/T sensor's legs do not span the six wrench directions (singular structure)")]
    Singular,
    /// A wrench to read is not finite.
    #[error("wrench {0:?} is not finite")]
    BadWrench([f64; 6]),
}

/// The sensor.
#[derive(Debug, Clone)]
pub struct FtSensor {
    params: FtSensorParams,
    structure: Matrix6<f64>,
    sensitivity: Matrix6<f64>,
    bias: Vector6<f64>,
    stuck: [Option<i32>; 6],
    rng: XorShiftRng,
}

/// The structure matrix `A` (wrench = A leg forces) of a hexapod with the given plates.
fn structure(p: &FtSensorParams) -> Matrix6<f64> {
    let mut a = Matrix6::zeros();
    for pair in 0..3 {
        let centre = f64::from(pair) * 120f64.to_radians();
        for side in [-1.0, 1.0] {
            let k = pair as usize * 2 + usize::from(side > 0.0);
            let top_angle = centre + side * p.pair_half_angle_rad;
            // The leg runs to the wrist plate 60 deg further round, crossing its neighbour.
            let base_angle = centre + side * (60f64.to_radians() - p.pair_half_angle_rad);
            let top = Vector3::new(
                p.tool_radius_m * top_angle.cos(),
                p.tool_radius_m * top_angle.sin(),
                0.0,
            );
            let base = Vector3::new(
                p.wrist_radius_m * base_angle.cos(),
                p.wrist_radius_m * base_angle.sin(),
                -p.height_m,
            );
            let u = (top - base).normalize();
            let m = top.cross(&u);
            for r in 0..3 {
                a[(r, k)] = u[r];
                a[(r + 3, k)] = m[r];
            }
        }
    }
    a
}

impl FtSensor {
    /// A sensor; fails on bad parameters or a singular structure.
    pub fn new(params: FtSensorParams) -> Result<FtSensor, FtSensorError> {
        for (name, value) in [
            ("tool_radius_m", params.tool_radius_m),
            ("wrist_radius_m", params.wrist_radius_m),
            ("height_m", params.height_m),
            ("pair_half_angle_rad", params.pair_half_angle_rad),
            ("counts_per_n", params.counts_per_n),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(FtSensorError::BadParam {
                    name,
                    value,
                    why: "must be finite and positive",
                });
            }
        }
        for (name, value) in [
            ("noise_counts", params.noise_counts),
            ("drift_counts_per_sqrt_s", params.drift_counts_per_sqrt_s),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(FtSensorError::BadParam {
                    name,
                    value,
                    why: "must be finite and not negative",
                });
            }
        }
        if params.full_scale_counts <= 0 || params.bias_counts.iter().any(|b| !b.is_finite()) {
            return Err(FtSensorError::BadParam {
                name: "full_scale_counts / bias_counts",
                value: f64::from(params.full_scale_counts),
                why: "full scale must be positive and biases finite",
            });
        }
        let a = structure(&params);
        let sv = a.singular_values();
        // NaN singular values fail the comparison and count as singular.
        if sv.min().partial_cmp(&(1e-9 * sv.max())) != Some(std::cmp::Ordering::Greater) {
            return Err(FtSensorError::Singular);
        }
        let inv = a.try_inverse().ok_or(FtSensorError::Singular)?;
        Ok(FtSensor {
            sensitivity: inv * params.counts_per_n,
            structure: a,
            bias: Vector6::from_row_slice(&params.bias_counts),
            stuck: [None; 6],
            rng: XorShiftRng::seed_from_u64(params.seed),
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &FtSensorParams {
        &self.params
    }

    /// `S`: counts per unit wrench (N, N m).
    pub fn sensitivity(&self) -> &Matrix6<f64> {
        &self.sensitivity
    }

    /// The factory calibration `C = S^-1 = A / g`: wrench (N, N m) per count, rows fx fy fz tx ty tz.
    pub fn calibration(&self) -> Matrix6<f64> {
        self.structure / self.params.counts_per_n
    }

    /// The calibration as the board takes it (`f32`, row major).
    pub fn calibration_f32(&self) -> [[f32; 6]; 6] {
        let c = self.calibration();
        let mut out = [[0.0f32; 6]; 6];
        for (r, row) in out.iter_mut().enumerate() {
            for (k, v) in row.iter_mut().enumerate() {
                *v = c[(r, k)] as f32;
            }
        }
        out
    }

    /// Standard deviation of the wrench noise the gauge noise makes through `C`: `sigma sqrt(diag(C C^T))`.
    pub fn wrench_noise_std(&self) -> Vector6<f64> {
        let c = self.calibration();
        let cct = c * c.transpose();
        Vector6::from_fn(|i, _| cct[(i, i)].sqrt() * self.params.noise_counts)
    }

    /// The present bias, counts.
    pub fn bias_counts(&self) -> Vector6<f64> {
        self.bias
    }

    /// Freezes a channel at `counts` (None: releases it). Channels are 0-5.
    pub fn set_stuck(&mut self, channel: usize, counts: Option<i32>) {
        if let Some(s) = self.stuck.get_mut(channel) {
            *s = counts;
        }
    }

    /// One conversion of the wrench `w` (fx fy fz tx ty tz, N and N m, sensor frame: what the tool
    /// side exerts on the sensor) after `dt_s` of drift: `n = round(S w + b + noise)`, clamped to the
    /// full scale.
    pub fn read(&mut self, w: &[f64; 6], dt_s: f64) -> Result<[i32; 6], FtSensorError> {
        if w.iter().any(|v| !v.is_finite()) {
            return Err(FtSensorError::BadWrench(*w));
        }
        let p = self.params;
        let step = p.drift_counts_per_sqrt_s * dt_s.max(0.0).sqrt();
        for b in self.bias.iter_mut() {
            let z: f64 = self.rng.sample(StandardNormal);
            *b += step * z;
        }
        let clean = self.sensitivity * Vector6::from_row_slice(w) + self.bias;
        let fs = f64::from(p.full_scale_counts);
        let mut out = [0i32; 6];
        for (i, o) in out.iter_mut().enumerate() {
            let z: f64 = self.rng.sample(StandardNormal);
            let n = (clean[i] + p.noise_counts * z).round().clamp(-fs, fs);
            *o = self.stuck[i].unwrap_or(n as i32);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn calibration_inverts_the_sensitivity_and_legs_carry_the_wrench() {
        let s = FtSensor::new(FtSensorParams::default()).unwrap();
        let id = s.calibration() * s.sensitivity();
        assert_relative_eq!(id, Matrix6::identity(), epsilon = 1e-9);
        // A pure push along z is shared by the six legs equally (the structure is symmetric).
        let legs = s.sensitivity() * Vector6::new(0.0, 0.0, 60.0, 0.0, 0.0, 0.0) / 16_000.0;
        for l in legs.iter() {
            assert_relative_eq!(*l, legs[0], epsilon = 1e-9);
        }
        let noise = s.wrench_noise_std();
        assert!(noise[2] > 0.005 && noise[2] < 0.05, "{noise}");
    }

    #[test]
    fn readings_saturate_and_stick_and_bad_input_is_refused() {
        let mut s = FtSensor::new(FtSensorParams::default()).unwrap();
        let n = s.read(&[0.0, 0.0, 5000.0, 0.0, 0.0, 0.0], 1e-3).unwrap();
        assert!(n.iter().any(|c| c.abs() == FULL_SCALE_24_BIT));
        s.set_stuck(3, Some(42));
        assert_eq!(s.read(&[0.0; 6], 1e-3).unwrap()[3], 42);
        assert!(s.read(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], 1e-3).is_err());
        let bad = FtSensorParams {
            height_m: -1.0,
            ..FtSensorParams::default()
        };
        assert!(matches!(
            FtSensor::new(bad),
            Err(FtSensorError::BadParam {
                name: "height_m",
                ..
            })
        ));
        // Equal plates and pairs 60 deg apart: every leg vertical, no shear or torque about z.
        let vertical = FtSensorParams {
            pair_half_angle_rad: 30f64.to_radians(),
            tool_radius_m: 0.03,
            ..FtSensorParams::default()
        };
        assert_eq!(FtSensor::new(vertical).err(), Some(FtSensorError::Singular));
    }
}
