//! Firmware in the loop: the `qemu-m4` SpiRob image, run by QEMU and bridged to the simulated station,
//! calibrates, detects contact and grasps an object, commanded by the host (`cell`'s station driver)
//! over the virtual bus; the software board runs the same scenario and both must do the same. The
//! image's control-step cost (instructions per tick, exact under `-icount shift=0`) is checked against
//! 10 % of a 1 ms tick at 180 MHz.
//!
//! Needs `qemu-system-arm` and the image (`cargo xtask images --board qemu-m4`), so it is ignored in the
//! plain `cargo test`; the test command runs it after building the images:
//!
//! ```sh
//! cargo test -p cell-sim --test qemu_spirob -- --ignored --nocapture
//! ```
//!
//! `CELL_QEMU_SPIROB_ELF` overrides the image path.

use cell::link::Link;
use cell::station::spirob::{grasp, GraspOptions, GraspOutcome};
use cell_protocol::id::NodeId;
use cell_protocol::msg::SpirobState;
use cell_sim::boards::runner::{run_realtime, SimBoard};
use cell_sim::boards::spirob::SpirobSimBoard;
use cell_sim::qemu::{QemuConfig, QemuSpirob};
use cell_sim::vbus::{Config, VirtualBus};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Cycles of one 1 ms control tick at the RoboMaster board's 180 MHz.
const CYCLES_PER_TICK: f64 = 180_000.0;
/// The budget: 10 % of the tick.
const BUDGET: f64 = 0.10;
/// Cycles per instruction assumed to turn QEMU's instruction counts into Cortex-M4 cycles: an upper
/// bound for this code (single-cycle ALU and FPU ops, 2-cycle loads, 2-4-cycle taken branches, 14-cycle
/// VDIV/VSQRT; the flash wait states at 180 MHz are mostly hidden by the ART accelerator).
const CPI_BOUND: f64 = 2.0;

const OBJECT_DIAMETER_M: f64 = 0.03;

fn elf() -> PathBuf {
    std::env::var_os("CELL_QEMU_SPIROB_ELF")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/images/qemu-m4/spirob.elf")
        })
}

/// Why the firmware-in-the-loop run cannot happen here, if it cannot: no QEMU, or no image (the image
/// toolchain is `cargo xtask images`; the test command builds the images before this test).
fn missing_tools(elf: &std::path::Path) -> Option<String> {
    let qemu = std::process::Command::new("qemu-system-arm")
        .arg("--version")
        .output();
    if !qemu.is_ok_and(|o| o.status.success()) {
        return Some(
            "qemu-system-arm is not installed (Debian: apt-get install --no-install-recommends qemu-system-arm)"
                .into(),
        );
    }
    if !elf.is_file() {
        return Some(format!(
            "{} is missing: build it with `cargo xtask images --board qemu-m4` (needs the thumbv7em-none-eabihf toolchain)",
            elf.display()
        ));
    }
    None
}

fn vbus() -> VirtualBus {
    VirtualBus::start(Config {
        addr: SocketAddr::from(([127, 0, 0, 1], 0)),
        ..Config::default()
    })
    .expect("virtual bus")
}

fn options() -> GraspOptions {
    GraspOptions {
        object_diameter_m: Some(OBJECT_DIAMETER_M),
        recalibrate: true,
        timeout: Duration::from_secs(30),
        ..GraspOptions::default()
    }
}

fn run_grasp(url: &str, who: &str) -> GraspOutcome {
    let mut link = Link::open(url).expect("host link");
    let mut say = |l: &str| eprintln!("  [{who}] {l}");
    grasp(&mut link, &options(), &mut say).expect("the grasp ran")
}

fn software_board() -> GraspOutcome {
    let bus = vbus();
    let url = bus.url("cell0");
    let stop = Arc::new(AtomicBool::new(false));
    let (s, u) = (stop.clone(), url.clone());
    let runner = std::thread::spawn(move || {
        let board = SpirobSimBoard::new(
            NodeId::new(10).unwrap(),
            NodeId::HOST,
            Default::default(),
        )
        .expect("software board");
        let mut boards: Vec<Box<dyn SimBoard>> = vec![Box::new(board)];
        let mut b = cell_transport::open(&u).expect("board's bus");
        run_realtime(&mut boards, b.as_mut(), &s, false).expect("runner")
    });
    let out = run_grasp(&url, "software board");
    stop.store(true, Ordering::SeqCst);
    runner.join().expect("runner thread");
    out
}

