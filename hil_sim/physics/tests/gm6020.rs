//! The GM6020 model against its datasheet figures and its own equations.

use approx::assert_relative_eq;
use cell_physics::gm6020::{Drive, Gm6020, Gm6020Params, MotorError};

fn run(m: &mut Gm6020, drive: Drive, load: f64, seconds: f64) {
    for _ in 0..(seconds * 1e3).round() as usize {
        m.step(1e-3, drive, load).expect("step");
    }
}

#[test]
fn no_load_speed_at_24_v_is_near_the_datasheet_320_rpm() {
    let mut m = Gm6020::new(Gm6020Params::default(), 1);
    run(&mut m, Drive::Voltage(24.0), 0.0, 2.0);
    let rpm = m.feedback().speed_rad_s * 60.0 / std::f64::consts::TAU;
    // K_e = K_t = 0.741 gives 309 rpm ideal, 307 rpm with friction: 4 % under DJI's 320 rpm.
    assert!(
        (rpm - 320.0).abs() / 320.0 < 0.05,
        "no-load speed {rpm} rpm"
    );
    // Steady state: the voltage balances R i + K_e w, and K_t i balances the friction.
    let fb = m.feedback();
    let p = m.params();
    assert_relative_eq!(
        24.0,
        p.resistance_ohm * fb.current_a + p.torque_constant_nm_per_a * fb.speed_rad_s,
        max_relative = 1e-6
    );
    assert_relative_eq!(
        p.torque_constant_nm_per_a * fb.current_a,
        p.coulomb_nm + p.viscous_nm_s_per_rad * fb.speed_rad_s,
        max_relative = 1e-4
    );
    // Commands beyond the supply are clamped.
    let mut over = Gm6020::new(Gm6020Params::default(), 1);
    run(&mut over, Drive::Voltage(100.0), 0.0, 2.0);
    assert_relative_eq!(
        over.feedback().speed_rad_s,
        fb.speed_rad_s,
        max_relative = 1e-9
    );
}

#[test]
fn current_loop_settles_with_its_bandwidth() {
    let p = Gm6020Params::default();
    // Lock the rotor with a huge attached inertia: no back-EMF.
    let mut m = Gm6020::new(p, 1).with_attached_inertia(1e9);
    let setpoint = 1.0;
    let hold = 0.0;
    let tau = 1.0 / (std::f64::consts::TAU * p.current_loop_bandwidth_hz);
    // After one closed-loop time constant: 1 - 1/e of the step (first order by pole cancellation).
    m.step(tau, Drive::Current(setpoint), hold).expect("step");
    let i = m.feedback().current_a;
    assert!(
        (i - (1.0 - (-1.0f64).exp())).abs() < 0.08,
        "current after one time constant: {i}"
    );
    m.step(1e-3, Drive::Current(setpoint), hold).expect("step");
    assert_relative_eq!(m.feedback().current_a, setpoint, epsilon = 3e-3);
    m.step(1e-3, Drive::Current(setpoint), hold).expect("step");
    assert_relative_eq!(m.feedback().current_a, setpoint, epsilon = 1e-3);
    // The setpoint is clamped to the current limit.
    run(&mut m, Drive::Current(10.0), 0.0, 0.05);
    assert_relative_eq!(m.feedback().current_a, p.current_limit_a, epsilon = 1e-3);
    // Torque constant: on a free rotor the current accelerates it at (K_t i - friction) / J (the PI
    // loop lags the back-EMF ramp, so use the current it actually reached).
    let mut free = Gm6020::new(p, 1);
    run(&mut free, Drive::Current(0.5), 0.0, 0.01);
    let (w0, i0) = (free.feedback().speed_rad_s, free.feedback().current_a);
    free.step(1e-3, Drive::Current(0.5), 0.0).expect("step");
    let (w1, i1) = (free.feedback().speed_rad_s, free.feedback().current_a);
    let accel = (w1 - w0) / 1e-3;
    let torque = p.torque_constant_nm_per_a * 0.5 * (i0 + i1)
        - p.coulomb_nm
        - p.viscous_nm_s_per_rad * 0.5 * (w0 + w1);
    let expect = torque / free.inertia_kg_m2();
    assert_relative_eq!(accel, expect, max_relative = 0.02);
}

#[test]
fn winding_heats_with_the_thermal_time_constant() {
    // A small capacitance keeps the simulated time short: tau = 3 K/W x 1 J/K = 3 s.
    let p = Gm6020Params {
        thermal_capacitance_j_per_k: 1.0,
        ..Default::default()
    };
    let mut m = Gm6020::new(p, 1);
    let i = 2.0;
    let hold = p.torque_constant_nm_per_a * i + p.coulomb_nm;
    run(&mut m, Drive::Current(i), hold, 3.0);
    let final_rise = p.resistance_ohm * i * i * p.thermal_resistance_k_per_w;
    let rise = m.feedback().temperature_c - p.ambient_c;
    assert_relative_eq!(
        rise,
        final_rise * (1.0 - (-1.0f64).exp()),
        max_relative = 0.01
    );
}

#[test]
fn current_noise_has_its_deviation_and_follows_the_seed() {
    let p = Gm6020Params::default();
    let sample = |seed| {
        let mut m = Gm6020::new(p, seed);
        (0..4000)
            .map(|_| {
                let fb = m.step(1e-3, Drive::Current(0.0), 0.0).expect("step");
                fb.current_measured_a - fb.current_a
            })
            .collect::<Vec<f64>>()
    };
    let a = sample(7);
    let mean = a.iter().sum::<f64>() / a.len() as f64;
    let sd = (a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
    assert_relative_eq!(sd, p.current_noise_a, max_relative = 0.05);
    assert!(mean.abs() < 4.0 * p.current_noise_a / (a.len() as f64).sqrt());
    assert_eq!(a, sample(7));
    assert_ne!(a, sample(8));
}

#[test]
fn angle_is_continuous_and_wrapped() {
    let mut m = Gm6020::new(Gm6020Params::default(), 1);
    m.set_rotor(7.0, 0.0);
    let fb = m.step(1e-3, Drive::Voltage(0.0), 0.0).expect("step");
    assert_relative_eq!(fb.angle_rad, 7.0, epsilon = 1e-9);
    assert_relative_eq!(
        fb.angle_wrapped_rad,
        7.0 - std::f64::consts::TAU,
        epsilon = 1e-9
    );
}

#[test]
fn bad_inputs_are_named() {
    let mut m = Gm6020::new(Gm6020Params::default(), 1);
    assert!(matches!(
        m.step(0.0, Drive::Voltage(1.0), 0.0),
        Err(MotorError::BadTimeStep { .. })
    ));
    assert!(matches!(
        m.step(1e-3, Drive::Current(f64::NAN), 0.0),
        Err(MotorError::BadDrive { .. })
    ));
    assert!(matches!(
        m.step(1e-3, Drive::Voltage(1.0), f64::INFINITY),
        Err(MotorError::BadLoad { .. })
    ));
    let msg = m
        .step(-1.0, Drive::Voltage(1.0), 0.0)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("time step"), "{msg}");
}
