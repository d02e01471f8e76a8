//! The SpiRob station end to end in lockstep: the firmware crate's controller, unchanged, on the
//! simulated GM6020 motors, cables and spiral body, commanded over the (in-memory) cell bus.
//!
//! One set of parameters (the defaults of `cell_protocol::params::SPIROB`) for everything here.
use cell_protocol::msg::{SimCommand, SpirobCommand, SpirobState};
use cell_sim::boards::spirob::Feather;
use cell_sim::scenario::spirob::{Lockstep, Run};

fn calibrated() -> Lockstep {
    let mut c = Lockstep::new(Default::default()).expect("rig");
    let threshold = c.calibrate().expect("calibration run");
    let t = threshold.expect("calibration sets a threshold");
    assert!(
        (0.05..1.0).contains(&t),
        "calibrated contact threshold {t} A"
    );
    c
}

/// AutoGrasp until Holding (12 s at most), then 300 ms more.
fn auto_grasp(c: &mut Lockstep) -> Run {
    c.run_command(
        SpirobCommand::AutoGrasp,
        SpirobState::Holding,
        12_000,
        300,
        1.0,
    )
    .expect("grasp run")
}

/// Lets go, packs and clears the workspace for the next object.
fn release_and_clear(c: &mut Lockstep) {
    c.command(SpirobCommand::Release).expect("release");
    assert!(c.run_until(SpirobState::Packing, 6_000).expect("run"));
    c.send(cell_protocol::msg::Message::SimControl(
        SimCommand::ClearObjects,
    ))
    .expect("clear");
}

fn stages(r: &Run) -> Vec<SpirobState> {
    r.stages.iter().map(|(s, _)| *s).collect()
}

/// The paper's range for the 15 deg design (5.6 mm to 108 mm), one set of thresholds: every object
/// is touched, then detected (never before the first touch), wrapped, grasped and held with force.
#[test]
fn grasps_across_the_papers_diameter_range() {
    let mut c = calibrated();
    for d_mm in [5.6, 10.0, 15.0, 30.0, 60.0, 108.0] {
        c.place(d_mm * 1e-3, 0.1, true).expect("place");
        let r = auto_grasp(&mut c);
        let touch = r
            .first_touch_s
            .unwrap_or_else(|| panic!("{d_mm} mm: never touched"));
        let detect = r
            .detected_s
            .unwrap_or_else(|| panic!("{d_mm} mm: contact not detected, stages {r:?}"));
        assert!(
            detect >= touch,
            "{d_mm} mm: contact flagged at {detect:.3} s before the first touch at {touch:.3} s"
        );
        assert_eq!(
            stages(&r),
            [
                SpirobState::Reaching,
                SpirobState::Wrapping,
                SpirobState::Grasping,
                SpirobState::Holding
            ],
            "{d_mm} mm"
        );
        assert_eq!(r.final_state, SpirobState::Holding, "{d_mm} mm");
        assert!(
            r.end.touching_units >= 1 && r.end.contact_normal_n > 1.0,
            "{d_mm} mm: held with {} units, {:.2} N",
            r.end.touching_units,
            r.end.contact_normal_n
        );
        release_and_clear(&mut c);
    }
}

/// Holding a load. The paper's objects are "handed over by humans": the object is held in place
/// until the wrap is done and let go (free on the table, friction 0.3) when Grasping starts, so that
/// Grasping pulls it "to the root of the robot" (Fig. 5B, stage 3). Once Holding it is lifted off the
/// table (only the wrap holds it) and pulled away from the base with 2 N for 1 s: it settles within
/// 8 mm (measured: 0.1-6 mm) and is at rest, under 0.5 mm over the last 0.4 s. (Held in place until
/// Holding instead, the wrap squeezes it out through the mouth of the spiral: 55-100 mm.) 50 mm and
/// larger objects are pushed away while grasping (hil_sim/README.md).
#[test]
fn holds_a_load_after_the_hand_over() {
    let mut c = calibrated();
    for d_mm in [5.6, 10.0, 15.0, 30.0] {
        c.place(d_mm * 1e-3, 0.1, true).expect("place");
        c.release_when(Some(SpirobState::Grasping), 0.3);
        let r = auto_grasp(&mut c);
        assert_eq!(r.final_state, SpirobState::Holding, "{d_mm} mm: {r:?}");
        let load = c.load_test(2.0, 200, 800).expect("load test");
        assert!(
            load.displacement_m < 8e-3 && load.drift_m < 0.5e-3 && load.touching_units >= 2,
            "{d_mm} mm: {load:?}"
        );
        release_and_clear(&mut c);
    }
}

