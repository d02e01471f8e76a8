//! Synthetic RGB-D scenes with ground truth: the paper's belt (104 x 31 x 0.11 cm, scarlet) on a grey floor in
//! front of a head camera (640 x 480, Xtion intrinsics), flat or bent, with a bobbin and an arm as occluders,
//! depth noise that grows with distance, colour noise and lighting changes, and short sequences of a moving
//! belt for tracking.
//!
//! World frame: x forward from the robot, y to its left, z up, floor at z = 0. The camera sits at
//! `camera_height_m` above the origin and looks at a point on the floor `look_at_xy_m`.
//!
//! Depth noise: the axial model of Nguyen, Izadi and Lovell (3DIMPVT 2012) for structured-light sensors,
//! sigma_z(z) = 1.2 mm + 1.9 mm (z - 0.4 m)^2 / m^2, then rounding to whole millimetres, and a dropout rate
//! of invalid (zero) pixels. Colour: albedo x light tint x gain x (ambient + (1 - ambient) |n . l|) plus
//! Gaussian noise per channel.

mod belt;
mod render;

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};

pub use belt::{BeltPlacement, BeltSurface, Bend};
pub use render::{Bobbin, Surface};

use crate::camera::{Camera, Intrinsics};
use crate::io::{ColorImage, DepthImage, RgbdFrame};
use crate::model::grid_triangles;
use render::SceneShapes;

/// Errors of the scene generator.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// A parameter is out of its domain.
    #[error("scene: {name} = {value} is outside {domain}")]
    BadParameter {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Its domain.
        domain: &'static str,
    },
    /// A shape could not be built.
    #[error("scene geometry: {0}")]
    Geometry(String),
    /// The occlusion asked for cannot be reached with the arm.
    #[error(
        "scene: cannot occlude {wanted:.0} % of the belt with the arm (at most {reached:.0} %)"
    )]
    OcclusionUnreachable {
        /// Percent asked for.
        wanted: f64,
        /// Percent reached at the largest arm.
        reached: f64,
    },
    /// The belt is not in view.
    #[error("scene: the belt is not in the camera's view")]
    BeltNotVisible,
}

/// Lighting: a directional light plus ambient, a colour tint and an overall gain.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Lighting {
    /// Overall gain (1 = nominal; 0.4 dim, 1.4 bright and partly clipped).
    pub gain: f64,
    /// Per-channel tint of the light (warm white is about [1.0, 0.9, 0.75]).
    pub tint_rgb: [f64; 3],
    /// Ambient share in [0, 1].
    pub ambient: f64,
    /// Direction towards the light, world frame (need not be unit).
    pub towards_light_world: [f64; 3],
    /// Colour noise standard deviation per channel, in 8-bit counts.
    pub noise_counts: f64,
}

impl Default for Lighting {
    fn default() -> Self {
        Self {
            gain: 1.0,
            tint_rgb: [1.0, 1.0, 1.0],
            ambient: 0.45,
            towards_light_world: [-0.3, 0.2, 1.0],
            noise_counts: 3.0,
        }
    }
}

/// Depth sensor model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DepthNoise {
    /// Constant part of the axial noise, metres (Nguyen et al.: 0.0012).
    pub sigma0_m: f64,
    /// Quadratic part, metres per square metre past 0.4 m (Nguyen et al.: 0.0019).
    pub sigma2_per_m2: f64,
    /// Share of pixels that return no depth.
    pub dropout: f64,
    /// Nearest and farthest measured depth, metres (Xtion: 0.5 to 4.5 m in practice).
    pub range_m: [f64; 2],
}

impl Default for DepthNoise {
    fn default() -> Self {
        Self {
            sigma0_m: 0.0012,
            sigma2_per_m2: 0.0019,
            dropout: 0.01,
            range_m: [0.5, 4.5],
        }
    }
}

impl DepthNoise {
    /// sigma_z(z) = sigma0 + sigma2 (z - 0.4)^2 (Nguyen et al. 2012), metres.
    pub fn sigma_m(&self, z_m: f64) -> f64 {
        self.sigma0_m + self.sigma2_per_m2 * (z_m - 0.4).powi(2)
    }
}

