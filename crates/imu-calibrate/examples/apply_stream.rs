//! User story: "Apply a calibration file to my sensor stream as it arrives."
//!
//! Reads a calibration file (any version: here the format-1 file of the fixtures, or the
//! one given) once, then corrects each reading as it comes, without allocating: the
//! corrector holds `M^-1` and `B`. The stream here is lines of `t_ns,x,y,z` on standard
//! input (as a logger's live feed piped in), or a simulated feed without input.
//!
//! ```sh
//! cargo run -p imu-calibrate --example apply_stream [CALIBRATION.json] < feed.csv
//! ```

use std::io::{BufRead, IsTerminal, Write};

use imu_calibrate::SensorKind;
use imu_calibrate::device::DeviceCalibration;
use imu_calibrate::nalgebra::Vector3;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/calibration/v1-accel.json"
        )
        .to_string()
    });
    let device = DeviceCalibration::from_json(&std::fs::read_to_string(&path)?)?;
    let entry = device
        .sensor(SensorKind::Accelerometer)
        .ok_or("the file holds no accelerometer calibration")?;
    // Readings in the unit the calibration was made from (g and deg/s are converted to SI
    // first, as `imu-calib apply` does); another unit would be checked against it.
    let corrector = device.corrector(SensorKind::Accelerometer, None)?;
    eprintln!(
        "correcting {} readings ({} model, from {path}) into {}",
        entry.units_in, entry.model, entry.units_out
    );

    let stdin = std::io::stdin();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let mut n = 0usize;
    let mut correct = |t: i64, raw: Vector3<f64>, out: &mut dyn Write| -> std::io::Result<()> {
        let a = corrector.correct(&raw);
        n += 1;
        writeln!(out, "{t},{},{},{}", a.x, a.y, a.z)
    };
    if stdin.is_terminal() {
        // No feed piped in: a phone lying screen up, as a logger would send it.
        for i in 0..5i64 {
            correct(
                i * 10_000_000,
                Vector3::new(0.07, 0.03, 9.73 + 1e-3 * i as f64),
                &mut out,
            )?;
        }
    } else {
        for line in stdin.lock().lines() {
            let line = line?;
            let f: Vec<&str> = line.split(',').map(str::trim).collect();
            let parsed = (f.len() == 4)
                .then(|| -> Option<(i64, Vector3<f64>)> {
                    Some((
                        f[0].parse().ok()?,
                        Vector3::new(f[1].parse().ok()?, f[2].parse().ok()?, f[3].parse().ok()?),
                    ))
                })
                .flatten();
            // A header or a broken line is skipped, said on stderr, never guessed at.
            match parsed {
                Some((t, v)) if v.iter().all(|c| c.is_finite()) => correct(t, v, &mut out)?,
                _ => eprintln!("skipped: {line}"),
            }
        }
    }
    out.flush()?;
    drop(out);
    eprintln!("{n} readings corrected");
    Ok(())
}
