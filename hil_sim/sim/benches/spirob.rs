//! The SpiRob station's figures, measured with the firmware in the loop (lockstep simulated time):
//! `cargo bench -p cell-sim --bench spirob`.
//!
//! - Detection latency: from the first time the normal force on the object passes 2 N (ground truth)
//!   to the board's contact flag, median and worst over diameters 5.6-108 mm and 4 noise seeds. (The
//!   first touch is often a graze of 0.1-0.3 N while the body sweeps past the object; the motor
//!   current cannot tell that from the free reach, so the latency is counted from a force the
//!   current can resolve; the graze-to-detection time is printed too.)
//! - Feather: drag onset (0.5 N on the tip) to detection.
//! - Time to grasp: AutoGrasp command to Holding.
//! - The firmware control step (`SpirobController::tick`, the whole 1 kHz tick: faults, strategy,
//!   both motor loops, the command frame, telemetry) on this host, next to the 1 ms tick.
use std::time::Instant;

use cell_firmware::io::FrameQueue;
use cell_firmware::spirob::{SpirobConfig, SpirobController};
use cell_protocol::gm6020::{Feedback, MotorId};
use cell_protocol::id::NodeId;
use cell_protocol::msg::{Message, SimCommand, SpirobCommand, SpirobState};
use cell_sim::boards::spirob::Feather;
use cell_sim::scenario::spirob::Lockstep;

fn stats(name: &str, mut v: Vec<f64>, unit: &str, scale: f64) {
    if v.is_empty() {
        println!("{name:<34} no samples");
        return;
    }
    v.sort_by(f64::total_cmp);
    let med = v[v.len() / 2];
    let worst = v[v.len() - 1];
    println!(
        "{name:<34} median {:8.3} {unit}  worst {:8.3} {unit}  best {:8.3} {unit}  ({} runs)",
        med * scale,
        worst * scale,
        v[0] * scale,
        v.len()
    );
}

fn main() -> anyhow::Result<()> {
    let mut latency = Vec::new();
    let mut graze = Vec::new();
    let mut to_grasp = Vec::new();
    let mut feather = Vec::new();
    let mut failures = Vec::new();
    for seed in 1..=4u64 {
        eprintln!("seed {seed}/4");
        let mut c = Lockstep::new(cell_physics::spirob_station::StationParams {
            seed,
            ..Default::default()
        })?;
        c.calibrate()?;
        let path = c.calibration_tip_path_m();
        for d_mm in [5.6, 10.0, 15.0, 30.0, 60.0, 108.0] {
            c.place(d_mm * 1e-3, 0.1, true)?;
            let r = match c.run_command(
                SpirobCommand::AutoGrasp,
                SpirobState::Holding,
                12_000,
                0,
                2.0,
            ) {
                Ok(r) => r,
                Err(e) => {
                    // Reported, then a fresh rig for the next run.
                    failures.push(format!("seed {seed} {d_mm} mm: {e}"));
                    c = Lockstep::new(cell_physics::spirob_station::StationParams {
                        seed: seed + 100,
                        ..Default::default()
                    })?;
                    c.calibrate()?;
                    continue;
                }
            };
            match (
                r.force_level_s,
                r.detected_s,
                r.entered_s(SpirobState::Holding),
            ) {
                (Some(f), Some(d), Some(h)) => {
                    latency.push(d - f);
                    if let Some(t) = r.first_touch_s {
                        graze.push(d - t);
                    }
                    to_grasp.push(h);
                }
                _ => failures.push(format!("seed {seed} {d_mm} mm: {:?}", r.stages)),
            }
            c.command(SpirobCommand::Release)?;
            c.run_until(SpirobState::Packing, 6_000)?;
            c.send(Message::SimControl(SimCommand::ClearObjects))?;
            c.run_ms(200)?;
        }
        for frac in [0.3, 0.5, 0.7] {
            let at = path[((path.len() as f64) * frac) as usize];
            c.board.rig.set_feather(Some(Feather {
                at_m: at,
                radius_m: 0.01,
                force_n: 0.5,
            }));
            c.command(SpirobCommand::RetractOnContact(true))?;
            let n0 = c.samples.len();
            let r = c.run_command(
                SpirobCommand::AutoGrasp,
                SpirobState::Packing,
                8_000,
                0,
                0.0,
            )?;
            let t0 = c.samples[n0].t_s;
            let on = c.samples[n0..]
                .iter()
                .find(|s| s.truth.tip_drag_n > 0.0)
                .map(|s| s.t_s - t0);
            match (on, r.detected_s) {
                (Some(on), Some(d)) => feather.push(d - on),
                _ => failures.push(format!("seed {seed} feather at {frac}: {:?}", r.stages)),
            }
            c.board.rig.set_feather(None);
            c.command(SpirobCommand::RetractOnContact(false))?;
            c.run_ms(300)?;
        }
    }
    println!("SpiRob station, firmware in the loop, default parameters");
    stats("detection latency (from 2 N)", latency, "ms", 1e3);
    stats("detection after first graze", graze, "ms", 1e3);
    stats("feather (0.5 N) latency", feather, "ms", 1e3);
    stats("time to grasp (command->Holding)", to_grasp, "s", 1.0);
    if !failures.is_empty() {
        println!("runs without a grasp / detection: {failures:#?}");
    }

    // The control step alone.
    let mut ctl = SpirobController::new(SpirobConfig {
        node: NodeId::new(10).unwrap_or(NodeId::HOST),
        host: NodeId::HOST,
        left: MotorId::ONE,
        right: MotorId::TWO,
    });
    let mut motor: FrameQueue<8> = FrameQueue::default();
    let mut cell: FrameQueue<64> = FrameQueue::default();
    let mut per_tick = Vec::new();
    let mut now_us = 0u64;
    for _batch in 0..200 {
        let t = Instant::now();
        for _ in 0..1000 {
            now_us += 1000;
            for id in [MotorId::ONE, MotorId::TWO] {
                let fb = Feedback {
                    motor: id,
                    angle: (now_us / 1000 % 8192) as u16,
                    speed_rpm: 30,
                    current_raw: 400,
                    temperature_c: 35,
                };
                ctl.on_motor_frame(&fb.encode(), now_us);
            }
            ctl.tick(now_us, &mut motor, &mut cell);
            while motor.pop().is_some() {}
            while cell.pop().is_some() {}
        }
        per_tick.push(t.elapsed().as_secs_f64() / 1000.0);
    }
    per_tick.sort_by(f64::total_cmp);
    let med = per_tick[per_tick.len() / 2];
    println!(
        "firmware tick on this host (2 feedback frames + tick): median {:.3} us, worst batch {:.3} us = {:.5} of the 1 ms tick",
        med * 1e6,
        per_tick[per_tick.len() - 1] * 1e6,
        med / 1e-3
    );
    Ok(())
}