/// Everything that makes one synthetic frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SceneParams {
    /// Camera intrinsics.
    pub intrinsics: Intrinsics,
    /// Camera height above the floor, metres (a head camera: 1.5).
    pub camera_height_m: f64,
    /// The floor point the optical axis goes through, world (x, y), metres.
    pub look_at_xy_m: [f64; 2],
    /// The belt.
    pub belt: BeltPlacement,
    /// The bobbin, if any.
    pub bobbin: Option<Bobbin>,
    /// Share of the belt's visible pixels that the arm hides, in [0, 0.8); 0 = no arm.
    pub arm_occlusion: f64,
    /// Lighting.
    pub lighting: Lighting,
    /// Depth noise.
    pub depth_noise: DepthNoise,
    /// Random seed for the noise.
    pub seed: u64,
}

/// Named scenes for the command line and the figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Preset {
    /// The belt lying flat.
    Flat,
    /// The belt with a raised bend (one edge higher).
    Bent,
    /// Flat, 30 % of it hidden by the arm.
    FlatOccluded,
    /// Bent, 30 % of it hidden by the arm.
    BentOccluded,
}

impl Preset {
    /// Every preset.
    pub const ALL: [Preset; 4] = [
        Preset::Flat,
        Preset::Bent,
        Preset::FlatOccluded,
        Preset::BentOccluded,
    ];

    /// The preset's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Flat => "flat",
            Preset::Bent => "bent",
            Preset::FlatOccluded => "flat-occluded",
            Preset::BentOccluded => "bent-occluded",
        }
    }

    /// The preset by name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The preset's scene; `seed` varies the belt's pose (a few cm, a few degrees), the lighting and the
    /// noise. Seed 0 is the nominal scene.
    pub fn params(self, seed: u64) -> SceneParams {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let jitter = |rng: &mut rand::rngs::StdRng, a: f64| {
            if seed == 0 {
                0.0
            } else {
                rng.random_range(-a..a)
            }
        };
        let bent = matches!(self, Preset::Bent | Preset::BentOccluded);
        let bend = bent.then(|| Bend {
            at_fraction: 0.55 + jitter(&mut rng, 0.1),
            span_m: 0.36 + jitter(&mut rng, 0.05),
            height_m: 0.14 + jitter(&mut rng, 0.03),
            edge_lift: 0.35,
        });
        let belt = BeltPlacement {
            centre_xy_m: [1.0 + jitter(&mut rng, 0.08), jitter(&mut rng, 0.08)],
            yaw_rad: 0.12 + jitter(&mut rng, 0.25),
            bend,
        };
        let lighting = if seed == 0 {
            Lighting::default()
        } else {
            Lighting {
                gain: rng.random_range(0.45..1.35),
                tint_rgb: [
                    1.0,
                    rng.random_range(0.85..1.0),
                    rng.random_range(0.7..1.05),
                ],
                ambient: rng.random_range(0.3..0.6),
                towards_light_world: [
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    1.0,
                ],
                noise_counts: 3.0,
            }
        };
        SceneParams {
            intrinsics: Intrinsics::xtion_vga(),
            camera_height_m: 1.5,
            look_at_xy_m: [1.0, 0.0],
            belt,
            bobbin: Some(Bobbin {
                centre_xy_m: [2.35, -0.05],
                axis_yaw_rad: std::f64::consts::FRAC_PI_2,
                radius_m: 0.665,
                width_m: 0.38,
            }),
            arm_occlusion: if matches!(self, Preset::FlatOccluded | Preset::BentOccluded) {
                0.3
            } else {
                0.0
            },
            lighting,
            depth_noise: DepthNoise::default(),
            seed,
        }
    }
}

/// Ground truth of a synthetic frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    /// The belt's top surface on a 1 cm grid (105 x 32), camera frame.
    pub surface_camera: BeltSurface,
    /// The same in the world frame.
    pub surface_world: BeltSurface,
    /// Share of the belt's pixels hidden by the arm.
    pub arm_occlusion: f64,
    /// Share of the belt's pixels hidden by anything (arm, bobbin), of those it would cover alone.
    pub total_occlusion: f64,
    /// Pixels where the belt is seen.
    pub belt_pixels: usize,
}

