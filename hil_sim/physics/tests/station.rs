//! The SpiRob station driven open loop: packing, the free reach, contact, wrapping, robustness.

mod common;

use approx::assert_relative_eq;
use cell_physics::gm6020::Drive;
use cell_physics::spirob_body::{BodyError, ObjectMount, ObjectSpec};
use cell_physics::spirob_station::{
    fixed_object, object_on_reach_m, record_free_reach, SpeedPi, SpirobStation, StationError,
    StationParams,
};
use common::*;
use spirob_design::geometry::{self, Vec2};
use spirob_design::{DesignParams, Side, SpiralDesign};

#[test]
fn packing_matches_the_design_and_paying_out_uncurls() {
    let params = StationParams::default();
    let design = SpiralDesign::new(params.design).expect("design");
    let mut st = SpirobStation::new(params, Vec::new()).expect("station");
    st.set_packed_left(HOLD_N, 0.5).expect("pack");
    // Packed: every joint at (just past) its left limit; the tip where the design's packed spiral puts it.
    for (q, j) in st.body().joint_angles_rad().iter().zip(&design.joints) {
        assert!(
            *q >= j.limit_rad && *q < j.limit_rad + 0.01,
            "joint {} at {q}",
            j.index
        );
    }
    let tip = design.tip_point_m(&design.packed_left_poses());
    assert!(geometry::norm(geometry::sub(st.tip_position_m(), tip)) < 1e-3);
    assert_relative_eq!(st.cable(Side::Left).tension_n, HOLD_N, max_relative = 1e-6);
    // Pay both cables out (125 mm, more than the 81 mm the left path grows by from packed to straight):
    // they go slack and the elastic layer uncurls the body.
    let mut loops = [SpeedPi::new(3.0), SpeedPi::new(3.0)];
    let pay_out = -0.05 / params.cable.spool_radius_m;
    for _ in 0..2500 {
        let drives = [Side::Left, Side::Right].map(|s| {
            let k = if s == Side::Left { 0 } else { 1 };
            Drive::Current(loops[k].current_a(pay_out, st.motor(s).speed_rad_s, 1e-3))
        });
        st.step(1e-3, drives).expect("step");
    }
    assert_eq!(st.cable(Side::Left).tension_n, 0.0);
    assert_eq!(st.cable(Side::Right).tension_n, 0.0);
    let q = st.body().joint_angles_rad();
    let root_half = &q[q.len() / 2..];
    let mean = root_half.iter().map(|q| q.abs()).sum::<f64>() / root_half.len() as f64;
    assert!(
        mean < 0.1 * design.joints[0].limit_rad,
        "root half still bent by {mean} rad on average"
    );
    assert!(
        st.tip_position_m()[0] > 0.6 * design.straight_length_m(),
        "tip at {:?}",
        st.tip_position_m()
    );
}

#[test]
fn free_reach_current_stays_flat_and_the_body_reaches_out() {
    let reach = record_free_reach(StationParams::default(), HOLD_N, SPEED_M_S, 2.5).expect("reach");
    let means: Vec<f64> = (400..2400)
        .map(|k| trailing_mean(&reach.right_current_a[..=k], 20))
        .collect();
    let (lo, hi) = means
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &m| (a.min(m), b.max(m)));
    // Reaching in free space: the 20 ms mean of the right current stays within a 25 mA band
    // (the joints snap through one after the other at nearly the same tension).
    assert!(
        hi - lo < 0.025,
        "free-reach current band {lo:.4}..{hi:.4} A"
    );
    let start = reach.tip_path_m[0];
    let far = reach
        .tip_path_m
        .iter()
        .map(|p| geometry::norm(geometry::sub(*p, start)))
        .fold(0.0, f64::max);
    assert!(far > 0.15, "tip moved only {far} m");
}

