//! `cell belt scrape`'s station driver against the software wrist board on an in-memory bus, in real
//! time: the force is regulated to 20 N, the wrench telemetry arrives at 100 Hz, and the separation
//! the host judges from the F/T signals alone matches the simulator's ground truth.

use cell::link::Link;
use cell::station::wrist::{self, ScrapeOptions, ScrapePlan};
use cell_physics::scrape_station::ScrapeArc;
use cell_protocol::id::NodeId;
use cell_sim::boards::runner::{run_realtime, SimBoard};
use cell_sim::boards::wrist::{WristSimBoard, WristStationParams};
use cell_transport::memory::MemoryBus;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// A writer the test reads back.
#[derive(Clone, Default)]
struct Shared(Arc<Mutex<Vec<u8>>>);

impl Write for Shared {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn the_host_and_the_simulator_agree_on_the_sensor_orientation_along_the_arc() {
    for deg in [-10.0f64, 0.0, 15.0, 30.0, 45.0, 70.0] {
        let host = wrist::orientation_world_sensor(deg.to_radians()).map(f64::from);
        let back = ScrapeArc::theta_of(&host).expect("a scraping orientation");
        assert!((back - deg.to_radians()).abs() < 1e-4, "{deg}: {back}");
        let sim = ScrapeArc::orientation(deg.to_radians()).coords;
        let d = (host[0] - sim.w).abs()
            + (host[1] - sim.x).abs()
            + (host[2] - sim.y).abs()
            + (host[3] - sim.z).abs();
        assert!(d < 1e-6, "{deg}: {host:?} vs {sim:?}");
    }
}

#[test]
fn a_20_n_scrape_over_the_bus_regulates_and_the_host_sees_the_layer_come_off() {
    let hub = MemoryBus::new();
    let mut board_port = hub.port();
    let node = NodeId::new(wrist::DEFAULT_NODE).unwrap();
    let truth = Shared::default();
    let mut board = WristSimBoard::new(node, NodeId::HOST, WristStationParams::seeded(3)).unwrap();
    board.log_truth_to(Box::new(truth.clone())).unwrap();
    let mut boards: Vec<Box<dyn SimBoard>> = vec![Box::new(board)];
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let runner =
        std::thread::spawn(move || run_realtime(&mut boards, &mut board_port, &s, false).unwrap());
    let mut link = Link::with_bus(Box::new(hub.port()), NodeId::HOST, "mem").unwrap();
    let opts = ScrapeOptions {
        node,
        plan: ScrapePlan::default(),
        simulated: true,
    };
    let out = wrist::scrape(&mut link, &opts, &mut |l| eprintln!("{l}")).unwrap();
    drop(link);
    stop.store(true, Ordering::SeqCst);
    let stats = runner.join().unwrap();
    let r = out.regulation;
    eprintln!(
        "{r:?}\n{:?}\nlate ticks {}",
        out.separation, stats.late_ticks
    );
    assert!(out.completed, "{:?} {:?}", out.failure, out.alarms);
    // The figures of the lockstep run (tests/scrape.rs in cell-sim), now through the real-time bus.
    assert!((r.scrape_mean_n - 20.0).abs() < 0.5, "{r:?}");
    assert!(r.scrape_rms_n < 0.8, "{r:?}");
    assert!(r.settling_s.is_some_and(|s| s > 4.0 && s < 9.0), "{r:?}");
    assert!(r.overshoot_pct > 20.0 && r.overshoot_pct < 50.0, "{r:?}");
    // 100 Hz wrench telemetry for the 7 s of the scrape.
    assert!((680..=710).contains(&r.scrape_samples), "{r:?}");
    // About 500 Hz displacement.
    let span = out.displacement.last().unwrap().t_s - out.displacement[0].t_s;
    let rate = out.displacement.len() as f64 / span;
    assert!(rate > 450.0, "{rate} Hz");
    // The host's estimate and the simulator's truth.
    let csv = String::from_utf8(truth.0.lock().unwrap().clone()).unwrap();
    let path = std::env::temp_dir().join(format!("cell-scrape-truth-{}.csv", std::process::id()));
    std::fs::write(&path, csv).unwrap();
    let t = wrist::read_truth(&path).unwrap();
    assert!(t.separated && t.slid_m > 0.28, "{t:?}");
    assert!(out.separation.separated, "{:?}", out.separation);
}
