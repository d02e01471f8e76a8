//! Ray casting of the synthetic scene (parry3d shapes): floor, belt mesh, bobbin and arm.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d::math::Vector as PVec;
use parry3d::query::{Ray, RayCast};
use parry3d::shape::{Capsule, Cylinder, HalfSpace, TriMesh};

use super::SceneError;

fn pv(v: &Vector3<f64>) -> PVec {
    PVec::new(v.x as f32, v.y as f32, v.z as f32)
}

fn nv(v: PVec) -> Vector3<f64> {
    Vector3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z))
}

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// The floor (grey).
    Floor,
    /// The belt (scarlet).
    Belt,
    /// The bobbin (steel).
    Bobbin,
    /// The robot's arm.
    Arm,
}

/// A ray hit: distance along the unit ray (metres), the surface and its unit normal (world).
#[derive(Debug, Clone, Copy)]
pub struct Hit {
    /// Distance along the ray, metres.
    pub toi_m: f64,
    /// Which surface.
    pub surface: Surface,
    /// Unit normal, world frame.
    pub normal_world: Vector3<f64>,
}

/// The scene's shapes in the world frame.
pub struct SceneShapes {
    floor: HalfSpace,
    belt: TriMesh,
    bobbin: Option<(Cylinder, Isometry3<f64>)>,
    arm: Option<Capsule>,
}

/// A bobbin lying on the floor with its axis horizontal.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bobbin {
    /// Axis centre on the floor plane (x, y), metres; the axis is at height `radius_m`.
    pub centre_xy_m: [f64; 2],
    /// Direction of the axis, radians about z from the world x axis.
    pub axis_yaw_rad: f64,
    /// Outer radius (the coiled belt), metres: 0.665 in the paper.
    pub radius_m: f64,
    /// Width between the sides, metres: 0.38 in the paper.
    pub width_m: f64,
}

impl SceneShapes {
    /// Builds the shapes: the belt mesh from its surface grid (two triangles per cell).
    pub fn new(
        belt_points_world: &[Point3<f64>],
        belt_triangles: Vec<[u32; 3]>,
        bobbin: Option<Bobbin>,
        arm_segment_world: Option<(Point3<f64>, Point3<f64>, f64)>,
    ) -> Result<Self, SceneError> {
        let verts = belt_points_world.iter().map(|p| pv(&p.coords)).collect();
        let belt = TriMesh::new(verts, belt_triangles)
            .map_err(|e| SceneError::Geometry(format!("belt mesh: {e:?}")))?;
        let bobbin = bobbin.map(|b| {
            // parry's cylinder runs along its local y axis; turn y onto the horizontal axis direction.
            let axis = Vector3::new(b.axis_yaw_rad.cos(), b.axis_yaw_rad.sin(), 0.0);
            let rot = nalgebra::UnitQuaternion::rotation_between(&Vector3::y(), &axis)
                .unwrap_or_else(|| {
                    nalgebra::UnitQuaternion::from_axis_angle(
                        &Vector3::z_axis(),
                        std::f64::consts::PI,
                    )
                });
            let pose = Isometry3::from_parts(
                nalgebra::Translation3::new(b.centre_xy_m[0], b.centre_xy_m[1], b.radius_m),
                rot,
            );
            (
                Cylinder::new((b.width_m / 2.0) as f32, b.radius_m as f32),
                pose,
            )
        });
        let arm =
            arm_segment_world.map(|(a, b, r)| Capsule::new(pv(&a.coords), pv(&b.coords), r as f32));
        Ok(Self {
            floor: HalfSpace::new(PVec::Z),
            belt,
            bobbin,
            arm,
        })
    }

    /// Replaces the arm.
    pub fn set_arm(&mut self, arm_segment_world: Option<(Point3<f64>, Point3<f64>, f64)>) {
        self.arm =
            arm_segment_world.map(|(a, b, r)| Capsule::new(pv(&a.coords), pv(&b.coords), r as f32));
    }

    /// Distance along the unit ray to the arm, if it is hit within `max_m`.
    pub fn arm_toi(&self, origin: &Point3<f64>, dir: &Vector3<f64>, max_m: f64) -> Option<f64> {
        let ray = Ray::new(pv(&origin.coords), pv(dir));
        self.arm
            .as_ref()?
            .cast_local_ray(&ray, max_m as f32, true)
            .map(f64::from)
    }

    /// The nearest hit of a ray (origin and unit direction in the world frame), arm included or not.
    pub fn cast(&self, origin: &Point3<f64>, dir: &Vector3<f64>, with_arm: bool) -> Option<Hit> {
        let ray = Ray::new(pv(&origin.coords), pv(dir));
        let max = 20.0f32;
        let mut best: Option<Hit> = None;
        let mut consider = |toi: f32, normal: PVec, surface: Surface| {
            let toi_m = f64::from(toi);
            if best.is_none_or(|b| toi_m < b.toi_m) {
                best = Some(Hit {
                    toi_m,
                    surface,
                    normal_world: nv(normal),
                });
            }
        };
        if let Some(i) = self.floor.cast_local_ray_and_get_normal(&ray, max, true) {
            consider(i.time_of_impact, i.normal, Surface::Floor);
        }
        if let Some(i) = self.belt.cast_local_ray_and_get_normal(&ray, max, false) {
            consider(i.time_of_impact, i.normal, Surface::Belt);
        }
        if let Some((cyl, pose)) = &self.bobbin {
            let o = pose.inverse_transform_point(origin);
            let d = pose.inverse_transform_vector(dir);
            let local = Ray::new(pv(&o.coords), pv(&d));
            if let Some(i) = cyl.cast_local_ray_and_get_normal(&local, max, true) {
                consider(
                    i.time_of_impact,
                    pv(&(pose.rotation * nv(i.normal))),
                    Surface::Bobbin,
                );
            }
        }
        if with_arm {
            if let Some(arm) = &self.arm {
                if let Some(i) = arm.cast_local_ray_and_get_normal(&ray, max, true) {
                    consider(i.time_of_impact, i.normal, Surface::Arm);
                }
            }
        }
        best
    }
}