#[test]
fn contact_raises_the_right_current_and_a_30_mm_object_is_wrapped() {
    let params = StationParams::default();
    let reach = record_free_reach(params, HOLD_N, SPEED_M_S, 2.5).expect("reach");
    let free_max = free_reach_max_a(&reach);
    let d = 0.03;
    let centre = object_on_reach_m(&reach, d);
    let mut st = SpirobStation::new(params, vec![fixed_object(d, 0.1, centre)]).expect("station");
    st.set_packed_left(HOLD_N, 0.5).expect("pack");
    let g = grasp_sequence(&mut st, free_max + 0.015, 0.5, 4500);
    let contact = g.first_contact_ms.expect("the reach touches the object");
    let detected = g
        .detected_ms
        .expect("the current rises above the free-reach maximum");
    // No false detection: the rise comes after the contact.
    assert!(
        detected > contact,
        "detected at {detected} ms before contact at {contact} ms"
    );
    // Wrapped and grasped: several units around the object, pressing on it.
    let o = &st.objects()[0];
    assert!(
        o.touching_units.len() >= 2,
        "touching units {:?}",
        o.touching_units
    );
    assert!(
        o.contact_normal_n > 5.0,
        "normal force {} N",
        o.contact_normal_n
    );
    let outlines = st.body().unit_outlines_m();
    let bearing = |u: usize| {
        let c = outlines[u].iter().fold([0.0, 0.0], |a, p| {
            geometry::add(a, geometry::scale(*p, 1.0 / 6.0))
        });
        let v = geometry::sub(c, o.centre_m);
        v[1].atan2(v[0])
    };
    let angles: Vec<f64> = o.touching_units.iter().map(|&u| bearing(u)).collect();
    let spread = angles
        .iter()
        .flat_map(|a| {
            angles
                .iter()
                .map(move |b| spirob_design::design::angle_wrap(a - b).abs())
        })
        .fold(0.0, f64::max);
    assert!(
        spread > std::f64::consts::FRAC_PI_2,
        "contacts span only {} deg",
        spread.to_degrees()
    );
    // Grasping pulls the right cable hard: tens of newtons.
    assert!(st.cable(Side::Right).tension_n > 10.0);
}

#[test]
fn long_runs_and_extreme_inputs_stay_finite() {
    let params = StationParams::default();
    let design = SpiralDesign::new(params.design).expect("design");
    let free = ObjectSpec {
        diameter_m: 0.04,
        mass_kg: 0.05,
        centre_m: [0.5 * design.straight_length_m(), 0.06],
        mount: ObjectMount::Free {
            table_friction: 0.3,
        },
        friction: 0.6,
    };
    let mut st = SpirobStation::new(params, vec![free]).expect("station");
    st.set_packed_left(HOLD_N, 0.5).expect("pack");
    for ms in 0..5000 {
        let drives = match ms {
            0..=2999 => {
                // Full-scale current square waves, out of phase, 2 Hz.
                let s = if (ms / 250) % 2 == 0 { 3.0 } else { -3.0 };
                [Drive::Current(s), Drive::Current(-s)]
            }
            3000..=3999 => [Drive::Voltage(24.0), Drive::Voltage(24.0)],
            _ => [Drive::Voltage(-24.0), Drive::Current(3.0)],
        };
        st.step(1e-3, drives)
            .unwrap_or_else(|e| panic!("step {ms}: {e}"));
        let q = st.body().joint_angles_rad();
        assert!(
            q.iter().all(|v| v.is_finite() && v.abs() < 1.2),
            "joint angles at {ms} ms: {q:?}"
        );
        for side in [Side::Left, Side::Right] {
            let c = st.cable(side);
            assert!(
                c.tension_n.is_finite() && c.tension_n < 2000.0,
                "{side:?} tension {} N at {ms} ms",
                c.tension_n
            );
            assert!(st.motor(side).current_measured_a.is_finite());
        }
        let o = &st.objects()[0];
        assert!(o.centre_m.iter().all(|v| v.is_finite() && v.abs() < 2.0));
    }
}

