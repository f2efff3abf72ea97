//! User story: "I have my own arrays of samples; calibrate them."
//!
//! A simulated phone (accelerometer in g, gyroscope in deg/s, each on its own clock) lies
//! still in 14 attitudes; the samples go in as plain slices with their units declared, and
//! the complete report comes out, with every parameter's std and the correlations.
//!
//! ```sh
//! cargo run -p imu-calibrate --example calibrate_arrays
//! ```

use imu_calibrate::units::DeclaredUnits;
use imu_calibrate::{InputKind, InputUnit, Method, Recording, SensorKind, Settings, calibrate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Your arrays: timestamps in ns and x, y, z per sample. Here: the crate's simulated
    // phone, in g (m/s^2 / 9.80665), and a gyroscope at 200 Hz reading its bias in deg/s
    // with a phone gyroscope's noise (0.1 deg/s per sample).
    let (t_acc, acc_mps2) = imu_calibrate::doc_support::attitudes();
    let acc_g: Vec<[f64; 3]> = acc_mps2.iter().map(|v| v.map(|c| c / 9.80665)).collect();
    let t_gyro: Vec<i64> = (0..(t_acc.len() as i64 * 2))
        .map(|i| i * 5_000_000 + 1_234)
        .collect();
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut noise = move || {
        // A sum of 12 uniforms: close to a standard normal.
        (0..12)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64
            })
            .sum::<f64>()
            - 6.0
    };
    let gyro_dps: Vec<[f64; 3]> = (0..t_gyro.len())
        .map(|_| {
            [
                0.05 + 0.1 * noise(),
                -0.03 + 0.1 * noise(),
                0.02 + 0.1 * noise(),
            ]
        })
        .collect();

    let units = DeclaredUnits::default()
        .with(SensorKind::Accelerometer, InputUnit::StandardGravity)
        .with(SensorKind::Gyroscope, InputUnit::DegreesPerSecond);
    let rec = Recording::from_imu((&t_acc, &acc_g), (&t_gyro, &gyro_dps), units)?;
    println!(
        "{} still poses found; accelerometer read in {}",
        rec.segments(SensorKind::Accelerometer).len(),
        rec.input_unit(SensorKind::Accelerometer)
    );

    // The multi-position method on pose means and on every sample, 9 parameters.
    let mut settings = Settings::new(SensorKind::Accelerometer);
    settings.methods = vec![Method::Mp];
    settings.inputs = vec![InputKind::Mean, InputKind::Raw];
    let report = calibrate(&rec, &settings)?;
    for fit in &report.fits {
        let Some(e) = &fit.estimate else { continue };
        println!(
            "\n{}/{} (sigma0 {:.3}, RMSE {:.2e} {}):",
            fit.method, fit.input, e.sigma0, e.rmse_fit, fit.units
        );
        for ((name, v), (_, s)) in e.parameters.0.iter().zip(&e.std.0) {
            println!("  {name:>4} = {v:>10.6} ± {s:.1e}");
        }
    }
    for w in &report.warnings {
        println!("note: {w}");
    }

    // The gyroscope: its bias (Earth rate is below a phone gyroscope's noise).
    let gyro = calibrate(&rec, &Settings::new(SensorKind::Gyroscope))?;
    let e = gyro
        .best()
        .and_then(|f| f.estimate.as_ref())
        .ok_or("no gyroscope fit")?;
    println!(
        "\ngyroscope bias (rad/s): {:.3e} {:.3e} {:.3e}",
        e.parameters.0[0].1, e.parameters.0[1].1, e.parameters.0[2].1
    );
    // It was declared in deg/s: 0.05 deg/s is 8.7e-4 rad/s.
    assert!((e.parameters.0[0].1 - 0.05_f64.to_radians()).abs() < 1e-4);
    Ok(())
}
