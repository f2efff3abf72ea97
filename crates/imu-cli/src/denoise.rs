//! `imu-calib denoise`: wavelet denoising of a log's inertial streams, or of text columns.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use imu_model::nalgebra::Vector3;
use imu_wavelet::{DenoiseOptions, denoise, denoise_xyz};

use crate::calibrate::WaveletArgs;
use crate::input::LogArgs;

/// Arguments of `denoise`.
#[derive(Args, Debug)]
pub struct DenoiseArgs {
    /// The log (omit with --text).
    pub log: Option<PathBuf>,
    /// Denoise the numeric columns of a comma-separated text file instead.
    #[arg(long, conflicts_with = "log")]
    pub text: Option<PathBuf>,
    /// Output file.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub wavelet: WaveletArgs,
    #[command(flatten)]
    pub read: LogArgs,
}

fn denoise_text(input: &Path, out: &Path, opts: &DenoiseOptions) -> Result<Vec<f64>> {
    if out.exists() {
        bail!(
            "{}: exists already; choose another output or remove it first",
            out.display()
        );
    }
    let text =
        std::fs::read_to_string(input).with_context(|| format!("reading {}", input.display()))?;
    let mut header: Option<&str> = None;
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed: Result<Vec<f64>, _> = fields.iter().map(|f| f.parse::<f64>()).collect();
        match parsed {
            Err(_) if header.is_none() && cols.is_empty() => header = Some(line),
            Err(_) => {
                let (c, f) = fields
                    .iter()
                    .enumerate()
                    .find(|(_, f)| f.parse::<f64>().is_err())
                    .unwrap_or((0, &""));
                bail!(
                    "{}:{}: column {}: `{f}` is not a number",
                    input.display(),
                    i + 1,
                    c + 1
                );
            }
            Ok(v) => {
                if cols.is_empty() {
                    cols = vec![Vec::new(); v.len()];
                }
                if v.len() != cols.len() {
                    bail!(
                        "{}:{}: {} columns, the first data line has {}",
                        input.display(),
                        i + 1,
                        v.len(),
                        cols.len()
                    );
                }
                for (c, x) in cols.iter_mut().zip(v) {
                    c.push(x);
                }
            }
        }
    }
    if cols.is_empty() {
        bail!("{}: no numeric rows", input.display());
    }
    let mut thresholds = Vec::new();
    let mut outcols = Vec::new();
    for (k, c) in cols.iter().enumerate() {
        let (y, r) = denoise(c, opts).with_context(|| format!("column {}", k + 1))?;
        thresholds.push(r.thresholds[0]);
        outcols.push(y);
    }
    let mut s = String::new();
    if let Some(h) = header {
        s.push_str(h);
        s.push('\n');
    }
    for i in 0..outcols[0].len() {
        let row: Vec<String> = outcols.iter().map(|c| format!("{}", c[i])).collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    std::fs::write(out, s).with_context(|| format!("writing {}", out.display()))?;
    Ok(thresholds)
}

/// Runs `denoise`.
pub fn run(args: &DenoiseArgs, quiet: bool) -> Result<()> {
    let opts = args.wavelet.options()?;
    if let Some(t) = &args.text {
        let th = denoise_text(t, &args.out, &opts)?;
        for (i, t) in th.iter().enumerate() {
            println!("column {}: threshold {t}", i + 1);
        }
        return Ok(());
    }
    let Some(path) = &args.log else {
        bail!("give a LOG or --text FILE")
    };
    let log = args.read.read(path, quiet)?;
    let mut updates = Vec::new();
    for sensor in [
        imu_model::SensorKind::Accelerometer,
        imu_model::SensorKind::Gyroscope,
    ] {
        if let Some(s) = log.stream_for(sensor) {
            let (y, reports): (Vec<Vector3<f64>>, _) =
                denoise_xyz(&s.samples, &opts).with_context(|| format!("denoising {}", s.kind))?;
            for (axis, r) in ["x", "y", "z"].iter().zip(reports.iter()) {
                println!(
                    "{} {axis}: {} levels, sigma {:.6e}, threshold {:.6e} ({} {})",
                    s.kind, r.level, r.sigma[0], r.thresholds[0], opts.wavelet, opts.rule
                );
            }
            updates.push((s, y));
        }
    }
    crate::apply::write_corrected(path, &log, &args.out, &updates)
}
