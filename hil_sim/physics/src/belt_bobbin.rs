//! A belt coiled on a bobbin, and its top layer under a scraping gripper (belt paper, section IV-A).
//!
//! Geometry (world frame: x from the robot towards the bobbin, y along the bobbin axis, z up). The
//! bobbin of the paper (inner / outer radius 36.5 / 66.5 cm, 38 cm between the sides) stands on its
//! sides, so its axis is 66.5 cm above the floor; the coil's surface is a cylinder of radius
//! `coil_radius_m` about a centre that may sit off the bobbin axis by `coil_offset_m` (a coil wound
//! slightly eccentric: the pre-computed trajectory, planned on the nominal circle, then misses the
//! surface by a few millimetres, as in the paper's Fig. 10). Elevation `theta` is measured on the
//! robot's side from the horizontal: the surface point is `c + R (-cos theta, 0, sin theta)`. The
//! unwinding direction there is `t = (-sin theta, 0, -cos theta)` (down, towards the robot); the "lip"
//! is the coil's equator on the robot's side (`theta = 0`), below which the surface turns under.
//!
//! The gripper (fingers with sponge) touches the top layer with a Hunt-Crossley-like normal force
//! `N = max(0, k d + c d')` (depth `d` into the coil surface: sponge and layers) and drags it through
//! the sponge's shear spring `f = k_t z` (`z` the shear deflection), bounded by static friction
//! `|f| <= mu1 N` (gripper on belt; beyond it the gripper slips over the layer). The top layer slides
//! over the layer below, with the paper's friction model `F_f = mu F_N`, when
//! `|f + P| > R = mu2 (N + N_w) + F_b`:
//!
//! - `mu2 N`: the gripper's normal force passes through the top layer to the one below (paper:
//!   "the normal force F_N ... transmitted layer-by-layer");
//! - `N_w = 2 w g R`: the top turn's weight pressing on the coil (the normal component of `w g` over
//!   the upper half of the turn; `w` the belt's mass per length);
//! - `F_b = B / (2 R^2)`: bending, the energy per length to straighten the belt where it leaves the
//!   coil (only once an end hangs; `B = E b t^3 / 12`);
//! - `P`: gravity on the overhang beyond the lip, pulling in the unwinding direction:
//!   `w g R (1 - cos(L/R))` while it is still curled on the coil, `w g L` once it hangs.
//!
//! So with the gripper pressing and moving, the layer follows only if `mu1 N > mu2 (N + N_w) + F_b -
//! P`, i.e. above the separation force `N* = (mu2 N_w + F_b - P) / (mu1 - mu2)`. The overhang `L` grows
//! with the slid length; it stays curled on the coil by its own bending stiffness until the moment of
//! its weight about the lip, `w g R^2 (a - sin a) ~ w g L^3 / (6 R)` (`a = L / R`), beats the bending
//! moment `B / R` of straightening it: beyond `L_fall = (6 B / (w g))^(1/3)` the end peels off and
//! hangs ("the unwound part ... falls"). A hanging end heavier than what holds the layer,
//! `w g L > mu2 N_w + F_b`, unwinds the layer by itself (the gripper gone) until it lies on the floor.
//!
//! Parameters and how they were chosen. Belt: the paper's 31 cm wide, 1.1 mm thick belt, rubber of
//! 1500 kg/m^3 (0.51 kg/m), bending modulus 50 MPa (a rubber belt with a fabric ply; pure rubber is
//! 5-10 MPa): `B = 1.7e-3 N m^2`, `L_fall = 0.127 m`. Coil radius 0.60 m (a nearly full bobbin):
//! `N_w = 6.0 N`. The paper gives no friction coefficients ("difficult to estimate ... we determined
//! the target force by trial and error"), only that 10 N does not separate the layer and that 20 N
//! does; the sponges they added to the fingers show that `mu1 - mu2` was small. We take
//! `mu2 = 0.30` (rubber on rubber's fabric back) and choose `mu1 = 0.43` (sponge on rubber) so that
//! `N* = 13.7 N`, in the middle of 10-20 N in ratio, with margins of 3.7 N below and 6.3 N above;
//! the loose end starts 8 cm past the lip (curled: shorter than `L_fall`), so a full 30 deg scrape
//! (0.31 m) both peels it and leaves it heavier than its hold (0.36 m hanging): it then falls to the
//! floor once the gripper lets go, as in the paper's Fig. 11 (e).

