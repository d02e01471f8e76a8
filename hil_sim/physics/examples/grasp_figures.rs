//! Prints the open-loop grasp figures across the paper's object range (5.6 to 108 mm):
//! `cargo run --release -p cell-physics --example grasp_figures`.
//!
//! Free reach with the left motor holding 2 N and the right cable at 30 mm/s; the contact threshold is
//! the free reach's largest 20 ms mean current + 15 mA; then the paper's sequence (tests/common).

#[path = "../tests/common/mod.rs"]
mod common;

use cell_physics::spirob_station::{
    fixed_object, object_on_reach_m, record_free_reach, SpirobStation, StationParams,
};
use spirob_design::Side;

fn main() {
    let params = StationParams::default();
    let reach = record_free_reach(params, common::HOLD_N, common::SPEED_M_S, 2.5).expect("reach");
    let means: Vec<f64> = (400..2400)
        .map(|k| common::trailing_mean(&reach.right_current_a[..=k], 20))
        .collect();
    let (lo, hi) = means
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &m| (a.min(m), b.max(m)));
    let free_max = common::free_reach_max_a(&reach);
    println!(
        "free reach: 20 ms mean right current {lo:.4}..{hi:.4} A (0.4-2.4 s), max {free_max:.4} A"
    );
    println!("diameter  centre (mm)   touch  >0.5N  detect  | end: units touching, normal force, right tension");
    for d in [0.0056, 0.015, 0.03, 0.06, 0.108] {
        let c = object_on_reach_m(&reach, d);
        let mut st = SpirobStation::new(params, vec![fixed_object(d, 0.1, c)]).expect("station");
        st.set_packed_left(common::HOLD_N, 0.5).expect("pack");
        let g = common::grasp_sequence(&mut st, free_max + 0.015, 0.5, 4500);
        let o = &st.objects()[0];
        let ms = |v: Option<usize>| v.map_or("-".to_string(), |v| format!("{v}"));
        println!(
            "{:6.1} mm  [{:4.0},{:4.0}]  {:>5}  {:>5}  {:>6}  | {:?}, {:.1} N, {:.1} N",
            d * 1e3,
            c[0] * 1e3,
            c[1] * 1e3,
            ms(g.first_contact_ms),
            ms(g.firm_contact_ms),
            ms(g.detected_ms),
            o.touching_units,
            o.contact_normal_n,
            st.cable(Side::Right).tension_n
        );
    }
}
