//! First-order low-pass filter and a debouncer.

/// First-order low-pass, discretised by matching the pole (exact for a step input held over each
/// sample): `y[k] = y[k-1] + alpha (x[k] - y[k-1])`, `alpha = 1 - exp(-2 pi fc T)`, with cut-off `fc` (Hz)
/// and sample time `T` (s). Stable for any positive `fc` and `T` (0 < alpha < 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass {
    alpha: f32,
    y: Option<f32>,
}

impl LowPass {
    /// A filter with cut-off `cutoff_hz` sampled every `dt_s`. Non-finite or non-positive values give a
    /// pass-through filter (alpha = 1) rather than garbage.
    pub fn new(cutoff_hz: f32, dt_s: f32) -> LowPass {
        let x = 2.0 * core::f32::consts::PI * cutoff_hz * dt_s;
        let alpha = if x.is_finite() && x > 0.0 {
            1.0 - libm::expf(-x)
        } else {
            1.0
        };
        LowPass { alpha, y: None }
    }

    /// Takes a sample; returns the filtered value. The first sample initialises the state; a non-finite
    /// sample is ignored (the last output is returned).
    pub fn update(&mut self, x: f32) -> f32 {
        if !x.is_finite() {
            return self.y.unwrap_or(0.0);
        }
        let y = match self.y {
            None => x,
            Some(y) => y + self.alpha * (x - y),
        };
        self.y = Some(y);
        y
    }

    /// The last output (0 before any sample).
    pub fn value(&self) -> f32 {
        self.y.unwrap_or(0.0)
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        self.y = None;
    }

    /// The smoothing factor.
    pub fn alpha(&self) -> f32 {
        self.alpha
    }
}

/// True after `n` consecutive true samples; false at the first false one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Debounce {
    need: u32,
    run: u32,
}

impl Debounce {
    /// Needs `n` (at least 1) samples in a row.
    pub fn new(n: u32) -> Debounce {
        Debounce {
            need: n.max(1),
            run: 0,
        }
    }

    /// Takes a sample.
    pub fn update(&mut self, x: bool) -> bool {
        self.run = if x { self.run.saturating_add(1) } else { 0 };
        self.run >= self.need
    }

    /// Starts over.
    pub fn reset(&mut self) {
        self.run = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn step_response_reaches_63_percent_after_one_time_constant() {
        // tau = 1 / (2 pi fc) = 10 ms at fc = 15.9 Hz; after 10 samples of 1 ms: 1 - e^-1.
        let fc = 1.0 / (2.0 * core::f32::consts::PI * 0.010);
        let mut f = LowPass::new(fc, 1e-3);
        f.update(0.0);
        let mut y = 0.0;
        for _ in 0..10 {
            y = f.update(1.0);
        }
        assert_relative_eq!(y, 1.0 - (-1.0f32).exp(), epsilon = 1e-4);
    }

    #[test]
    fn bad_parameters_and_samples_do_not_poison_it() {
        let mut f = LowPass::new(f32::NAN, 1e-3);
        assert_eq!(f.alpha(), 1.0);
        assert_eq!(f.update(2.0), 2.0);
        assert_eq!(f.update(f32::INFINITY), 2.0);
        let g = LowPass::new(1e9, 1.0);
        assert!(g.alpha() > 0.0 && g.alpha() <= 1.0);
    }

    #[test]
    fn debounce_needs_a_run() {
        let mut d = Debounce::new(3);
        assert!(!d.update(true));
        assert!(!d.update(true));
        assert!(!d.update(false));
        assert!(!d.update(true));
        assert!(!d.update(true));
        assert!(d.update(true));
        assert!(d.update(true));
    }
}