#[test]
fn free_reach_current_converges_with_the_sub_step() {
    // Linearly implicit Euler is first order: halving the sub-step halves the error of the reaching
    // current's level. Measured: 109.3, 102.4, 99.0 mA at 1, 0.5, 0.25 ms (limit about 95.5 mA).
    let mean = |substep: f64| {
        let body = cell_physics::spirob_body::BodyParams {
            max_substep_s: substep,
            ..Default::default()
        };
        let r = record_free_reach(
            StationParams {
                body,
                ..Default::default()
            },
            HOLD_N,
            SPEED_M_S,
            1.5,
        )
        .expect("reach");
        r.right_current_a[400..].iter().sum::<f64>() / (r.right_current_a.len() - 400) as f64
    };
    let (a, b, c) = (mean(1e-3), mean(5e-4), mean(2.5e-4));
    let ratio = (a - b) / (b - c);
    assert!(
        a > b && b > c && (1.3..3.0).contains(&ratio),
        "levels {a:.4} {b:.4} {c:.4} A, ratio {ratio:.2}"
    );
    // The default step's bias against the extrapolated limit: under 20 mA.
    let limit = c - (b - c);
    assert!(a - limit < 0.02, "1 ms bias {} A", a - limit);
}

#[test]
fn runs_are_deterministic_for_a_seed() {
    let a = record_free_reach(StationParams::default(), HOLD_N, SPEED_M_S, 0.3).expect("reach");
    let b = record_free_reach(StationParams::default(), HOLD_N, SPEED_M_S, 0.3).expect("reach");
    let c = record_free_reach(
        StationParams {
            seed: 9,
            ..Default::default()
        },
        HOLD_N,
        SPEED_M_S,
        0.3,
    )
    .expect("reach");
    assert_eq!(a, b);
    assert_ne!(a.right_current_a, c.right_current_a);
}

#[test]
fn bad_inputs_are_named() {
    let mut st = SpirobStation::new(StationParams::default(), Vec::new()).expect("station");
    assert!(matches!(
        st.step(1e-3, [Drive::Current(f64::NAN), Drive::Current(0.0)]),
        Err(StationError::Motor(_))
    ));
    assert!(matches!(
        st.step(0.0, [Drive::Current(0.0); 2]),
        Err(StationError::Body(BodyError::BadTimeStep { .. }))
    ));
    assert!(matches!(
        st.set_packed_left(-1.0, 0.0),
        Err(StationError::BadParam { .. })
    ));
    let bad_object = ObjectSpec {
        diameter_m: -0.01,
        mass_kg: 0.1,
        centre_m: [0.1, 0.0],
        mount: ObjectMount::Fixed,
        friction: 0.5,
    };
    let e = SpirobStation::new(StationParams::default(), vec![bad_object]).unwrap_err();
    assert!(e.to_string().contains("diameter"), "{e}");
    let three = StationParams {
        design: DesignParams {
            cables: 3,
            ..Default::default()
        },
        ..Default::default()
    };
    assert!(matches!(
        SpirobStation::new(three, Vec::new()),
        Err(StationError::Body(BodyError::NotPlanar { cables: 3 }))
    ));
    let bad_design = StationParams {
        design: DesignParams {
            taper_rad: 0.0,
            ..Default::default()
        },
        ..Default::default()
    };
    assert!(matches!(
        SpirobStation::new(bad_design, Vec::new()),
        Err(StationError::Design(_))
    ));
}

/// Where the object goes for each diameter of the paper's range: clear of the packed body, on the reach.
#[test]
fn object_placement_clears_the_packed_body_across_the_paper_range() {
    let reach = record_free_reach(StationParams::default(), HOLD_N, SPEED_M_S, 2.5).expect("reach");
    for d in [0.0056, 0.015, 0.03, 0.06, 0.108] {
        let c: Vec2 = object_on_reach_m(&reach, d);
        let st = SpirobStation::new(StationParams::default(), vec![fixed_object(d, 0.1, c)])
            .expect("station");
        let mut st = st;
        st.set_packed_left(HOLD_N, 0.5).expect("pack");
        st.step(1e-3, [Drive::Current(0.0); 2]).expect("step");
        assert!(
            !st.objects()[0].in_contact(),
            "a {d} m object at {c:?} touches the packed body"
        );
        assert!(
            geometry::norm(c) < 0.4,
            "a {d} m object placed far away at {c:?}"
        );
    }
}
