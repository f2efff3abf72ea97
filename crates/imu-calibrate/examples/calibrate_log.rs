//! User story: "I recorded my phone with a logger app; calibrate the log and keep the
//! result as one file for the device."
//!
//! Reads the shipped example log (OARS SQLite: needs the `sqlite` feature), calibrates both
//! sensors, and writes one versioned device calibration file that `imu-calib apply` and
//! [`imu_calibrate::device::DeviceCalibration`] read back.
//!
//! ```sh
//! cargo run -p imu-calibrate --features sqlite --example calibrate_log [LOG] [OUT.json]
//! ```

use imu_calibrate::device::{DeviceCalibration, SensorEntry};
use imu_calibrate::{ReadSettings, Recording, SensorKind, Settings, calibrate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let log = args.next().unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/example.sqlite").to_string()
    });
    let dir = tempfile::tempdir()?;
    let out = args
        .next()
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| dir.path().join("device.json"));

    let rec = Recording::read(&log, &ReadSettings::default())?;
    println!(
        "{log}: {} streams, {} still poses, {} stretches excluded",
        rec.log.streams.len(),
        rec.segments(SensorKind::Accelerometer).len(),
        rec.analysis.excluded.len()
    );

    let mut device = DeviceCalibration::new();
    device.device = Some("example phone (simulated)".into());
    for sensor in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
        let report = calibrate(&rec, &Settings::new(sensor))?;
        let fit = report.best().ok_or("no fit ran")?;
        let e = fit.estimate.as_ref().ok_or("no estimate")?;
        println!(
            "{sensor}: {}/{} on {} poses, sigma0 {:.3}, reference {} ({})",
            fit.method,
            fit.input,
            e.poses_used,
            e.sigma0,
            fit.reference_magnitude.unwrap_or(f64::NAN),
            fit.reference_source
        );
        device.set(sensor, SensorEntry::from_fit(fit, &report.recording)?);
    }
    // Never over an existing file: a user's data is not replaced.
    if out.exists() {
        return Err(format!("{} exists already; give another name", out.display()).into());
    }
    std::fs::write(&out, device.to_json())?;
    let back = DeviceCalibration::from_json(&std::fs::read_to_string(&out)?)?;
    assert_eq!(back, device);
    println!(
        "wrote {} (format version {})",
        out.display(),
        back.format_version
    );
    Ok(())
}
