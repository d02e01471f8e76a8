//! Exploration with the firmware in the loop: parameters by name, calibrate, AutoGrasp per diameter.
//! `cargo run --release -p cell-sim --example spirob_tune -- reach_speed=0.05 d=0.0056,0.03 [at=x,y]`
//! Body and rig: `E=<scale of the elastic modulus>`, `hinge=<hinge length factor>`,
//! `lambda=<Hunt-Crossley damping, s/m>`, `seed=<noise seed>`.
//! Per diameter: first touch, first 1 N, detection (s after the command), the largest contact force
//! before detection, the stages, the held state and a load test (`LOAD`, N; `RELEASE=<table
//! friction>` lets go in Grasping).
use cell_physics::spirob_station::{fixed_object, StationParams};
use cell_protocol::msg::{BoardKind, ParamValue, SpirobCommand, SpirobState};
use cell_protocol::params::{self, ParamRange};
use cell_sim::scenario::spirob::Lockstep;

fn fresh(station: StationParams, ps: &[(String, ParamValue)]) -> anyhow::Result<Lockstep> {
    let mut c = Lockstep::new(station)?;
    for (k, v) in ps {
        let r = c.set_param(k, *v)?;
        anyhow::ensure!(r.is_ok(), "{k}: {r:?}");
    }
    Ok(c)
}

fn main() -> anyhow::Result<()> {
    let mut ds = vec![0.0056, 0.01, 0.02, 0.03, 0.05, 0.08, 0.108];
    let mut at: Option<[f64; 2]> = None;
    let mut ps = Vec::new();
    let mut station = StationParams::default();
    for a in std::env::args().skip(1) {
        let (k, v) = a
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("{a}: want name=value"))?;
        match k {
            "d" => ds = v.split(',').map(|x| x.parse()).collect::<Result<_, _>>()?,
            "E" => station.body.elastic_modulus_pa *= v.parse::<f64>()?,
            "hinge" => station.body.hinge_length_factor = v.parse()?,
            "lambda" => station.body.contact_damping_s_per_m = v.parse()?,
            "seed" => station.seed = v.parse()?,
            "at" => {
                let xy: Vec<f64> = v.split(',').map(|x| x.parse()).collect::<Result<_, _>>()?;
                at = Some([xy[0], xy[1]]);
            }
            _ => {
                let spec = params::find_by_name(BoardKind::SpirobController, k)
                    .ok_or_else(|| anyhow::anyhow!("no param {k}"))?;
                let val = match spec.range {
                    ParamRange::U32 { .. } => ParamValue::U32(v.parse()?),
                    ParamRange::F32 { .. } => ParamValue::F32(v.parse()?),
                    ParamRange::Bool => ParamValue::Bool(v.parse()?),
                };
                ps.push((k.to_string(), val));
            }
        }
    }
    let mut c = fresh(station, &ps)?;
    let thr = c.calibrate()?;
    let s = c
        .samples
        .iter()
        .filter(|s| s.state == SpirobState::Calibrating)
        .count();
    println!("threshold {thr:?} (calibration {s} ms)");
    for d in ds {
        match at {
            Some(p) => {
                c.board
                    .rig
                    .set_object_specs(vec![fixed_object(d, 0.1, p)])?;
                c.command(SpirobCommand::Pack)?;
                c.run_ms(300)?;
            }
            None => c.place(d, 0.1, true)?,
        }
        if let Ok(mu) = std::env::var("RELEASE").unwrap_or_default().parse::<f64>() {
            c.release_when(Some(SpirobState::Grasping), mu);
        }
        let n0 = c.samples.len();
        let r = match c.run_command(
            SpirobCommand::AutoGrasp,
            SpirobState::Holding,
            12000,
            300,
            1.0,
        ) {
            Ok(r) => r,
            Err(e) => {
                let s = c.samples.last().unwrap();
                println!(
                    "{:5.1} mm: {e} in {:?} F {:.1} T {:?}",
                    d * 1e3,
                    s.state,
                    s.truth.contact_normal_n,
                    s.truth.tension_n
                );
                c = fresh(station, &ps)?;
                c.calibrate()?;
                continue;
            }
        };
        let before = c.samples[n0..]
            .iter()
            .take_while(|s| !s.contact)
            .map(|s| s.truth.contact_normal_n)
            .fold(0.0, f64::max);
        let load: f64 = std::env::var("LOAD")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(2.0);
        let lt = if r.final_state == SpirobState::Holding {
            c.load_test(load, 200, 800)
                .map(|l| {
                    format!(
                        "load {load} N: moved {:.1} mm, {} units {:.1} N",
                        l.displacement_m * 1e3,
                        l.touching_units,
                        l.contact_normal_n
                    )
                })
                .unwrap_or_else(|e| format!("{e}"))
        } else {
            String::new()
        };
        let f = |x: Option<f64>| x.map_or("-".into(), |t| format!("{t:.3}"));

        let st: Vec<String> = r
            .stages
            .iter()
            .map(|(s, t)| format!("{s:?}@{t:.2}"))
            .collect();
        println!("{:5.1} mm touch {} >1N {} detect {} (peak {before:.1} N before) | {} | end {:?} units {} normal {:.1} N T {:.1}/{:.1}", d * 1e3, f(r.first_touch_s), f(r.force_level_s), f(r.detected_s), st.join(" "), r.final_state, r.end.touching_units, r.end.contact_normal_n, r.end.tension_n[0], r.end.tension_n[1]);
        println!("        {lt}");
    }
    Ok(())
}
