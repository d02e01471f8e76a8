#[path = "../tests/common/mod.rs"]
mod common;
use cell_physics::spirob_station::*;
use spirob_design::Side;
fn main() {
    let p = StationParams::default();
    let reach = record_free_reach(p, common::HOLD_N, common::SPEED_M_S, 2.5).unwrap();
    let means: Vec<f64> = (400..2400)
        .map(|k| common::trailing_mean(&reach.right_current_a[..=k], 20))
        .collect();
    let (lo, hi) = means
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &m| (a.min(m), b.max(m)));
    let free_max = common::free_reach_max_a(&reach);
    println!("free reach 20ms-mean band {lo:.4}..{hi:.4} A, max {free_max:.4}");
    // Free-reach frames.
    {
        let mut st = SpirobStation::new(p, vec![]).unwrap();
        st.set_packed_left(common::HOLD_N, 0.5).unwrap();
        let mut pi = SpeedPi::new(3.0);
        let hold = common::HOLD_N * 0.012 / 0.741;
        let mut frames = Vec::new();
        for ms in 0..2500 {
            let i = pi.current_a(
                common::SPEED_M_S / 0.012,
                st.motor(Side::Right).speed_rad_s,
                1e-3,
            );
            st.step(
                1e-3,
                [
                    cell_physics::gm6020::Drive::Current(hold),
                    cell_physics::gm6020::Drive::Current(i),
                ],
            )
            .unwrap();
            if ms % 250 == 0 {
                frames.push(st.body().unit_outlines_m());
            }
        }
        svg_frames(&frames, &[], "/tmp/free.svg");
    }
    for d in [0.0056, 0.015, 0.03, 0.06, 0.108] {
        let c = object_on_reach_m(&reach, d);
        let mut st = SpirobStation::new(p, vec![fixed_object(d, 0.1, c)]).unwrap();
        st.set_packed_left(common::HOLD_N, 0.5).unwrap();
        // Find the firm-contact onset by replaying the same deterministic run.
        let mut probe = SpirobStation::new(p, vec![fixed_object(d, 0.1, c)]).unwrap();
        probe.set_packed_left(common::HOLD_N, 0.5).unwrap();
        let mut firm = None;
        let mut pi = SpeedPi::new(3.0);
        let hold = common::HOLD_N * 0.012 / 0.741;
        let mut cur: Vec<f64> = Vec::new();
        for ms in 0..4000 {
            if common::trailing_mean(&cur, 20) > free_max + 0.015 && ms > 300 {
                break;
            }
            let i = pi.current_a(
                common::SPEED_M_S / 0.012,
                probe.motor(Side::Right).speed_rad_s,
                1e-3,
            );
            probe
                .step(
                    1e-3,
                    [
                        cell_physics::gm6020::Drive::Current(hold),
                        cell_physics::gm6020::Drive::Current(i),
                    ],
                )
                .unwrap();
            cur.push(probe.motor(Side::Right).current_measured_a);
            if firm.is_none() && probe.objects()[0].contact_normal_n > 0.5 {
                firm = Some(ms);
            }
        }
        println!("   firm contact (> 0.5 N) at {firm:?} ms");
        let g = common::grasp_sequence(&mut st, free_max + 0.015, 0.5, 4500);
        let peak = g.detected_ms.map(|k| {
            g.right_current_a[k.saturating_sub(20)..(k + 200).min(4500)]
                .iter()
                .cloned()
                .fold(f64::MIN, f64::max)
        });
        let o = &st.objects()[0];
        println!("d {:.1} mm at [{:.0},{:.0}] mm: contact {:?} ms, detected {:?} ms, peak near detection {:?} A, end: units {:?}, normal {:.1} N, TR {:.1} N",
            d * 1e3, c[0] * 1e3, c[1] * 1e3, g.first_contact_ms, g.detected_ms, peak.map(|v| (v * 1e3).round() / 1e3), o.touching_units, o.contact_normal_n, st.cable(Side::Right).tension_n);
    }
}

#[allow(dead_code)]
pub fn svg_frames(frames: &[Vec<[[f64; 2]; 6]>], objects: &[([f64; 2], f64)], path: &str) {
    let mut s = String::from("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"900\" height=\"700\" viewBox=\"-150 -250 450 350\"><rect x=\"-150\" y=\"-250\" width=\"450\" height=\"350\" fill=\"white\"/>\n");
    for (k, f) in frames.iter().enumerate() {
        let hue = 300.0 * k as f64 / frames.len() as f64;
        for o in f {
            s.push_str("<polygon points=\"");
            for p in o {
                s.push_str(&format!("{:.2},{:.2} ", p[0] * 1e3, -p[1] * 1e3));
            }
            s.push_str(&format!(
                "\" fill=\"none\" stroke=\"hsl({hue:.0},80%,40%)\" stroke-width=\"0.4\"/>\n"
            ));
        }
    }
    for (c, r) in objects {
        s.push_str(&format!(
            "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{:.2}\" fill=\"#888\" fill-opacity=\"0.6\"/>\n",
            c[0] * 1e3,
            -c[1] * 1e3,
            r * 1e3
        ));
    }
    s.push_str("<line x1=\"-150\" y1=\"0\" x2=\"300\" y2=\"0\" stroke=\"#ccc\" stroke-width=\"0.3\"/></svg>\n");
    std::fs::write(path, s).unwrap();
}

#[allow(dead_code)]
pub fn frames_of(reach: &FreeReach, every: usize) -> Vec<Vec<[[f64; 2]; 6]>> {
    let _ = (reach, every);
    Vec::new()
}
