//! PI controller with anti-windup by conditional integration (clamping).

/// `u = kp e + ki integral(e)`, saturated to `[-limit, limit]`. The integrator stops while the output
/// is saturated in the direction of the error (conditional integration), so it does not wind up while
/// the actuator is at its limit, and it is clamped so that `ki * integral` alone never exceeds the limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pi {
    /// Proportional gain.
    pub kp: f32,
    /// Integral gain (per second).
    pub ki: f32,
    /// Output limit (symmetric).
    pub limit: f32,
    integral: f32,
}

impl Pi {
    /// A controller; negative or non-finite gains and limits are taken as 0.
    pub fn new(kp: f32, ki: f32, limit: f32) -> Pi {
        let ok = |v: f32| if v.is_finite() && v > 0.0 { v } else { 0.0 };
        Pi {
            kp: ok(kp),
            ki: ok(ki),
            limit: ok(limit),
            integral: 0.0,
        }
    }

    /// One step with error `e` and sample time `dt_s`; returns the saturated output.
    pub fn update(&mut self, e: f32, dt_s: f32) -> f32 {
        if !e.is_finite() || !dt_s.is_finite() || dt_s <= 0.0 {
            return self.output(0.0);
        }
        let unsat = self.kp * e + self.ki * self.integral;
        let saturated_same_way =
            (unsat >= self.limit && e > 0.0) || (unsat <= -self.limit && e < 0.0);
        if !saturated_same_way {
            self.integral += e * dt_s;
            if self.ki > 0.0 {
                let max_i = self.limit / self.ki;
                self.integral = self.integral.clamp(-max_i, max_i);
            }
        }
        self.output(e)
    }

    fn output(&self, e: f32) -> f32 {
        (self.kp * e + self.ki * self.integral).clamp(-self.limit, self.limit)
    }

    /// Starts over with the integrator preset so that the output equals `u0` for zero error (bumpless
    /// switch into this controller).
    pub fn reset_to(&mut self, u0: f32) {
        self.integral = if self.ki > 0.0 && u0.is_finite() {
            (u0 / self.ki).clamp(-self.limit / self.ki, self.limit / self.ki)
        } else {
            0.0
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_to_remove_steady_error() {
        // plant: y' = u - 0.5 (constant load); PI drives y' to the set point 1.
        let mut pi = Pi::new(2.0, 20.0, 10.0);
        let mut speed = 0.0f32;
        for _ in 0..5000 {
            let u = pi.update(1.0 - speed, 1e-3);
            speed += (u - 0.5 - speed) * 1e-3 * 50.0;
        }
        assert!((speed - 1.0).abs() < 1e-3, "{speed}");
    }

    #[test]
    fn does_not_wind_up_at_the_limit() {
        let mut pi = Pi::new(1.0, 100.0, 1.0);
        for _ in 0..10_000 {
            assert_eq!(pi.update(5.0, 1e-3), 1.0);
        }
        // error reverses: output leaves the limit at once, not after unwinding 10 s of integral
        let u = pi.update(-0.5, 1e-3);
        assert!(u < 1.0, "{u}");
        let mut b = Pi::new(1.0, 10.0, 2.0);
        b.reset_to(1.5);
        assert!((b.update(0.0, 1e-3) - 1.5).abs() < 1e-6);
        assert_eq!(Pi::new(f32::NAN, -1.0, 1.0).update(1.0, 1e-3), 0.0);
    }
}
