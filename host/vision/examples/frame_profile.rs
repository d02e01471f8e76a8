//! One workload per run, for instruction counts under callgrind (wall time on a shared machine is noisy;
//! callgrind's counts repeat to a few parts in a million). Only the calls to `measured` are counted when
//! run as the README says:
//!
//! ```text
//! cargo build --release -p belt-vision --example frame_profile
//! valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*frame_profile*measured*' \
//!     target/release/examples/frame_profile <cpd|cold|track> <rows> <cols>
//! ```
//!
//! - `cpd`: the Table I workload: kernel build, PCA placement and CPD on the bent scene's N = 394 belt
//!   points (3.9 cm leaf), once.
//! - `cold`: the whole pipeline on the bent scene, one 640 x 480 frame, cold start.
//! - `track`: frames 1..=10 of the bent-occluded sequence (1 cm and 0.5 deg per frame), warm-started; frame 0
//!   (cold) runs outside the count. Divide the count by 10 for a frame.
//!
//! The program prints what it ran, so the count can be matched with the workload.

use belt_vision::cpd::{register, CpdParams, Kernel};
use belt_vision::detect::{DetectParams, Detection, Detector};
use belt_vision::io::RgbdFrame;
use belt_vision::model::GridModel;
use belt_vision::scene::{generate, sequence, Preset};

/// Leaf that gives the bent scene N = 394 belt points, as in the Table I bench.
const LEAF_M: f64 = 0.039;
/// Warm-started frames counted by `track`.
const TRACK_FRAMES: usize = 10;

#[inline(never)]
fn measured<T>(f: impl FnOnce() -> T) -> T {
    f()
}

#[inline(never)]
fn detect(det: &mut Detector, frame: &RgbdFrame) -> Detection {
    det.detect_rgbd(frame).expect("the scene is detectable")
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: frame_profile <cpd|cold|track> <rows> <cols>";
    let [_, mode, rows, cols] = args.as_slice() else {
        return Err(usage.into());
    };
    let (rows, cols): (usize, usize) = (rows.parse()?, cols.parse()?);
    let mut det = Detector::new(DetectParams {
        rows,
        cols,
        leaf_m: LEAF_M,
        ..DetectParams::default()
    })?;
    match mode.as_str() {
        "cpd" => {
            let scene = generate(&Preset::Bent.params(0))?;
            let belt = detect(&mut det, &scene.frame).belt_points_camera;
            let model = GridModel::new(rows, cols, det.params().length_m, det.params().width_m)?;
            let params = CpdParams::default();
            let r = measured(|| -> Result<_, Box<dyn std::error::Error>> {
                let kernel = Kernel::new(&model.rest_points(), params.beta_m, params.solver)?;
                let init = model.init_pca(&belt)?;
                Ok(register(&init, &belt, &kernel, &params)?)
            })?;
            println!(
                "cpd {rows}x{cols}: N = {}, {} iterations",
                belt.len(),
                r.iterations
            );
        }
        "cold" => {
            let scene = generate(&Preset::Bent.params(0))?;
            let d = measured(|| detect(&mut det, &scene.frame));
            println!(
                "cold {rows}x{cols}: N = {}, {} iterations",
                d.belt_points_camera.len(),
                d.cpd_iterations
            );
        }
        "track" => {
            let seq = sequence(
                &Preset::BentOccluded.params(0),
                TRACK_FRAMES + 1,
                0.01,
                0.5f64.to_radians(),
            )?;
            det.tracking = true;
            detect(&mut det, &seq[0].frame);
            let mut iterations = 0;
            for s in &seq[1..] {
                iterations += measured(|| detect(&mut det, &s.frame)).cpd_iterations;
            }
            println!(
                "track {rows}x{cols}: {TRACK_FRAMES} warm frames, {iterations} CPD iterations in all"
            );
        }
        _ => return Err(usage.into()),
    }
    Ok(())
}
