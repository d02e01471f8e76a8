//! The F/T chain end to end: the physics' six-gauge sensor (structure, inverse calibration, noise,
//! bias, drift) read by the firmware's pipeline (calibration matrix `w = C n`, tare, low-pass)
//! recovers a known wrench within the noise the sensor makes.

use cell_firmware::wrist::ft::{calibrate, Calibration, FtPipeline, Plausibility};
use cell_physics::ft_sensor::{FtSensor, FtSensorParams};

const N: usize = 4000;

fn sensor(drift: f64) -> FtSensor {
    FtSensor::new(FtSensorParams {
        drift_counts_per_sqrt_s: drift,
        seed: 42,
        ..FtSensorParams::default()
    })
    .unwrap()
}

fn calibration(s: &FtSensor) -> Calibration {
    Calibration {
        counts_to_wrench: s.calibration_f32(),
        full_scale_counts: s.params().full_scale_counts,
    }
}

#[test]
fn single_samples_scatter_by_the_predicted_noise_around_the_wrench_plus_bias() {
    let mut s = sensor(0.0);
    let c = calibration(&s);
    let sigma = s.wrench_noise_std();
    let bias_counts = s.bias_counts();
    let bias_counts = bias_counts
        .iter()
        .map(|b| b.round() as i32)
        .collect::<Vec<_>>();
    let bias = calibrate(&c.counts_to_wrench, &bias_counts.try_into().unwrap());
    let w = [3.0, -12.0, 20.0, 0.4, -0.25, 0.1];
    let mut sum = [0.0f64; 6];
    let mut sq = [0.0f64; 6];
    for _ in 0..N {
        let got = calibrate(&c.counts_to_wrench, &s.read(&w, 1e-3).unwrap());
        for i in 0..6 {
            let e = f64::from(got[i] - bias[i]) - w[i];
            sum[i] += e;
            sq[i] += e * e;
        }
    }
    for i in 0..6 {
        let mean = sum[i] / N as f64;
        let std = (sq[i] / N as f64 - mean * mean).sqrt();
        // The mean error within 4 standard errors (plus f32 rounding); the scatter as predicted by
        // sigma_n sqrt(diag(C C^T)) within 8 %.
        assert!(
            mean.abs() < 4.0 * sigma[i] / (N as f64).sqrt() + 1e-4,
            "axis {i}: mean error {mean} vs sigma {}",
            sigma[i]
        );
        assert!(
            (std / sigma[i] - 1.0).abs() < 0.08,
            "axis {i}: scatter {std} vs predicted {}",
            sigma[i]
        );
    }
}

#[test]
fn tared_and_filtered_the_pipeline_reads_the_wrench_within_its_filtered_noise() {
    let mut s = sensor(FtSensorParams::default().drift_counts_per_sqrt_s);
    let mut p = FtPipeline::new(
        calibration(&s),
        Plausibility {
            saturation_counts: s.params().full_scale_counts,
            saturation_samples: 1,
            stuck_samples: 50,
            converter_samples: 5,
        },
        20.0,
        1e-3,
    );
    let sigma = s.wrench_noise_std();
    // Tare over 100 ms without load.
    p.start_tare(100);
    for _ in 0..300 {
        p.update(Ok(s.read(&[0.0; 6], 1e-3).unwrap())).unwrap();
    }
    assert!(p.tared());
    // Untared the bias alone would read some 0.5 N.
    let b = s.bias_counts();
    let raw_bias: [i32; 6] = std::array::from_fn(|i| b[i].round() as i32);
    let bias_n = calibrate(&calibration(&s).counts_to_wrench, &raw_bias);
    assert!(bias_n[..3].iter().any(|f| f.abs() > 0.3), "{bias_n:?}");
    let w = [3.0, -12.0, 20.0, 0.4, -0.25, 0.1];
    let mut worst = [0.0f64; 6];
    for k in 0..1000 {
        let got = p.update(Ok(s.read(&w, 1e-3).unwrap())).unwrap();
        if k >= 200 {
            for i in 0..6 {
                worst[i] = worst[i].max((f64::from(got[i]) - w[i]).abs());
            }
        }
    }
    // A first-order 20 Hz low-pass at 1 kHz passes a fraction sqrt(a / (2 - a)), a = 1 - e^(-2 pi 20
    // dt) = 0.118, of white noise: 0.25 sigma. Within 5 of those, plus 1 s of bias drift (80
    // counts / sqrt(s) through C), plus the tare's own noise.
    for i in 0..6 {
        let filtered = 0.25 * sigma[i];
        let drift = sigma[i] / s.params().noise_counts * 80.0 * 1.2;
        let tare = sigma[i] / 10.0;
        let bound = 5.0 * filtered + 3.0 * drift + 3.0 * tare;
        eprintln!(
            "axis {i}: worst {:.4}, bound {bound:.4}, sigma {:.4}",
            worst[i], sigma[i]
        );
        assert!(
            worst[i] < bound,
            "axis {i}: worst error {} > {bound} (sigma {})",
            worst[i],
            sigma[i]
        );
    }
}