use nalgebra::Vector3;

/// Standard gravity, m/s^2.
pub const GRAVITY_M_S2: f64 = 9.80665;

/// The bobbin and its coil.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BobbinParams {
    /// The bobbin axis point halfway between the sides, world, m.
    pub centre_world_m: [f64; 3],
    /// Hub radius, m.
    pub inner_radius_m: f64,
    /// Side (flange) radius, m.
    pub outer_radius_m: f64,
    /// Distance between the sides, m.
    pub width_m: f64,
    /// Radius of the coil's surface (the top layer), m.
    pub coil_radius_m: f64,
    /// Offset of the coil's centre from the bobbin axis, (x, z) in the world, m.
    pub coil_offset_m: [f64; 2],
}

impl BobbinParams {
    /// The paper's bobbin standing on its sides 95 cm in front of the robot (axis along world y),
    /// with a 60 cm coil whose centre sits 3 mm towards the robot and 2 mm low.
    pub fn paper() -> BobbinParams {
        BobbinParams {
            centre_world_m: [0.95, 0.0, 0.665],
            inner_radius_m: 0.365,
            outer_radius_m: 0.665,
            width_m: 0.38,
            coil_radius_m: 0.60,
            coil_offset_m: [-0.003, -0.002],
        }
    }

    /// The coil's centre, world, m.
    pub fn coil_centre_m(&self) -> Vector3<f64> {
        let c = self.centre_world_m;
        Vector3::new(
            c[0] + self.coil_offset_m[0],
            c[1],
            c[2] + self.coil_offset_m[1],
        )
    }
}

/// The belt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeltParams {
    /// Width, m.
    pub width_m: f64,
    /// Thickness, m.
    pub thickness_m: f64,
    /// Density, kg/m^3.
    pub density_kg_m3: f64,
    /// Bending modulus, Pa.
    pub bending_modulus_pa: f64,
    /// Friction gripper (sponge) on belt, mu1.
    pub mu_gripper_belt: f64,
    /// Friction belt on belt, mu2.
    pub mu_belt_belt: f64,
    /// Length of the loose end past the lip at the start, m.
    pub free_end_overhang_m: f64,
}

impl BeltParams {
    /// The paper's belt (31 cm x 1.1 mm) with our material and friction numbers (module docs).
    pub fn paper() -> BeltParams {
        BeltParams {
            width_m: 0.31,
            thickness_m: 0.0011,
            density_kg_m3: 1500.0,
            bending_modulus_pa: 5e7,
            mu_gripper_belt: 0.43,
            mu_belt_belt: 0.30,
            free_end_overhang_m: 0.08,
        }
    }
}

/// The gripper's contact with the coil.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactParams {
    /// Normal stiffness of sponge and layers, N/m.
    pub normal_stiffness_n_m: f64,
    /// Normal damping, N s/m.
    pub normal_damping_n_s_m: f64,
    /// Shear stiffness of the sponge, N/m.
    pub shear_stiffness_n_m: f64,
    /// Velocity scale of the regularised friction across the belt (along the axis), m/s.
    pub lateral_slip_m_s: f64,
}

impl Default for ContactParams {
    fn default() -> ContactParams {
        ContactParams {
            normal_stiffness_n_m: 2000.0,
            normal_damping_n_s_m: 30.0,
            shear_stiffness_n_m: 3000.0,
            lateral_slip_m_s: 0.002,
        }
    }
}

/// Why the model refused.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BeltError {
    /// A parameter is out of its range.
    #[error("belt/bobbin parameter {name} = {value} is invalid: {why}")]
    BadParam {
        /// Which.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        why: &'static str,
    },
    /// A step's input is not finite, or the step is not positive.
    #[error("belt step input is not finite or the time step {dt_s} s is not positive")]
    BadInput {
        /// The step.
        dt_s: f64,
    },
}

/// The gripper-coil contact of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BeltContact {
    /// Force of the belt on the tool, world, N.
    pub force_on_tool_world_n: Vector3<f64>,
    /// Normal force, N.
    pub normal_n: f64,
    /// Shear force the sponge puts on the top layer along the unwinding direction, N (the tool feels
    /// its opposite).
    pub shear_n: f64,
    /// Depth into the coil surface, m.
    pub depth_m: f64,
    /// Whether the tool touches the coil.
    pub touching: bool,
    /// Whether the gripper slips over the layer (shear at mu1 N).
    pub slipping: bool,
}