/// A synthetic frame and its ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticFrame {
    /// The RGB-D frame (with the camera pose in the world).
    pub frame: RgbdFrame,
    /// Ground truth.
    pub truth: Truth,
}

/// The head camera's pose: at (0, 0, h), optical axis through the floor point, image x to the right.
/// Optical frame: z_c = forward, x_c = z_c x z_world (right), y_c = z_c x x_c (down).
pub fn head_camera_pose(height_m: f64, look_at_xy_m: [f64; 2]) -> Isometry3<f64> {
    let eye = Vector3::new(0.0, 0.0, height_m);
    let z_c = (Vector3::new(look_at_xy_m[0], look_at_xy_m[1], 0.0) - eye).normalize();
    let x_c = z_c.cross(&Vector3::z()).normalize();
    let y_c = z_c.cross(&x_c);
    let rot = Rotation3::from_basis_unchecked(&[x_c, y_c, z_c]);
    Isometry3::from_parts(
        Translation3::from(eye),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}

fn check(name: &'static str, value: f64, ok: bool, domain: &'static str) -> Result<(), SceneError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SceneError::BadParameter {
            name,
            value,
            domain,
        })
    }
}

impl SceneParams {
    fn validate(&self) -> Result<(), SceneError> {
        self.intrinsics
            .validate()
            .map_err(|e| SceneError::Geometry(e.to_string()))?;
        check(
            "camera_height_m",
            self.camera_height_m,
            self.camera_height_m > 0.1,
            "(0.1, inf) m",
        )?;
        check(
            "arm_occlusion",
            self.arm_occlusion,
            (0.0..0.8).contains(&self.arm_occlusion),
            "[0, 0.8)",
        )?;
        check(
            "lighting.gain",
            self.lighting.gain,
            self.lighting.gain > 0.0,
            "(0, inf)",
        )?;
        check(
            "lighting.ambient",
            self.lighting.ambient,
            (0.0..=1.0).contains(&self.lighting.ambient),
            "[0, 1]",
        )?;
        check(
            "depth_noise.dropout",
            self.depth_noise.dropout,
            (0.0..1.0).contains(&self.depth_noise.dropout),
            "[0, 1)",
        )?;
        if let Some(b) = self.belt.bend {
            check(
                "bend.at_fraction",
                b.at_fraction,
                b.at_fraction > 0.0 && b.at_fraction < 1.0,
                "(0, 1)",
            )?;
            check(
                "bend.span_m",
                b.span_m,
                b.span_m > 0.0 && b.span_m < 1.0,
                "(0, 1) m",
            )?;
            check(
                "bend.height_m",
                b.height_m,
                b.height_m >= 0.0 && b.height_m < 0.5,
                "[0, 0.5) m",
            )?;
            check(
                "bend.edge_lift",
                b.edge_lift,
                (0.0..1.0).contains(&b.edge_lift),
                "[0, 1)",
            )?;
        }
        Ok(())
    }
}

const ALBEDO_FLOOR: [f64; 3] = [0.55, 0.55, 0.53];
/// Scarlet, about sRGB (255, 36, 0) under the nominal light.
const ALBEDO_BELT: [f64; 3] = [1.0, 0.14, 0.0];
const ALBEDO_BOBBIN: [f64; 3] = [0.36, 0.38, 0.42];
const ALBEDO_ARM: [f64; 3] = [0.62, 0.64, 0.7];

