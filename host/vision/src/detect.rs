//! The detection pipeline (paper, Fig. 3): RGB-D frame -> point cloud -> HSV segmentation -> voxel filter ->
//! belt points Y and floor points -> grid model placed by PCA (or the previous frame's result when
//! tracking) -> non-rigid CPD -> floor plane, heights, grasp points and state.
//!
//! Segmentation runs per pixel (in image space, as in the paper), then each class is voxel-filtered:
//! belt points at `leaf_m`, floor candidates (every `floor_stride`-th pixel, everything not scarlet) at
//! twice that. Frames: everything is computed in the camera frame; world-frame copies are made when the
//! camera's pose is known.

use std::time::Instant;

use nalgebra::Point3;

use crate::camera::Intrinsics;
use crate::cloud::{CloudError, PointCloud, VoxelGrid};
use crate::cpd::{CpdError, CpdParams, Kernel, Workspace};
use crate::grasp::{
    analyse, fit_floor, GraspAnalysis, GraspError, GraspParams, Plane, RansacParams,
};
use crate::io::RgbdFrame;
use crate::model::{surface_grid, GridModel, ModelError};
use crate::segment::{HsvClassifier, HsvRange, SegmentError};

/// Errors of the pipeline; each names its stage.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DetectError {
    /// Point-cloud stage.
    #[error(transparent)]
    Cloud(#[from] CloudError),
    /// Colour range.
    #[error(transparent)]
    Segment(#[from] SegmentError),
    /// Model.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Registration.
    #[error(transparent)]
    Cpd(#[from] CpdError),
    /// Floor and grasps.
    #[error(transparent)]
    Grasp(#[from] GraspError),
    /// Too few belt points were segmented.
    #[error("only {found} scarlet belt points after segmentation and voxel filtering (need at least {needed}); check the HSV range, the lighting, or whether the belt is in view")]
    NoBelt {
        /// Points found.
        found: usize,
        /// Points needed.
        needed: usize,
    },
    /// A cloud given without colours cannot be segmented.
    #[error("the point cloud has no colours, so the scarlet belt cannot be segmented (give red/green/blue or rgb fields)")]
    NoColors,
    /// The frame's images do not match its intrinsics, or its depth scale is not a length.
    #[error("RGB-D frame: {what}")]
    BadFrame {
        /// What was wrong.
        what: String,
    },
    /// A parameter is out of range.
    #[error("detect: {name} = {value} is outside {domain}")]
    BadParameter {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Its domain.
        domain: &'static str,
    },
}

/// Parameters of the whole pipeline.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DetectParams {
    /// Model rows (along the belt).
    pub rows: usize,
    /// Model columns (across the belt).
    pub cols: usize,
    /// Belt length, metres.
    pub length_m: f64,
    /// Belt width, metres.
    pub width_m: f64,
    /// Voxel leaf of the belt cloud, metres (3 cm gives about 400 belt points at 1.8 m, as in the paper).
    pub leaf_m: f64,
    /// Take every n-th pixel (in u and v) as a floor candidate.
    pub floor_stride: usize,
    /// The belt's colour box.
    pub hsv: HsvRange,
    /// Registration.
    pub cpd: CpdParams,
    /// Floor fit.
    pub ransac: RansacParams,
    /// Grasp analysis.
    pub grasp: GraspParams,
    /// Fewest belt points accepted after filtering.
    pub min_belt_points: usize,
}

impl Default for DetectParams {
    fn default() -> Self {
        Self {
            rows: 10,
            cols: 3,
            length_m: crate::model::BELT_LENGTH_M,
            width_m: crate::model::BELT_WIDTH_M,
            leaf_m: 0.03,
            floor_stride: 4,
            hsv: HsvRange::scarlet(),
            cpd: CpdParams::default(),
            ransac: RansacParams::default(),
            grasp: GraspParams::default(),
            min_belt_points: 20,
        }
    }
}

/// Wall-clock time of each stage, milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Timings {
    /// Deprojection and segmentation.
    pub segment_ms: f64,
    /// Voxel filters.
    pub voxel_ms: f64,
    /// RANSAC floor fit.
    pub floor_ms: f64,
    /// Model placement (PCA or warm start).
    pub init_ms: f64,
    /// CPD.
    pub cpd_ms: f64,
    /// Heights and grasp points.
    pub grasp_ms: f64,
    /// Everything.
    pub total_ms: f64,
}

/// One frame's result, camera frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// The registered model's nodes (rows x cols, row-major), camera frame, metres.
    pub nodes_camera: Vec<Point3<f64>>,
    /// The belt surface through the nodes, rim included ((rows + 2) x (cols + 2)), camera frame.
    pub surface_camera: Vec<Point3<f64>>,
    /// The floor plane, camera frame.
    pub floor_camera: Plane,
    /// Heights, state, grasp points (camera frame).
    pub analysis: GraspAnalysis,
    /// The belt points Y after filtering, camera frame.
    pub belt_points_camera: Vec<Point3<f64>>,
    /// Floor candidates after filtering.
    pub floor_points: usize,
    /// CPD iterations.
    pub cpd_iterations: usize,
    /// CPD's final sigma^2, m^2.
    pub cpd_sigma2_m2: f64,
    /// Whether CPD reached its tolerance.
    pub cpd_converged: bool,
    /// Whether the model started from the previous frame.
    pub warm_started: bool,
    /// Stage timings.
    pub timings: Timings,
}