/// The stages up to the grasp's end (the first Holding): what the board did for the scenario, not
/// what happened in the settling time after it.
fn stages(o: &GraspOutcome) -> Vec<SpirobState> {
    let all: Vec<SpirobState> = o.stages.iter().map(|s| s.state).collect();
    match all.iter().position(|s| *s == SpirobState::Holding) {
        Some(i) => all[..=i].to_vec(),
        None => all,
    }
}

#[test]
#[ignore = "needs qemu-system-arm and target/images/qemu-m4/spirob.elf: run by tools/test-all"]
fn qemu_board_grasps_as_the_software_board_does() {
    let elf = elf();
    if let Some(why) = missing_tools(&elf) {
        eprintln!("SKIPPED qemu_board_grasps_as_the_software_board_does: {why}");
        return;
    }

    let sw = software_board();
    eprintln!(
        "software board: success {} stages {:?} threshold {:.3} A contact {:?} s done {:?} s",
        sw.success,
        stages(&sw),
        sw.contact_threshold_a,
        sw.contact_s,
        sw.done_s
    );

    let bus = vbus();
    let url = bus.url("cell0");
    let mut config = QemuConfig::new(&elf);
    config.echo_console = true;
    let mut qemu = QemuSpirob::start(config, cell_transport::open(&url).expect("bridge's bus"))
        .expect("QEMU board");
    let fil = {
        let mut link = Link::open(&url).expect("host link");
        let mut say = |l: &str| eprintln!("  [QEMU board] {l}");
        match grasp(&mut link, &options(), &mut say) {
            Ok(o) => o,
            Err(e) => panic!(
                "the grasp on the QEMU board did not run: {e:#}\n  bridge {:?}\n  console: {}",
                qemu.stats(),
                qemu.console_tail(10).join(" | ")
            ),
        }
    };
    qemu.check().expect("QEMU and the bridge still running");
    let stats = qemu.stats();
    let cost = qemu.tick_cost();
    let sim_s = qemu.sim_time_s();
    qemu.stop();
    eprintln!(
        "QEMU board: success {} stages {:?} threshold {:.3} A contact {:?} s done {:?} s; {:.3} s simulated, bridge {stats:?}",
        fil.success,
        stages(&fil),
        fil.contact_threshold_a,
        fil.contact_s,
        fil.done_s,
        sim_s
    );

    // The same scenario, the same outcome.
    assert_eq!(stages(&fil), stages(&sw), "stage sequences differ");
    assert_eq!(fil.success, sw.success, "outcomes differ: {:?} vs {:?}", fil.failure, sw.failure);
    assert_eq!(fil.contact_s.is_some(), sw.contact_s.is_some());
    // Calibration: the same free reach, so the same threshold within the noise of where the host's
    // commands fall between ticks.
    let rel = (fil.contact_threshold_a - sw.contact_threshold_a).abs() / sw.contact_threshold_a;
    assert!(
        rel < 0.15,
        "thresholds {:.3} A (QEMU) and {:.3} A (software) differ by {:.0} %",
        fil.contact_threshold_a,
        sw.contact_threshold_a,
        rel * 100.0
    );
    assert_eq!(stats.bad_lines, 0, "the image sent lines that are not SLCAN");
    assert!(stats.motor_commands > 1000, "the rig hardly ran: {stats:?}");

    // The control step's cost on the Cortex-M4.
    let cost = cost.expect("the image printed no tick-cost line");
    let budget_cycles = BUDGET * CYCLES_PER_TICK;
    let worst_cycles = f64::from(cost.max_insn) * CPI_BOUND;
    println!(
        "control tick on the Cortex-M4 (QEMU -icount shift=0, {} ticks): mean {} insn, max {} insn, min {} insn; \
         max x CPI {CPI_BOUND} = {worst_cycles:.0} cycles = {:.1} % of the {CYCLES_PER_TICK:.0} cycles of 1 ms at 180 MHz (budget {:.0} %: {budget_cycles:.0} cycles; ratio to budget {:.2})",
        cost.ticks,
        cost.mean_insn(),
        cost.max_insn,
        cost.min_insn,
        100.0 * worst_cycles / CYCLES_PER_TICK,
        100.0 * BUDGET,
        worst_cycles / budget_cycles
    );
    assert!(cost.ticks > 1000);
    assert!(
        worst_cycles <= budget_cycles,
        "control tick over budget: {worst_cycles:.0} cycles > {budget_cycles:.0}"
    );
}
