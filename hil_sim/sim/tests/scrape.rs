//! The scraping scenario end to end in lockstep: force regulation (settling, overshoot, RMS error
//! during the scrape), the paper's observation (20 N separates the top layer, 10 N does not), and
//! what the board does when the contact vanishes, the force is too large or the host goes silent.

use cell_firmware::wrist::WristMode;
use cell_protocol::msg::FaultCode;
use cell_sim::boards::wrist::WristStationParams;
use cell_sim::scenario::scrape::{Lockstep, Phase, ScrapePlan, ScrapeReport};

fn lockstep(force_n: f64) -> Lockstep {
    let plan = ScrapePlan {
        force_n,
        ..ScrapePlan::default()
    };
    Lockstep::new(WristStationParams::default(), plan).unwrap()
}

fn run(force_n: f64) -> (Lockstep, ScrapeReport) {
    let mut l = lockstep(force_n);
    let r = l.run().unwrap();
    eprintln!("{force_n} N: {r:#?}");
    (l, r)
}

#[test]
fn twenty_newtons_regulate_and_separate_the_layer() {
    let (l, r) = run(20.0);
    assert!(l.faults.is_empty(), "{:?}", l.faults);
    let contact = r.contact_s.unwrap();
    // From 1 cm clear at about F_d / D = 12.5 mm/s after the mass has picked up speed.
    assert!(contact > 1.0 && contact < 3.0, "contact at {contact} s");
    let settling = r.settling_s.unwrap();
    // Measured 7.4 s: in contact the loop has omega_n = sqrt((K + k_c) / M) = 1 rad/s and
    // zeta = D / (2 sqrt(M (K + k_c))) = 0.4, so the 5 % band takes about 3 / (zeta omega_n) = 7.5 s.
    assert!(settling > 4.0 && settling < 8.5, "settling {settling} s");
    // Measured 40 %: the contact is hit at speed with zeta = 0.4 (a step alone would give 25 %).
    assert!(
        r.overshoot_pct > 20.0 && r.overshoot_pct < 45.0,
        "overshoot {} %",
        r.overshoot_pct
    );
    // Measured 0.31 N (sensor noise, the drag of the sliding layer, the arc's acceleration).
    assert!(r.scrape_rms_n < 0.6, "RMS {} N", r.scrape_rms_n);
    assert!((r.scrape_mean_n - 20.0).abs() < 0.5, "{r:?}");
    assert!(r.separated && r.slid_m > 0.28, "{r:?}");
    assert!(r.on_floor, "the end falls once the gripper lets go: {r:?}");
    // The board's wire telemetry carried the regulated force at 100 Hz.
    let during: Vec<_> = l
        .wrench_telemetry
        .iter()
        .filter(|(t, ..)| l.plan.phase(*t) == Phase::Scrape)
        .collect();
    assert!((690..=710).contains(&during.len()), "{}", during.len());
    let mean = during.iter().map(|(_, f, _)| -f64::from(f[2])).sum::<f64>() / during.len() as f64;
    assert!((mean - r.scrape_mean_n).abs() < 0.1);
}

#[test]
fn ten_newtons_do_not_separate_the_layer() {
    let (l, r) = run(10.0);
    assert!(l.faults.is_empty(), "{:?}", l.faults);
    assert!(r.contact_s.is_some());
    assert!((r.scrape_mean_n - 10.0).abs() < 0.5, "{r:?}");
    assert!(!r.separated && !r.on_floor, "{r:?}");
    assert!(r.slid_m < 1e-3, "{r:?}");
    assert!(r.slip_fraction > 0.85, "{r:?}");
}

#[test]
fn a_vanished_contact_runs_the_displacement_to_its_limit_and_the_board_stops() {
    // A host that keeps regulating (it does not watch the force itself).
    let plan = ScrapePlan {
        regulate_s: 60.0,
        ..ScrapePlan::default()
    };
    let mut l = Lockstep::new(WristStationParams::default(), plan).unwrap();
    l.run_ms(8000).unwrap();
    assert!(l.samples.last().unwrap().normal_n > 10.0);
    l.board.rig.set_bobbin(false);
    l.run_ms(25_000).unwrap();
    let (t, f) = l.faults.first().copied().expect("a fault report");
    assert_eq!(
        (f.code, f.index),
        (FaultCode::DisplacementLimit, 2),
        "{f:?}"
    );
    // From 2 cm to the 15 cm limit at about F_d / D = 12.5 mm/s.
    assert!(t > 15.0 && t < 33.0, "{t}");
    assert_eq!(l.board.board.mode(), WristMode::Fault);
    // Then the displacement decays back to the trajectory.
    assert!(l.board.board.displacement()[2].abs() < 0.01);
}

#[test]
fn a_trajectory_inside_the_coil_trips_the_force_limit_and_the_tool_backs_off() {
    let mut l = lockstep(20.0);
    l.run_ms(8000).unwrap();
    // The planned circle suddenly 4 cm inside the coil: 80 N at 2000 N/m.
    l.board.rig.arc_mut().radius_m -= 0.04;
    l.run_ms(1500).unwrap();
    let (_, f) = l.faults.first().copied().expect("a fault report");
    assert_eq!(f.code, FaultCode::ForceLimit, "{f:?}");
    assert!(f.value < -60_000, "{f:?}");
    // The board withdrew its displacement (about 2 cm), so the force is down to what the wrong
    // trajectory alone makes.
    let x = l.board.board.displacement()[2];
    assert!(x.abs() < 0.002, "{x}");
}

#[test]
fn a_silent_host_makes_the_board_let_go() {
    let mut l = lockstep(20.0);
    l.run_ms(12_000).unwrap();
    l.keepalive = false;
    l.run_ms(4000).unwrap();
    assert_eq!(
        l.faults.first().map(|f| f.1.code),
        Some(FaultCode::HostHeartbeatLost)
    );
    let last = l.samples.last().unwrap();
    assert!(
        last.normal_n < 0.5,
        "still pressing with {} N",
        last.normal_n
    );
}
