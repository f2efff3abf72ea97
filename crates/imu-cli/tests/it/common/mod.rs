//! Helpers shared by the crate-level tests.

/// The fits of a `calibrate --json` report (docs/json.md): the one fit, or an array of
/// several, each with the report's run-level warnings after its own; other JSON as it is.
pub fn fits(mut report: serde_json::Value) -> serde_json::Value {
    let Some(fits) = report
        .get_mut("fits")
        .and_then(|f| f.as_array_mut())
        .map(std::mem::take)
    else {
        return report;
    };
    let run = report["warnings"].as_array().cloned().unwrap_or_default();
    let mut fits: Vec<serde_json::Value> = fits
        .into_iter()
        .map(|mut f| {
            let mut w = f["warnings"].as_array().cloned().unwrap_or_default();
            w.extend(run.iter().cloned());
            f["warnings"] = w.into();
            f
        })
        .collect();
    if fits.len() == 1 {
        fits.remove(0)
    } else {
        serde_json::Value::Array(fits)
    }
}

/// A seeded source of standard normal numbers (the sum of twelve uniforms less six: mean 0,
/// variance 1), reproducible without a random-number crate.
pub fn normal_source(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        (0..12)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            })
            .sum::<f64>()
            - 6.0
    }
}

/// A still log as `allan` takes it: 60 s at 100 Hz of `t,ax,ay,az,gx,gy,gz` in SI, the
/// device flat (gravity on z), white noise of 0.01 m/s^2 and 1e-3 rad/s per sample.
pub fn write_still_log(path: &std::path::Path) {
    let mut normal = normal_source(5);
    let mut text = String::from("t,ax,ay,az,gx,gy,gz\n");
    for i in 0..6_000 {
        text += &format!(
            "{:.2},{:.5},{:.5},{:.5},{:.6},{:.6},{:.6}\n",
            i as f64 * 0.01,
            0.05 + 0.01 * normal(),
            -0.02 + 0.01 * normal(),
            9.81 + 0.01 * normal(),
            1e-3 * normal(),
            1e-3 * normal(),
            1e-3 * normal(),
        );
    }
    std::fs::write(path, text).unwrap();
}

/// Runs the binary with `args` in `dir`.
pub fn run_in(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_imu-calib"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// A run's standard error as text.
pub fn stderr_of(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