/// Renders one frame of the scene (see the module doc for the sensor models).
pub fn generate(params: &SceneParams) -> Result<SyntheticFrame, SceneError> {
    params.validate()?;
    let k = params.intrinsics;
    let pose_world_camera = head_camera_pose(params.camera_height_m, params.look_at_xy_m);
    let surface_world = params.belt.surface(105, 32);
    let eye = Point3::from(pose_world_camera.translation.vector);
    let mut shapes = SceneShapes::new(
        &surface_world.points_world,
        grid_triangles(105, 32),
        params.bobbin,
        None,
    )?;
    let (w, h) = (k.width as usize, k.height as usize);
    let dirs: Vec<(Vector3<f64>, Vector3<f64>)> = (0..w * h)
        .map(|i| {
            let d_cam = k.ray_direction((i % w) as f64, (i / w) as f64);
            (d_cam, pose_world_camera.rotation * d_cam)
        })
        .collect();
    // Without the arm: where is the belt seen, and where would it be alone (for the total occlusion)?
    let static_hits: Vec<_> = dirs
        .iter()
        .map(|(_, d)| shapes.cast(&eye, d, false))
        .collect();
    let belt_toi: Vec<(usize, f64)> = static_hits
        .iter()
        .enumerate()
        .filter_map(|(i, hit)| {
            hit.filter(|h| h.surface == Surface::Belt)
                .map(|h| (i, h.toi_m))
        })
        .collect();
    if belt_toi.is_empty() {
        return Err(SceneError::BeltNotVisible);
    }
    let belt_alone = SceneShapes::new(
        &surface_world.points_world,
        grid_triangles(105, 32),
        None,
        None,
    )?;
    let alone_pixels = dirs
        .iter()
        .filter(|(_, d)| {
            belt_alone
                .cast(&eye, d, false)
                .is_some_and(|h| h.surface == Surface::Belt)
        })
        .count();
    let arm_occlusion = place_arm(&mut shapes, params, &eye, &surface_world, &dirs, &belt_toi)?;

    let mut rng = rand::rngs::StdRng::seed_from_u64(params.seed);
    let color_noise = Normal::new(0.0, params.lighting.noise_counts.max(0.0))
        .map_err(|e| SceneError::Geometry(e.to_string()))?;
    let light = Vector3::from(params.lighting.towards_light_world)
        .try_normalize(1e-9)
        .unwrap_or(Vector3::z());
    let mut color = ColorImage::filled(k.width, k.height, [0, 0, 0]);
    let mut depth = DepthImage {
        width: k.width,
        height: k.height,
        depth: vec![0; w * h],
    };
    let mut belt_pixels = 0;
    for (i, (d_cam, d_world)) in dirs.iter().enumerate() {
        let hit = if params.arm_occlusion > 0.0 {
            shapes.cast(&eye, d_world, true)
        } else {
            static_hits[i]
        };
        let Some(hit) = hit else { continue };
        belt_pixels += usize::from(hit.surface == Surface::Belt);
        let albedo = match hit.surface {
            Surface::Floor => ALBEDO_FLOOR,
            Surface::Belt => ALBEDO_BELT,
            Surface::Bobbin => ALBEDO_BOBBIN,
            Surface::Arm => ALBEDO_ARM,
        };
        let shade = params.lighting.ambient
            + (1.0 - params.lighting.ambient) * hit.normal_world.dot(&light).abs();
        let mut rgb = [0u8; 3];
        for c in 0..3 {
            let v = 255.0 * albedo[c] * params.lighting.tint_rgb[c] * params.lighting.gain * shade
                + color_noise.sample(&mut rng);
            rgb[c] = v.round().clamp(0.0, 255.0) as u8;
        }
        color.put((i % w) as i64, (i / w) as i64, rgb);
        let z = hit.toi_m * d_cam.z;
        let noise = &params.depth_noise;
        let zn = z + Normal::new(0.0, noise.sigma_m(z)).map_or(0.0, |n| n.sample(&mut rng));
        let dropped = rng.random_range(0.0..1.0) < noise.dropout;
        if !dropped && (noise.range_m[0]..=noise.range_m[1]).contains(&zn) {
            depth.depth[i] = (zn * 1000.0).round() as u16;
        }
    }
    let camera_world = pose_world_camera.inverse();
    let surface_camera = BeltSurface {
        points_world: surface_world
            .points_world
            .iter()
            .map(|p| camera_world * p)
            .collect(),
        ..surface_world.clone()
    };
    let frame = RgbdFrame {
        color,
        depth,
        depth_scale_m: 0.001,
        camera: Camera {
            intrinsics: k,
            pose_world_camera: Some(pose_world_camera),
        },
    };
    let total_occlusion = 1.0 - belt_pixels as f64 / alone_pixels.max(1) as f64;
    Ok(SyntheticFrame {
        frame,
        truth: Truth {
            surface_camera,
            surface_world,
            arm_occlusion,
            total_occlusion,
            belt_pixels,
        },
    })
}

