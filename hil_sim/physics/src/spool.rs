//! Cable spool on a motor shaft and the cable as a stiff tension-only spring.
//!
//! The spool winds the cable as the rotor turns positive: the cable's free (unstretched) length between
//! the spool and the tip knot is `L_free(phi) = L_free0 - r phi`. The cable is a linear spring of axial
//! stiffness EA / L_free with a little internal damping, and it carries tension only: when its path
//! through the body is shorter than its free length it is slack and carries nothing.
//!
//! Choices (the paper gives none of them):
//! - Spool radius 12 mm: the GM6020's 1.2 N m at 1.62 A (the older current scale) then makes the
//!   paper's largest cable force of 100 N, and 320 rpm no-load gives 0.40 m/s of cable.
//! - UHMWPE braided line of about 0.4 mm: about 200 N breaking load at 3.5 % elongation, so EA is
//!   about 5.7 kN; 5 kN is used. Over a 0.4 m free length that is 12.5 kN/m.
//! - Internal damping: 1 ms times the stiffness (a loss factor of 0.06 at 10 Hz).

/// Spool and cable parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableDriveParams {
    /// Spool radius (to the cable's centre line), m.
    pub spool_radius_m: f64,
    /// Spool inertia added to the rotor, kg m^2 (an aluminium spool of this size: about 1e-5).
    pub spool_inertia_kg_m2: f64,
    /// Axial stiffness of the cable, EA, N.
    pub axial_stiffness_n: f64,
    /// Damping time constant of the cable, s: damping = stiffness x this.
    pub damping_time_s: f64,
    /// Shortest free length the cable may be wound to, m (a stop: the rest of the cable is on the spool).
    pub min_free_length_m: f64,
}

impl Default for CableDriveParams {
    fn default() -> Self {
        Self {
            spool_radius_m: 0.012,
            spool_inertia_kg_m2: 1.0e-5,
            axial_stiffness_n: 5000.0,
            damping_time_s: 1.0e-3,
            min_free_length_m: 0.01,
        }
    }
}

/// Tension of a cable and its derivatives for the implicit body step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CableTension {
    /// Tension, N (>= 0).
    pub tension_n: f64,
    /// d tension / d path length, N/m (0 when slack).
    pub stiffness_n_per_m: f64,
    /// d tension / d path rate, N s/m (0 when slack).
    pub damping_n_s_per_m: f64,
}

/// One cable on its spool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableDrive {
    /// Parameters.
    pub params: CableDriveParams,
    /// Free length at rotor angle 0, m.
    pub free_length_at_zero_m: f64,
}

impl CableDrive {
    /// A cable whose free length is `free_length_at_zero_m` when the rotor angle is 0.
    pub fn new(params: CableDriveParams, free_length_at_zero_m: f64) -> Self {
        Self {
            params,
            free_length_at_zero_m,
        }
    }

    /// Free (unstretched) length at rotor angle `rotor_rad`, m: L_free0 - r phi, not below the stop.
    pub fn free_length_m(&self, rotor_rad: f64) -> f64 {
        (self.free_length_at_zero_m - self.params.spool_radius_m * rotor_rad)
            .max(self.params.min_free_length_m)
    }

    /// Rate of change of the free length, m/s (-r w while above the stop).
    pub fn free_length_rate_m_s(&self, rotor_rad: f64, rotor_rad_s: f64) -> f64 {
        if self.free_length_at_zero_m - self.params.spool_radius_m * rotor_rad
            > self.params.min_free_length_m
        {
            -self.params.spool_radius_m * rotor_rad_s
        } else {
            0.0
        }
    }

    /// Tension for a path length `path_m` changing at `path_rate_m_s` through the body, with the free
    /// length `free_m` changing at `free_rate_m_s`: T = (EA / L_free) s + c s' for stretch s > 0, where
    /// c = damping_time x EA / L_free; never negative (a slack cable carries nothing).
    pub fn tension(
        &self,
        path_m: f64,
        path_rate_m_s: f64,
        free_m: f64,
        free_rate_m_s: f64,
    ) -> CableTension {
        let stretch = path_m - free_m;
        if stretch <= 0.0 {
            return CableTension::default();
        }
        let k = self.params.axial_stiffness_n / free_m;
        let c = self.params.damping_time_s * k;
        let t = k * stretch + c * (path_rate_m_s - free_rate_m_s);
        if t <= 0.0 {
            return CableTension::default();
        }
        CableTension {
            tension_n: t,
            stiffness_n_per_m: k,
            damping_n_s_per_m: c,
        }
    }

    /// Elastic energy stored in the cable, J.
    pub fn energy_j(&self, path_m: f64, free_m: f64) -> f64 {
        let stretch = (path_m - free_m).max(0.0);
        0.5 * self.params.axial_stiffness_n / free_m * stretch * stretch
    }

    /// Torque the cable puts on the rotor, N m, as a load (opposing winding): T r.
    pub fn load_torque_nm(&self, tension_n: f64) -> f64 {
        tension_n * self.params.spool_radius_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tension_only_spring() {
        let c = CableDrive::new(CableDriveParams::default(), 0.4);
        // Winding one radian shortens the free length by the radius.
        assert!((c.free_length_m(1.0) - (0.4 - 0.012)).abs() < 1e-15);
        // Slack when the path is shorter than the free length, however fast it moves.
        assert_eq!(c.tension(0.39, 1.0, 0.4, 0.0).tension_n, 0.0);
        // Taut: EA / L per metre of stretch.
        let t = c.tension(0.401, 0.0, 0.4, 0.0);
        assert!((t.tension_n - 5000.0 / 0.4 * 0.001).abs() < 1e-9);
        assert!((t.stiffness_n_per_m - 12_500.0).abs() < 1e-9);
        // Damping never makes it push.
        assert_eq!(c.tension(0.4001, -10.0, 0.4, 0.0).tension_n, 0.0);
        // The stop: winding past it no longer shortens the cable.
        assert_eq!(c.free_length_m(1e3), 0.01);
        assert_eq!(c.free_length_rate_m_s(1e3, 5.0), 0.0);
    }
}