/// The top layer's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LayerState {
    /// Length slid in the unwinding direction since the start, m.
    pub slid_m: f64,
    /// Loose end's length past the lip, m.
    pub overhang_m: f64,
    /// The end has peeled off the coil and hangs (the layer is separated).
    pub peeled: bool,
    /// The end reached the floor.
    pub on_floor: bool,
    /// Sliding speed, m/s.
    pub speed_m_s: f64,
}

/// Belt on bobbin.
#[derive(Debug, Clone, PartialEq)]
pub struct BeltOnBobbin {
    bobbin: BobbinParams,
    belt: BeltParams,
    contact: ContactParams,
    layer: LayerState,
    shear_m: f64,
    present: bool,
}

fn positive(name: &'static str, value: f64) -> Result<(), BeltError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(BeltError::BadParam {
            name,
            value,
            why: "must be finite and positive",
        })
    }
}

impl BeltOnBobbin {
    /// The model, after checking every parameter.
    pub fn new(
        bobbin: BobbinParams,
        belt: BeltParams,
        contact: ContactParams,
    ) -> Result<BeltOnBobbin, BeltError> {
        for (name, v) in [
            ("inner_radius_m", bobbin.inner_radius_m),
            ("outer_radius_m", bobbin.outer_radius_m),
            ("width_m", bobbin.width_m),
            ("coil_radius_m", bobbin.coil_radius_m),
            ("belt width_m", belt.width_m),
            ("thickness_m", belt.thickness_m),
            ("density_kg_m3", belt.density_kg_m3),
            ("bending_modulus_pa", belt.bending_modulus_pa),
            ("mu_gripper_belt", belt.mu_gripper_belt),
            ("mu_belt_belt", belt.mu_belt_belt),
            ("normal_stiffness_n_m", contact.normal_stiffness_n_m),
            ("shear_stiffness_n_m", contact.shear_stiffness_n_m),
            ("lateral_slip_m_s", contact.lateral_slip_m_s),
        ] {
            positive(name, v)?;
        }
        if !(bobbin.coil_radius_m > bobbin.inner_radius_m
            && bobbin.coil_radius_m < bobbin.outer_radius_m)
        {
            return Err(BeltError::BadParam {
                name: "coil_radius_m",
                value: bobbin.coil_radius_m,
                why: "must lie between the hub and the sides",
            });
        }
        if belt.width_m > bobbin.width_m {
            return Err(BeltError::BadParam {
                name: "belt width_m",
                value: belt.width_m,
                why: "must fit between the bobbin's sides",
            });
        }
        let finite = bobbin.centre_world_m.iter().all(|v| v.is_finite())
            && bobbin.coil_offset_m.iter().all(|v| v.is_finite())
            && contact.normal_damping_n_s_m.is_finite()
            && contact.normal_damping_n_s_m >= 0.0
            && belt.free_end_overhang_m.is_finite()
            && belt.free_end_overhang_m >= 0.0;
        if !finite {
            return Err(BeltError::BadParam {
                name: "centre, offset, damping or free end",
                value: f64::NAN,
                why: "must be finite (damping and free end not negative)",
            });
        }
        let mut m = BeltOnBobbin {
            bobbin,
            belt,
            contact,
            layer: LayerState::default(),
            shear_m: 0.0,
            present: true,
        };
        m.layer.overhang_m = belt.free_end_overhang_m;
        if m.layer.overhang_m >= m.fall_length_m() {
            m.layer.peeled = true;
        }
        Ok(m)
    }

    /// The paper's bobbin and belt with our numbers.
    pub fn paper() -> BeltOnBobbin {
        // The defaults are valid by construction (tested).
        BeltOnBobbin {
            bobbin: BobbinParams::paper(),
            belt: BeltParams::paper(),
            contact: ContactParams::default(),
            layer: LayerState {
                overhang_m: BeltParams::paper().free_end_overhang_m,
                ..LayerState::default()
            },
            shear_m: 0.0,
            present: true,
        }
    }

    /// The bobbin.
    pub fn bobbin(&self) -> &BobbinParams {
        &self.bobbin
    }

    /// The belt.
    pub fn belt(&self) -> &BeltParams {
        &self.belt
    }

    /// The contact.
    pub fn contact_params(&self) -> &ContactParams {
        &self.contact
    }

