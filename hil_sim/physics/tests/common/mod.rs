//! Open-loop drivers for the station tests: a PI speed loop on a motor's current, and the paper's
//! grasp sequence written out step by step (the firmware's state machine lives elsewhere).

#![allow(dead_code)]

use cell_physics::gm6020::Drive;
use cell_physics::spirob_station::{FreeReach, SpeedPi, SpirobStation};
use spirob_design::Side;

/// Holding tension of the left cable while reaching, N, and the right cable's speed, m/s.
pub const HOLD_N: f64 = 2.0;
pub const SPEED_M_S: f64 = 0.03;

/// Mean of the last `n` samples.
pub fn trailing_mean(samples: &[f64], n: usize) -> f64 {
    let tail = &samples[samples.len().saturating_sub(n)..];
    tail.iter().sum::<f64>() / tail.len().max(1) as f64
}

/// Largest 20 ms mean of the right current after the first 0.3 s of a free reach.
pub fn free_reach_max_a(reach: &FreeReach) -> f64 {
    (300..reach.right_current_a.len())
        .map(|k| trailing_mean(&reach.right_current_a[..=k], 20))
        .fold(f64::MIN, f64::max)
}

/// What the grasp sequence saw.
pub struct Grasp {
    pub right_current_a: Vec<f64>,
    pub detected_ms: Option<usize>,
    pub first_contact_ms: Option<usize>,
    /// First time the object's normal force exceeded 0.5 N.
    pub firm_contact_ms: Option<usize>,
}

/// The paper's sequence (Fig. 5), open loop: reach (right cable at constant speed, left holding) until
/// the 20 ms mean right current passes `threshold_a`; wrap (right held still, left current ramped to
/// zero in 0.5 s); grasp (right at constant speed until the current passes `grasp_a`); hold (right
/// held still) until `total_ms`.
pub fn grasp_sequence(
    st: &mut SpirobStation,
    threshold_a: f64,
    grasp_a: f64,
    total_ms: usize,
) -> Grasp {
    let r = st.params().cable.spool_radius_m;
    let hold_a = HOLD_N * r / st.params().motor.torque_constant_nm_per_a;
    let speed = SPEED_M_S / r;
    let mut right = SpeedPi::new(st.params().motor.current_limit_a);
    let (mut stage, mut ramp) = (0, 1.0_f64);
    let mut out = Grasp {
        right_current_a: Vec::new(),
        detected_ms: None,
        first_contact_ms: None,
        firm_contact_ms: None,
    };
    for ms in 0..total_ms {
        let mean = trailing_mean(&out.right_current_a, 20);
        match stage {
            0 if ms > 300 && mean > threshold_a => {
                stage = 1;
                out.detected_ms = Some(ms);
            }
            1 if ramp <= 0.0 => stage = 2,
            2 if mean > grasp_a => stage = 3,
            _ => {}
        }
        if stage == 1 {
            ramp = (ramp - 1e-3 / 0.5).max(0.0);
        }
        let target = if stage == 0 || stage == 2 { speed } else { 0.0 };
        let i_right = right.current_a(target, st.motor(Side::Right).speed_rad_s, 1e-3);
        st.step(
            1e-3,
            [Drive::Current(hold_a * ramp), Drive::Current(i_right)],
        )
        .expect("station step");
        out.right_current_a
            .push(st.motor(Side::Right).current_measured_a);
        if out.first_contact_ms.is_none() && st.objects().iter().any(|o| o.in_contact()) {
            out.first_contact_ms = Some(ms);
        }
        if out.firm_contact_ms.is_none() && st.objects().iter().any(|o| o.contact_normal_n > 0.5) {
            out.firm_contact_ms = Some(ms);
        }
    }
    out
}