/// The detector: its model and kernel (built once), the previous frame's result for tracking, and the
/// buffers every frame reuses (pixel classes, voxel tables, the registration's workspace), so that a
/// frame allocates little beyond its result.
#[derive(Debug, Clone)]
pub struct Detector {
    params: DetectParams,
    model: GridModel,
    kernel: Kernel,
    hsv: HsvClassifier,
    previous: Option<(Vec<Point3<f64>>, f64)>,
    /// Whether each detection starts from the previous one (tracking a sequence).
    pub tracking: bool,
    buffers: Buffers,
}

/// Per-frame buffers kept between frames.
#[derive(Debug, Clone, Default)]
struct Buffers {
    rays: Rays,
    belt_raw: Vec<Point3<f64>>,
    floor_raw: Vec<Point3<f64>>,
    belt: Vec<Point3<f64>>,
    floor: Vec<Point3<f64>>,
    voxels: VoxelGrid,
    cpd: Workspace,
}

/// The deprojection factors of a camera's pixel grid: (u - cx) / fx per column and (v - cy) / fy per row,
/// so that p = z ((u - cx) / fx, (v - cy) / fy, 1) costs two multiplications per pixel.
#[derive(Debug, Clone, Default)]
struct Rays {
    intrinsics: Option<Intrinsics>,
    x: Vec<f64>,
    y: Vec<f64>,
}

impl Rays {
    fn update(&mut self, k: &Intrinsics) {
        if self.intrinsics.as_ref() != Some(k) {
            self.x = (0..k.width).map(|u| (f64::from(u) - k.cx) / k.fx).collect();
            self.y = (0..k.height)
                .map(|v| (f64::from(v) - k.cy) / k.fy)
                .collect();
            self.intrinsics = Some(*k);
        }
    }
}

/// Checks that a frame's buffers hold width x height pixels of its intrinsics and that its depth scale is
/// a length.
fn check_frame(frame: &RgbdFrame) -> Result<(), DetectError> {
    let k = frame.camera.intrinsics;
    let pixels = k.width as usize * k.height as usize;
    let bad = |what: String| Err(DetectError::BadFrame { what });
    if frame.depth.depth.len() != pixels || frame.color.rgb.len() != 3 * pixels {
        return bad(format!(
            "{} depth values and {} colour bytes for {} x {} intrinsics (expected {pixels} and {})",
            frame.depth.depth.len(),
            frame.color.rgb.len(),
            k.width,
            k.height,
            3 * pixels
        ));
    }
    if !(frame.depth_scale_m.is_finite() && frame.depth_scale_m > 0.0) {
        return bad(format!(
            "depth_scale_m = {} is not a positive length",
            frame.depth_scale_m
        ));
    }
    Ok(())
}

