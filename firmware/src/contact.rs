//! Contact detection from motor current (SpiRobs paper, Fig. 5: "the threshold for contact detection
//! is set ... where the maximum value of the current is recorded as the robot is running without
//! contact"). Shared by the SpiRob controller (contact while reaching) and the gripper (grasp while
//! closing).
//!
//! The current magnitude goes through a first-order low-pass ([`LowPass`]); a calibration run without
//! contact records the largest filtered value `i_max`; the threshold is `i_max (1 + margin) + floor`;
//! contact is declared after `debounce` consecutive filtered samples above it. The filter removes
//! sensing noise (its cut-off sets the latency: about one time constant, 1 / (2 pi fc)); the margin
//! and floor keep free motion, whose current never exceeded `i_max` in calibration, from triggering; the
//! debounce rejects single spikes.

use crate::filter::{Debounce, LowPass};

/// Detector settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactConfig {
    /// Low-pass cut-off, Hz.
    pub cutoff_hz: f32,
    /// Sample time, s.
    pub dt_s: f32,
    /// Relative margin above the calibrated maximum.
    pub margin: f32,
    /// Absolute margin, A.
    pub floor_a: f32,
    /// Consecutive samples above the threshold that make a contact.
    pub debounce: u32,
}

/// One sample's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSample {
    /// Filtered current magnitude, A.
    pub filtered_a: f32,
    /// Above the threshold on this sample.
    pub above: bool,
    /// Contact (debounced).
    pub contact: bool,
}

/// The detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactDetector {
    config: ContactConfig,
    filter: LowPass,
    debounce: Debounce,
    threshold_a: Option<f32>,
    calibration_max_a: Option<f32>,
}

impl ContactDetector {
    /// A detector, not calibrated.
    pub fn new(config: ContactConfig) -> ContactDetector {
        ContactDetector {
            config,
            filter: LowPass::new(config.cutoff_hz, config.dt_s),
            debounce: Debounce::new(config.debounce),
            threshold_a: None,
            calibration_max_a: None,
        }
    }

    /// Changes the settings, keeping the calibration (the threshold is recomputed from it).
    pub fn configure(&mut self, config: ContactConfig) {
        self.config = config;
        self.filter = LowPass::new(config.cutoff_hz, config.dt_s);
        self.debounce = Debounce::new(config.debounce);
        if let Some(m) = self.calibration_max_a {
            self.threshold_a = Some(self.threshold_for(m));
        }
    }

    fn threshold_for(&self, max_a: f32) -> f32 {
        max_a * (1.0 + self.config.margin.max(0.0)) + self.config.floor_a.max(0.0)
    }

    /// Starts over: filter and debounce state (not the calibration).
    pub fn reset(&mut self) {
        self.filter.reset();
        self.debounce.reset();
    }

    /// Starts a calibration run: the largest filtered current from now on is recorded.
    pub fn start_calibration(&mut self) {
        self.reset();
        self.calibration_max_a = Some(0.0);
        self.threshold_a = None;
    }

    /// A calibration sample: filters and records the maximum.
    pub fn calibrate(&mut self, current_a: f32) -> f32 {
        let y = self.filter.update(libm::fabsf(current_a));
        if let Some(m) = self.calibration_max_a.as_mut() {
            if y > *m {
                *m = y;
            }
        }
        y
    }

    /// Ends the calibration run and sets the threshold; returns it (None if no run was started).
    pub fn finish_calibration(&mut self) -> Option<f32> {
        let m = self.calibration_max_a?;
        let t = self.threshold_for(m);
        self.threshold_a = Some(t);
        self.reset();
        Some(t)
    }

    /// Sets the threshold directly (A), e.g. from a parameter; `None` or a non-finite value uncalibrates.
    pub fn set_threshold(&mut self, threshold_a: Option<f32>) {
        self.threshold_a = threshold_a.filter(|t| t.is_finite() && *t > 0.0);
    }

    /// The threshold in force, A.
    pub fn threshold_a(&self) -> Option<f32> {
        self.threshold_a
    }

    /// The largest current of the last calibration run, A.
    pub fn calibration_max_a(&self) -> Option<f32> {
        self.calibration_max_a
    }

    /// A sample that only runs the filter (no calibration record, no detection, debounce cleared): for
    /// the blanking window at the start of a move, so that the filter is settled when detection starts.
    pub fn track(&mut self, current_a: f32) -> f32 {
        self.debounce.reset();
        self.filter.update(libm::fabsf(current_a))
    }

    /// The last filtered current magnitude, A (0 before the first sample).
    pub fn filtered_a(&self) -> f32 {
        self.filter.value()
    }

    /// A detection sample. Without a threshold it never reports contact.
    pub fn update(&mut self, current_a: f32) -> ContactSample {
        let filtered_a = self.filter.update(libm::fabsf(current_a));
        let above = self.threshold_a.is_some_and(|t| filtered_a > t);
        let contact = self.debounce.update(above);
        ContactSample {
            filtered_a,
            above,
            contact,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> ContactConfig {
        ContactConfig {
            cutoff_hz: 60.0,
            dt_s: 1e-3,
            margin: 0.3,
            floor_a: 0.02,
            debounce: 4,
        }
    }

    #[test]
    fn threshold_is_the_calibrated_maximum_with_margins() {
        let mut d = ContactDetector::new(config());
        assert!(!d.update(10.0).contact, "uncalibrated detectors never fire");
        d.start_calibration();
        for i in 0..1000 {
            d.calibrate(0.1 + 0.01 * ((i % 7) as f32 - 3.0) / 3.0);
        }
        let t = d.finish_calibration().unwrap();
        let m = d.calibration_max_a().unwrap();
        assert!(m > 0.1 && m <= 0.111, "{m}");
        assert!((t - (m * 1.3 + 0.02)).abs() < 1e-6);
    }

    #[test]
    fn free_motion_like_the_calibration_never_fires_and_a_step_does_within_the_filter_delay() {
        let mut d = ContactDetector::new(config());
        d.start_calibration();
        for i in 0..1000 {
            d.calibrate(0.1 + 0.01 * (((i * 37) % 11) as f32 - 5.0) / 5.0);
        }
        d.finish_calibration();
        for i in 0..5000 {
            assert!(
                !d.update(0.1 + 0.01 * (((i * 53) % 11) as f32 - 5.0) / 5.0)
                    .contact
            );
        }
        // a one-sample spike (0.4 A: the filtered value stays above the threshold for 2 samples) is
        // rejected by the debounce
        d.update(0.4);
        let mut fired_at = None;
        for k in 0..200 {
            if d.update(0.1).contact {
                fired_at = Some(k);
            }
        }
        assert_eq!(fired_at, None);
        // a step to 0.3 A: filtered crosses 0.163 A within a few ms, then 4 samples of debounce
        for k in 0..100 {
            if d.update(0.3).contact {
                fired_at = Some(k);
                break;
            }
        }
        let k = fired_at.unwrap();
        assert!((3..=12).contains(&k), "fired after {k} ms");
    }
}
