//! The body alone: energy, gravity, cable geometry.

use cell_physics::spirob_body::{BodyParams, CableInput, SpirobBody};
use cell_physics::spool::{CableDrive, CableDriveParams};
use spirob_design::{DesignParams, Side, SpiralDesign};

fn body(params: BodyParams) -> SpirobBody {
    SpirobBody::new(
        SpiralDesign::new(DesignParams::default()).expect("design"),
        params,
        Vec::new(),
    )
    .expect("body")
}

fn slack(b: &SpirobBody) -> ([CableInput; 2], [CableDrive; 2]) {
    let input = |side| CableInput {
        free_length_m: b.cable_path_m(side) + 0.2,
        free_rate_m_s: 0.0,
        routing_length_m: 0.0,
    };
    let drive = CableDrive::new(CableDriveParams::default(), 1.0);
    ([input(Side::Left), input(Side::Right)], [drive, drive])
}

#[test]
fn energy_decays_without_input() {
    for params in [
        BodyParams::default(),
        BodyParams {
            table_friction: 0.0,
            ..Default::default()
        },
    ] {
        let mut b = body(params);
        let n = b.design().joint_count();
        let q: Vec<f64> = b
            .design()
            .joints
            .iter()
            .map(|j| 0.6 * j.limit_rad)
            .collect();
        let qd: Vec<f64> = (0..n)
            .map(|i| if i % 2 == 0 { 2.0 } else { -2.0 })
            .collect();
        b.set_joint_state(&q, &qd).expect("state");
        let (cables, drives) = slack(&b);
        let e0 = b.energy_j(&cables, &drives);
        let mut last = e0;
        for ms in 0..3000 {
            let t = b.step(1e-3, cables, &drives).expect("step");
            assert_eq!(t, [0.0, 0.0]);
            let e = b.energy_j(&cables, &drives);
            assert!(
                e <= last * (1.0 + 1e-9) + 1e-15,
                "energy rose at {ms} ms: {last} -> {e}"
            );
            last = e;
        }
        assert!(last < 0.05 * e0, "energy {last} J of {e0} J left after 3 s");
    }
}

#[test]
fn in_plane_gravity_bends_the_body_down() {
    let mut b = body(BodyParams {
        gravity_m_s2: [0.0, -9.81],
        table_friction: 0.0,
        ..Default::default()
    });
    let (cables, drives) = slack(&b);
    for _ in 0..1500 {
        b.step(1e-3, cables, &drives).expect("step");
    }
    let tip = b.tip_position_m();
    assert!(tip[1] < -0.02, "tip at {tip:?}");
    // It settles: the joints come to rest.
    assert!(b.joint_speeds_rad_s().iter().all(|w| w.abs() < 0.5));
}

#[test]
fn cable_path_shortens_on_its_own_side() {
    let mut b = body(BodyParams::default());
    let straight = [b.cable_path_m(Side::Left), b.cable_path_m(Side::Right)];
    let q = b.design().packed_left_angles();
    b.set_joint_state(&q, &vec![0.0; q.len()]).expect("state");
    // Packed left: the left cable's gaps are closed, the right cable's wide open.
    assert!(b.cable_path_m(Side::Left) < straight[0]);
    assert!(b.cable_path_m(Side::Right) > straight[1]);
    let closed: f64 = b.design().units.iter().map(|u| u.cable_run_m()).sum();
    assert!((b.cable_path_m(Side::Left) - closed).abs() < 1e-12);
}