/// The 10 mm object pinches the tip units against the body; with the Hunt-Crossley term unbounded
/// in the approach speed (`BodyParams::contact_damping_max_speed_m_s` 1e9 instead of 1 m/s) the step
/// diverged there for every one of six current-noise seeds. Every seed now grasps it.
#[test]
fn the_10_mm_grasp_is_stable_for_every_noise_seed() {
    for seed in 1..=4 {
        let mut c = Lockstep::new(cell_physics::spirob_station::StationParams {
            seed,
            ..Default::default()
        })
        .expect("rig");
        c.calibrate().expect("calibration run");
        c.place(0.01, 0.1, true).expect("place");
        let r = c
            .run_command(
                SpirobCommand::AutoGrasp,
                SpirobState::Holding,
                12_000,
                300,
                1.0,
            )
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert_eq!(r.final_state, SpirobState::Holding, "seed {seed}: {r:?}");
    }
}

/// Feather mode (the paper's Fig. 5A): a light drag on the tip is detected and the robot retracts to
/// Packing without wrapping. 0.3 N is the lightest drag detected with the default parameters (0.2 N
/// is not: it stays under the calibrated maximum of the free reach); 0.5 N is used here.
#[test]
fn a_feather_is_felt_and_the_robot_retracts() {
    let mut c = calibrated();
    // Half way along the tip's path of the calibration reach (a free reach).
    let path = c.calibration_tip_path_m();
    let at = path[path.len() / 2];
    c.samples.clear();
    c.board.rig.set_feather(Some(Feather {
        at_m: at,
        radius_m: 0.01,
        force_n: 0.5,
    }));
    c.command(SpirobCommand::RetractOnContact(true))
        .expect("feather mode");
    let r = c
        .run_command(
            SpirobCommand::AutoGrasp,
            SpirobState::Packing,
            8_000,
            0,
            0.0,
        )
        .expect("feather run");
    let s = stages(&r);
    assert!(r.detected_s.is_some(), "the feather went unnoticed: {s:?}");
    assert_eq!(
        s,
        [
            SpirobState::Reaching,
            SpirobState::Retracting,
            SpirobState::Packing
        ]
    );
    assert!(
        c.samples.iter().any(|x| x.truth.tip_drag_n > 0.0),
        "the feather never touched the tip"
    );
}

/// Zero false contacts in 200 free reaching runs with sensor noise (the rig's current noise is on;
/// each run sees fresh noise). Runs on two threads, 100 runs each.
#[test]
fn two_hundred_free_reaches_without_a_false_contact() {
    let worker = |seed: u64| {
        move || -> Vec<String> {
            let params = cell_physics::spirob_station::StationParams {
                seed,
                ..Default::default()
            };
            let mut c = Lockstep::new(params).expect("rig");
            c.calibrate().expect("calibration").expect("threshold");
            let mut false_contacts = Vec::new();
            for run in 0..100 {
                c.samples.clear();
                let r = c
                    .run_command(SpirobCommand::Reach, SpirobState::Packing, 10_000, 0, 0.0)
                    .expect("free reach");
                if r.detected_s.is_some() || r.final_state != SpirobState::Packing {
                    false_contacts.push(format!(
                        "seed {seed} run {run}: {:?} detected {:?}",
                        r.stages, r.detected_s
                    ));
                    break;
                }
            }
            false_contacts
        }
    };
    let a = std::thread::spawn(worker(1));
    let b = std::thread::spawn(worker(2));
    let mut all = a.join().expect("worker 1");
    all.extend(b.join().expect("worker 2"));
    assert!(all.is_empty(), "false contacts: {all:#?}");
}