impl Detector {
    /// Checks the parameters and builds the model and its kernel.
    pub fn new(params: DetectParams) -> Result<Self, DetectError> {
        params.hsv.validate()?;
        params.cpd.validate()?;
        if !(params.leaf_m.is_finite() && params.leaf_m > 0.0) {
            return Err(CloudError::BadLeaf {
                leaf_m: params.leaf_m,
            }
            .into());
        }
        if params.floor_stride == 0 {
            return Err(DetectError::BadParameter {
                name: "floor_stride",
                value: 0.0,
                domain: "1..",
            });
        }
        let model = GridModel::new(params.rows, params.cols, params.length_m, params.width_m)?;
        let kernel = Kernel::new(&model.rest_points(), params.cpd.beta_m, params.cpd.solver)?;
        Ok(Self {
            hsv: HsvClassifier::new(params.hsv)?,
            params,
            model,
            kernel,
            previous: None,
            tracking: false,
            buffers: Buffers::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &DetectParams {
        &self.params
    }

    /// The grid model.
    pub fn model(&self) -> &GridModel {
        &self.model
    }

    /// Forgets the previous frame (the next detection starts from PCA).
    pub fn reset(&mut self) {
        self.previous = None;
    }

    /// Detects the belt in an RGB-D frame: per pixel with depth (row by row), the HSV test; belt pixels and
    /// the floor candidates (every `floor_stride`-th pixel in u and v of the rest) are deprojected,
    /// p = z ((u - cx) / fx, (v - cy) / fy, 1) in the camera frame, metres. Errors name a frame whose
    /// buffers do not match its intrinsics.
    pub fn detect_rgbd(&mut self, frame: &RgbdFrame) -> Result<Detection, DetectError> {
        let start = Instant::now();
        check_frame(frame)?;
        let k = frame.camera.intrinsics;
        let (w, stride, scale) = (
            k.width as usize,
            self.params.floor_stride,
            frame.depth_scale_m,
        );
        let b = &mut self.buffers;
        b.rays.update(&k);
        b.belt_raw.clear();
        b.floor_raw.clear();
        let rows = frame.depth.depth.chunks_exact(w);
        for (v, (depth, rgb)) in rows.zip(frame.color.rgb.chunks_exact(3 * w)).enumerate() {
            let (ray_y, floor_row) = (b.rays.y[v], v % stride == 0);
            let pixels = depth.iter().zip(rgb.chunks_exact(3)).zip(&b.rays.x);
            for (u, ((&raw, c), &ray_x)) in pixels.enumerate() {
                if raw == 0 {
                    continue;
                }
                let belt = self.hsv.contains([c[0], c[1], c[2]]);
                if belt || (floor_row && u % stride == 0) {
                    let z = f64::from(raw) * scale;
                    let p = Point3::new(z * ray_x, z * ray_y, z);
                    if belt {
                        b.belt_raw.push(p);
                    } else {
                        b.floor_raw.push(p);
                    }
                }
            }
        }
        self.finish(start)
    }

    /// Detects the belt in a coloured point cloud (camera frame: the floor normal is turned towards the
    /// origin). Every non-belt point is a floor candidate.
    pub fn detect_cloud(&mut self, cloud: &PointCloud) -> Result<Detection, DetectError> {
        let start = Instant::now();
        let colors = cloud.colors.as_ref().ok_or(DetectError::NoColors)?;
        let b = &mut self.buffers;
        b.belt_raw.clear();
        b.floor_raw.clear();
        for (p, rgb) in cloud.points_m.iter().zip(colors) {
            if self.hsv.contains(*rgb) {
                b.belt_raw.push(*p);
            } else {
                b.floor_raw.push(*p);
            }
        }
        self.finish(start)
    }

    /// Everything after segmentation, on the belt and floor-candidate points in the buffers.
    fn finish(&mut self, start: Instant) -> Result<Detection, DetectError> {
        let mut t = Timings {
            segment_ms: ms(start),
            ..Timings::default()
        };
        let stage = Instant::now();
        let b = &mut self.buffers;
        b.voxels
            .filter_into(&b.belt_raw, self.params.leaf_m, &mut b.belt)?;
        b.voxels
            .filter_into(&b.floor_raw, 2.0 * self.params.leaf_m, &mut b.floor)?;
        let (belt, other) = (&b.belt, &b.floor);
        t.voxel_ms = ms(stage);
        if belt.len() < self.params.min_belt_points {
            return Err(DetectError::NoBelt {
                found: belt.len(),
                needed: self.params.min_belt_points,
            });
        }
        let stage = Instant::now();
        let floor = fit_floor(other, &self.params.ransac, &Point3::origin())?;
        t.floor_ms = ms(stage);

        let stage = Instant::now();
        let warm = self.tracking && self.previous.is_some();
        let (initial, sigma2_init) = match (&self.previous, self.tracking) {
            (Some((prev, prev_s2)), true) => {
                (prev.clone(), Some(warm_sigma2(prev, belt, *prev_s2)))
            }
            _ => (self.model.init_pca(belt)?, None),
        };
        t.init_ms = ms(stage);
        let stage = Instant::now();
        let cpd_params = CpdParams {
            sigma2_init_m2: sigma2_init,
            ..self.params.cpd
        };
        let reg = b.cpd.register(&initial, belt, &self.kernel, &cpd_params)?;
        t.cpd_ms = ms(stage);

        let stage = Instant::now();
        let surface = surface_grid(&self.model, &reg.points);
        let analysis = analyse(
            &self.model,
            &reg.points,
            &surface,
            &floor,
            &self.params.grasp,
        );
        t.grasp_ms = ms(stage);
        t.total_ms = ms(start);
        self.previous = Some((reg.points.clone(), reg.sigma2_m2));
        Ok(Detection {
            nodes_camera: reg.points,
            surface_camera: surface,
            floor_camera: floor,
            analysis,
            belt_points_camera: belt.clone(),
            floor_points: other.len(),
            cpd_iterations: reg.iterations,
            cpd_sigma2_m2: reg.sigma2_m2,
            cpd_converged: reg.converged,
            warm_started: warm,
            timings: t,
        })
    }
}

/// Starting sigma^2 of a warm start: the larger of the previous frame's final sigma^2 and the mean
/// squared distance from each new belt point to its closest model node, over D = 3.
fn warm_sigma2(model: &[Point3<f64>], belt: &[Point3<f64>], previous_m2: f64) -> f64 {
    let mean_closest: f64 = belt
        .iter()
        .map(|x| {
            model
                .iter()
                .map(|y| (x - y).norm_squared())
                .fold(f64::INFINITY, f64::min)
        })
        .sum::<f64>()
        / belt.len() as f64;
    previous_m2.max(mean_closest / 3.0)
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}