    /// The top layer's state.
    pub fn layer(&self) -> LayerState {
        self.layer
    }

    /// Takes the bobbin away (true) or puts it back: a contact that vanishes, for tests.
    pub fn set_present(&mut self, present: bool) {
        self.present = present;
    }

    /// Mass per length, kg/m: `rho b t`.
    pub fn mass_per_length_kg_m(&self) -> f64 {
        self.belt.density_kg_m3 * self.belt.width_m * self.belt.thickness_m
    }

    /// Bending stiffness `B = E b t^3 / 12`, N m^2.
    pub fn bending_stiffness_n_m2(&self) -> f64 {
        self.belt.bending_modulus_pa * self.belt.width_m * self.belt.thickness_m.powi(3) / 12.0
    }

    /// The overhang beyond which the curled end peels off: `L_fall = (6 B / (w g))^(1/3)`, m.
    pub fn fall_length_m(&self) -> f64 {
        (6.0 * self.bending_stiffness_n_m2() / (self.mass_per_length_kg_m() * GRAVITY_M_S2)).cbrt()
    }

    /// `N_w = 2 w g R`: the top turn's weight on the coil, N.
    pub fn weight_normal_n(&self) -> f64 {
        2.0 * self.mass_per_length_kg_m() * GRAVITY_M_S2 * self.bobbin.coil_radius_m
    }

    /// `F_b = B / (2 R^2)` once an end hangs, else 0, N.
    fn bending_hold_n(&self) -> f64 {
        if self.layer.peeled {
            self.bending_stiffness_n_m2() / (2.0 * self.bobbin.coil_radius_m.powi(2))
        } else {
            0.0
        }
    }

    /// Height of the lip above the floor, m.
    pub fn lip_height_m(&self) -> f64 {
        self.bobbin.coil_centre_m().z
    }

    /// `P`: gravity on the overhang along the unwinding direction, N.
    pub fn overhang_pull_n(&self) -> f64 {
        let wg = self.mass_per_length_kg_m() * GRAVITY_M_S2;
        let l = self.layer.overhang_m.max(0.0);
        if self.layer.peeled {
            wg * l.min(self.lip_height_m())
        } else {
            let r = self.bobbin.coil_radius_m;
            wg * r * (1.0 - (l / r).min(std::f64::consts::FRAC_PI_2).cos())
        }
    }

    /// What holds the layer besides the gripper's own normal force: `mu2 N_w + F_b`, N.
    pub fn hold_n(&self) -> f64 {
        self.belt.mu_belt_belt * self.weight_normal_n() + self.bending_hold_n()
    }

    /// The separation force `N* = (mu2 N_w + F_b - P) / (mu1 - mu2)`: the smallest normal force with
    /// which a moving gripper drags the top layer (None when `mu1 <= mu2`: it never does).
    pub fn separation_force_n(&self) -> Option<f64> {
        let d = self.belt.mu_gripper_belt - self.belt.mu_belt_belt;
        (d > 0.0).then(|| ((self.hold_n() - self.overhang_pull_n()) / d).max(0.0))
    }

    /// Point on the coil surface at elevation `theta_rad` (robot side) and lateral `y_m`, world, m.
    pub fn surface_point_m(&self, theta_rad: f64, y_m: f64) -> Vector3<f64> {
        self.bobbin.coil_centre_m()
            + Vector3::new(-theta_rad.cos(), 0.0, theta_rad.sin()) * self.bobbin.coil_radius_m
            + Vector3::y() * y_m
    }