/// Places the arm (a capsule from the right shoulder towards a point above the belt) and bisects its radius
/// until it hides the asked share of the belt's pixels. Returns the share reached.
fn place_arm(
    shapes: &mut SceneShapes,
    params: &SceneParams,
    eye: &Point3<f64>,
    surface_world: &BeltSurface,
    dirs: &[(Vector3<f64>, Vector3<f64>)],
    belt_toi: &[(usize, f64)],
) -> Result<f64, SceneError> {
    if params.arm_occlusion <= 0.0 {
        return Ok(0.0);
    }
    let n = surface_world.points_world.len() as f64;
    let centre = surface_world
        .points_world
        .iter()
        .fold(Vector3::zeros(), |a, p| a + p.coords)
        / n;
    let shoulder = eye + Vector3::new(0.05, -0.3, -0.35);
    let hand = eye + (centre + Vector3::new(0.0, 0.15, 0.1) - eye.coords) * 0.6;
    let hidden = |shapes: &SceneShapes| {
        belt_toi
            .iter()
            .filter(|(i, toi)| shapes.arm_toi(eye, &dirs[*i].1, *toi).is_some())
            .count() as f64
            / belt_toi.len() as f64
    };
    let (mut lo, mut hi) = (0.005, 0.3);
    shapes.set_arm(Some((shoulder, hand, hi)));
    let reached = hidden(shapes);
    if reached < params.arm_occlusion {
        return Err(SceneError::OcclusionUnreachable {
            wanted: 100.0 * params.arm_occlusion,
            reached: 100.0 * reached,
        });
    }
    for _ in 0..18 {
        let mid = 0.5 * (lo + hi);
        shapes.set_arm(Some((shoulder, hand, mid)));
        if hidden(shapes) < params.arm_occlusion {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    shapes.set_arm(Some((shoulder, hand, hi)));
    Ok(hidden(shapes))
}

/// A sequence of `frames` frames of a moving belt (for tracking): starting from `params`, the belt slides
/// `step_m` per frame along +y and turns `turn_rad` per frame, and a bend's crest rises by 2 mm per frame.
pub fn sequence(
    params: &SceneParams,
    frames: usize,
    step_m: f64,
    turn_rad: f64,
) -> Result<Vec<SyntheticFrame>, SceneError> {
    (0..frames)
        .map(|f| {
            let mut p = params.clone();
            p.belt.centre_xy_m[1] += step_m * f as f64;
            p.belt.yaw_rad += turn_rad * f as f64;
            if let Some(b) = p.belt.bend.as_mut() {
                b.height_m += 0.002 * f as f64;
            }
            p.seed = params.seed.wrapping_add(f as u64);
            generate(&p)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_pose_looks_at_the_floor_point() {
        let pose = head_camera_pose(1.5, [1.0, 0.0]);
        let on_axis = pose * Point3::new(0.0, 0.0, (1.0f64 + 1.5 * 1.5).sqrt());
        approx::assert_relative_eq!(on_axis, Point3::new(1.0, 0.0, 0.0), epsilon = 1e-9);
        // Image right (x_c) is the robot's right (-y), image down (y_c) has a downward component.
        let right = pose.rotation * Vector3::x();
        let down = pose.rotation * Vector3::y();
        assert!(right.y < -0.99 && down.z < -0.5);
    }

    #[test]
    fn occluded_preset_hides_the_asked_share() {
        let s = generate(&Preset::BentOccluded.params(0)).unwrap();
        assert!(
            (s.truth.arm_occlusion - 0.3).abs() < 0.01,
            "{}",
            s.truth.arm_occlusion
        );
        let flat = generate(&Preset::Flat.params(0)).unwrap();
        assert_eq!(flat.truth.arm_occlusion, 0.0);
        assert!(
            flat.truth.belt_pixels > 10_000,
            "{}",
            flat.truth.belt_pixels
        );
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut p = Preset::Flat.params(0);
        p.arm_occlusion = 0.9;
        assert!(generate(&p)
            .unwrap_err()
            .to_string()
            .contains("arm_occlusion"));
        p = Preset::Flat.params(0);
        p.belt.centre_xy_m = [-5.0, 0.0];
        assert_eq!(generate(&p).unwrap_err(), SceneError::BeltNotVisible);
    }
}