    /// One step: the tool tip at `tip_world_m` moving at `tip_vel_world_m_s`. Returns the contact;
    /// the layer slides, peels and falls as the module docs say.
    pub fn step(
        &mut self,
        tip_world_m: &Vector3<f64>,
        tip_vel_world_m_s: &Vector3<f64>,
        dt_s: f64,
    ) -> Result<BeltContact, BeltError> {
        if !(dt_s.is_finite() && dt_s > 0.0)
            || tip_world_m
                .iter()
                .chain(tip_vel_world_m_s.iter())
                .any(|v| !v.is_finite())
        {
            return Err(BeltError::BadInput { dt_s });
        }
        let c = self.bobbin.coil_centre_m();
        let d = tip_world_m - c;
        let along = d.y;
        let radial = Vector3::new(d.x, 0.0, d.z);
        let r = radial.norm();
        let depth = self.bobbin.coil_radius_m - r;
        let touching =
            self.present && depth > 0.0 && along.abs() <= self.belt.width_m / 2.0 && r > 1e-6;
        let mu1 = self.belt.mu_gripper_belt;
        let mu2 = self.belt.mu_belt_belt;
        let pull = self.overhang_pull_n();
        let m = self.mass_per_length_kg_m()
            * (std::f64::consts::TAU * self.bobbin.coil_radius_m + self.layer.overhang_m.max(0.0));
        let mut out = BeltContact::default();
        let mut ds = 0.0;
        if touching {
            let n_out = radial / r;
            let t = n_out.cross(&Vector3::y());
            let depth_rate = -tip_vel_world_m_s.dot(&n_out);
            let k = &self.contact;
            let normal =
                (k.normal_stiffness_n_m * depth + k.normal_damping_n_s_m * depth_rate).max(0.0);
            let hold = mu2 * (normal + self.weight_normal_n()) + self.bending_hold_n();
            let fmax = mu1 * normal;
            let kt = k.shear_stiffness_n_m;
            let z_trial = self.shear_m + tip_vel_world_m_s.dot(&t) * dt_s;
            let f1 = (kt * z_trial).clamp(-fmax, fmax);
            let mut slipping = (kt * z_trial).abs() > fmax;
            let f = if (f1 + pull).abs() <= hold {
                self.layer.speed_m_s = 0.0;
                f1
            } else {
                let sign = (f1 + pull).signum();
                let target = sign * hold - pull;
                if target.abs() <= fmax {
                    // The layer moves with the sponge, which holds the limiting shear.
                    ds = z_trial - target / kt;
                    slipping = false;
                    self.layer.speed_m_s = ds / dt_s;
                    target
                } else {
                    // The layer runs on against the slipping gripper.
                    let f = target.clamp(-fmax, fmax);
                    let net = f + pull - sign * hold;
                    self.layer.speed_m_s += net / m * dt_s;
                    ds = self.layer.speed_m_s * dt_s;
                    slipping = true;
                    f
                }
            };
            self.shear_m = f / kt;
            let lateral_speed = tip_vel_world_m_s.y;
            let lateral = -mu1 * normal * (lateral_speed / k.lateral_slip_m_s).tanh();
            out = BeltContact {
                force_on_tool_world_n: n_out * normal - t * f + Vector3::y() * lateral,
                normal_n: normal,
                shear_n: f,
                depth_m: depth,
                touching: true,
                slipping,
            };
        } else {
            self.shear_m = 0.0;
            let hold = self.hold_n();
            if self.layer.speed_m_s > 0.0 || pull > hold {
                self.layer.speed_m_s = (self.layer.speed_m_s + (pull - hold) / m * dt_s).max(0.0);
                ds = self.layer.speed_m_s * dt_s;
            }
        }
        let floor = self.lip_height_m();
        if self.layer.on_floor {
            // Lying on the floor it slides no further by itself.
            ds = ds.min(0.0);
            self.layer.speed_m_s = self.layer.speed_m_s.min(0.0);
        }
        self.layer.slid_m += ds;
        self.layer.overhang_m = self.belt.free_end_overhang_m + self.layer.slid_m;
        if !self.layer.peeled && self.layer.overhang_m >= self.fall_length_m() {
            self.layer.peeled = true;
        }
        if self.layer.peeled && self.layer.overhang_m >= floor {
            self.layer.on_floor = true;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_numbers_of_the_module_docs() {
        let b = BeltOnBobbin::paper();
        assert_eq!(
            BeltOnBobbin::new(
                BobbinParams::paper(),
                BeltParams::paper(),
                ContactParams::default()
            )
            .unwrap(),
            b
        );
        assert_relative_eq!(b.mass_per_length_kg_m(), 0.5115, epsilon = 1e-4);
        assert_relative_eq!(b.bending_stiffness_n_m2(), 1.719e-3, epsilon = 1e-5);
        assert_relative_eq!(b.fall_length_m(), 0.127, epsilon = 1e-3);
        assert_relative_eq!(b.weight_normal_n(), 6.02, epsilon = 0.01);
        let n = b.separation_force_n().unwrap();
        assert!(n > 13.0 && n < 14.5, "{n}");
        // The margins of the paper's observation.
        assert!(n - 10.0 > 3.0 && 20.0 - n > 5.0);
    }

    /// A gripper pressing with `normal_n` drags along the coil from 45 to 15 deg at 45 mm/s.
    fn scrape(normal_n: f64) -> BeltOnBobbin {
        let mut b = BeltOnBobbin::paper();
        let k = b.contact_params().normal_stiffness_n_m;
        let r = b.bobbin().coil_radius_m;
        let c = b.bobbin().coil_centre_m();
        let speed = 0.045;
        let (t0, t1) = (45f64.to_radians(), 15f64.to_radians());
        let dt = 1e-3;
        let steps = ((t0 - t1) * r / speed / dt) as usize;
        let depth = normal_n / k;
        for i in 0..=steps {
            let th = t0 - (t0 - t1) * i as f64 / steps as f64;
            let out = Vector3::new(-th.cos(), 0.0, th.sin());
            let tip = c + out * (r - depth);
            let vel = Vector3::new(-th.sin(), 0.0, -th.cos()) * speed;
            let contact = b.step(&tip, &vel, dt).unwrap();
            assert!(contact.touching);
            assert_relative_eq!(contact.normal_n, normal_n, epsilon = 1e-6);
        }
        b
    }

    #[test]
    fn ten_newtons_slip_over_the_layer_and_twenty_drag_it_off() {
        let at10 = scrape(10.0);
        assert_eq!(at10.layer().slid_m, 0.0);
        assert!(!at10.layer().peeled);
        let at20 = scrape(20.0);
        let l = at20.layer();
        assert!(l.slid_m > 0.30, "{l:?}");
        assert!(l.peeled);
        // Let go: the hanging end (0.39 m, 1.96 N) outweighs the hold (1.81 N) and reaches the floor.
        let mut b = at20;
        let away = Vector3::new(0.0, 0.0, 2.0);
        for _ in 0..20_000 {
            b.step(&away, &Vector3::zeros(), 1e-3).unwrap();
        }
        assert!(b.layer().on_floor, "{:?}", b.layer());
    }

    #[test]
    fn shear_on_the_tool_is_the_hold_when_dragging_and_mu1_n_when_slipping() {
        let mut b = BeltOnBobbin::paper();
        let r = b.bobbin().coil_radius_m;
        let c = b.bobbin().coil_centre_m();
        let th = 0.6f64;
        let out = Vector3::new(-th.cos(), 0.0, th.sin());
        let t = Vector3::new(-th.sin(), 0.0, -th.cos());
        let mut last = BeltContact::default();
        for _ in 0..500 {
            last = b.step(&(c + out * (r - 0.01)), &(t * 0.05), 1e-3).unwrap();
        }
        // 20 N: dragging, f = mu2 (N + N_w) - P (P of the step before: 1e-4 N less).
        let expect = 0.3 * (20.0 + b.weight_normal_n()) - b.overhang_pull_n();
        assert!(!last.slipping);
        assert_relative_eq!(last.shear_n, expect, epsilon = 1e-3);
        assert_relative_eq!(
            last.force_on_tool_world_n.dot(&t),
            -last.shear_n,
            epsilon = 1e-9
        );
        let mut b = BeltOnBobbin::paper();
        for _ in 0..500 {
            last = b.step(&(c + out * (r - 0.005)), &(t * 0.05), 1e-3).unwrap();
        }
        assert!(last.slipping);
        assert_relative_eq!(last.shear_n, 0.43 * 10.0, epsilon = 1e-6);
    }

    #[test]
    fn bad_parameters_and_inputs_are_named() {
        let mut bob = BobbinParams::paper();
        bob.coil_radius_m = 0.7;
        let e = BeltOnBobbin::new(bob, BeltParams::paper(), ContactParams::default()).unwrap_err();
        assert!(e.to_string().contains("coil_radius_m"), "{e}");
        let mut belt = BeltParams::paper();
        belt.mu_belt_belt = f64::NAN;
        let e =
            BeltOnBobbin::new(BobbinParams::paper(), belt, ContactParams::default()).unwrap_err();
        assert!(e.to_string().contains("mu_belt_belt"), "{e}");
        let mut b = BeltOnBobbin::paper();
        assert!(b
            .step(&Vector3::new(f64::NAN, 0.0, 0.0), &Vector3::zeros(), 1e-3)
            .is_err());
        assert!(b.step(&Vector3::zeros(), &Vector3::zeros(), 0.0).is_err());
    }
}
