//! `imu-calib plan`: the next attitudes to record for MP, with the stds they lead to.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use imu_calibrate::nalgebra::{Matrix3, Vector3};
use imu_calibrate::plan::{Plan, PlanSettings, plan};
use imu_calibrate::{Calibration, ErrorModel, InputKind, SensorKind};
use imu_lsq::{MpOptions, Setup};

/// Arguments of `plan`.
#[derive(Args, Debug)]
pub struct PlanArgs {
    /// A log recorded so far (its still poses count); without it, a session from scratch.
    pub log: Option<PathBuf>,
    /// The sensor: only the accelerometer is planned so far.
    #[arg(long, default_value = "accel")]
    pub sensor: String,
    /// Error model: 9 or 12 (12's rotation is not observable from magnitudes and stays
    /// undetermined).
    #[arg(long, default_value = "9")]
    pub model: String,
    /// At most this many further poses.
    #[arg(long, default_value_t = 12)]
    pub poses: usize,
    /// Stop when every std is at most its group's target, e.g.
    /// `bias=0.002,scale=0.0005,misalignment=0.0005` (bias in the sensor's units); the next
    /// pose is then the one that lowers the worst std/target most.
    #[arg(long)]
    pub target_std: Option<String>,
    /// Leave out the attitudes that balance on a corner (they need a jig).
    #[arg(long)]
    pub avoid_hard: bool,
    /// Noise std of one sample per axis, in the sensor's units (default: from the log's
    /// poses, else 0.01 m/s^2, a phone's).
    #[arg(long)]
    pub noise: Option<f64>,
    /// Samples per planned pose (default 500: 5 s at 100 Hz).
    #[arg(long, default_value_t = 500)]
    pub samples: usize,
    /// Local gravity in m/s^2 (default 9.80665 without a log).
    #[arg(long)]
    pub gravity: Option<f64>,
    /// The log's units when it does not declare them (never assumed).
    #[arg(long, value_enum)]
    pub units: Option<crate::input::UnitsArg>,
    /// Print the plan as JSON.
    #[arg(long)]
    pub json: bool,
}

fn targets(spec: &str, model: ErrorModel) -> Result<Vec<f64>> {
    let (mut bias, mut scale, mut mis) = (None, None, None);
    for part in spec.split(',') {
        let (k, v) = part
            .split_once('=')
            .with_context(|| format!("--target-std: `{part}` is not group=value"))?;
        let v: f64 = v
            .trim()
            .parse()
            .with_context(|| format!("--target-std: `{v}` is not a number"))?;
        if !(v > 0.0 && v.is_finite()) {
            bail!("--target-std: {k} must be positive, got {v}");
        }
        match k.trim() {
            "bias" => bias = Some(v),
            "scale" => scale = Some(v),
            "misalignment" => mis = Some(v),
            other => bail!("--target-std: unknown group `{other}`; use bias, scale, misalignment"),
        }
    }
    Ok(model
        .param_names()
        .iter()
        // A group without a target never stops the plan (the criterion needs finite ones).
        .map(|n| {
            match &n[..1] {
                "b" => bias,
                "s" => scale,
                _ => mis,
            }
            .unwrap_or(f64::MAX)
        })
        .collect())
}

/// Runs `plan`.
pub fn run(a: &PlanArgs, quiet: bool) -> Result<()> {
    if a.sensor != "accel" && a.sensor != "accelerometer" {
        bail!("plan: only the accelerometer is planned so far (--sensor accel)");
    }
    let model = match a.model.as_str() {
        "9" => ErrorModel::NineParam,
        "12" => ErrorModel::TwelveParam,
        m => bail!("plan: model `{m}`: use 9 or 12"),
    };
    if a.poses == 0 || a.samples == 0 {
        bail!("plan: --poses and --samples must be at least 1");
    }
    let mut estimate = Calibration {
        m: Matrix3::identity(),
        b: Vector3::zeros(),
    };
    let mut recorded = Vec::new();
    let mut noise = a.noise;
    let mut g = a.gravity.unwrap_or(imu_model::STANDARD_GRAVITY_MPS2);
    if let Some(path) = &a.log {
        let mut settings = imu_calibrate::ReadSettings::default();
        match a.units {
            None => {}
            Some(crate::input::UnitsArg::Si) => {
                settings.units = imu_calibrate::units::DeclaredUnits::si()
            }
            Some(crate::input::UnitsArg::Counts) => {
                settings.units = imu_calibrate::units::DeclaredUnits::counts()
            }
        }
        let rec = imu_calibrate::Recording::read(path, &settings)
            .with_context(|| format!("reading {}", path.display()))?;
        let poses = rec.poses(SensorKind::Accelerometer);
        if a.gravity.is_none()
            && let Some(lg) = imu_io_oars::local_gravity(&rec.log.location)?
        {
            g = lg.value_mps2;
        }
        let stats = poses
            .iter()
            .map(|p| p.statistics())
            .collect::<Result<Vec<_>, _>>()?;
        if noise.is_none() && !stats.is_empty() {
            let var: f64 = stats
                .iter()
                .map(|s| s.covariance.trace() / 3.0)
                .sum::<f64>()
                / stats.len() as f64;
            noise = Some(var.sqrt());
        }
        if poses.len() >= model.param_count() {
            let mut s = Setup::new(SensorKind::Accelerometer, g);
            s.model = model;
            s.input = InputKind::Mean;
            match imu_lsq::mp(&poses, &s, &MpOptions::default()) {
                Ok(r) => estimate = r.calibration,
                Err(e) if !quiet => eprintln!(
                    "plan: the poses so far do not fit yet ({e}); planning around the nominal sensor"
                ),
                Err(_) => {}
            }
        }
        let c = estimate.corrector()?;
        for st in &stats {
            recorded.push((c.correct(&st.mean), st.covariance_of_mean));
        }
    }
    let mut s = PlanSettings::new(model, g, noise.unwrap_or(0.01), a.samples, a.poses);
    s.avoid_hard = a.avoid_hard;
    if let Some(t) = &a.target_std {
        s.targets = Some(targets(t, model)?);
    }
    let p = plan(&estimate, &recorded, &s)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&p)?);
    } else {
        print_plan(&p, recorded.len());
    }
    Ok(())
}

fn worst(names: &[&str], std: &[f64], prefix: char) -> f64 {
    names
        .iter()
        .zip(std)
        .filter(|(n, _)| n.starts_with(prefix))
        .map(|(_, s)| *s)
        .fold(0.0, f64::max)
}

fn print_plan(p: &Plan, recorded: usize) {
    let group = |std: &[f64]| {
        let f = |v: f64| {
            if v > 0.1 {
                "undetermined".to_string()
            } else {
                format!("{v:.2e}")
            }
        };
        format!(
            "{:>12} {:>12} {:>12}",
            f(worst(&p.names, std, 'b')),
            f(worst(&p.names, std, 's')),
            f(worst(&p.names, std, 'm'))
        )
    };
    println!("poses recorded: {recorded}; worst predicted std now (bias, scale, misalignment):");
    println!("     {}", group(&p.std_now));
    println!(
        "\n  # {:<58} {:>24}  {:<9} {:>12} {:>12} {:>12}",
        "attitude", "up axis (x y z)", "hold", "bias", "scale", "misalign."
    );
    for (k, pose) in p.next.iter().enumerate() {
        let u = pose.attitude.up;
        let hold = match pose.attitude.hold {
            imu_calibrate::plan::Hold::Flat => "flat",
            imu_calibrate::plan::Hold::OnEdge => "on edge",
            imu_calibrate::plan::Hold::Tilted => "tilted",
            _ => "JIG",
        };
        println!(
            "{:>3} {:<58} {:>7.3} {:>7.3} {:>7.3}  {:<9} {}",
            recorded + k + 1,
            pose.attitude.words,
            u[0],
            u[1],
            u[2],
            hold,
            group(&pose.std)
        );
    }
    match p.targets_met {
        Some(true) => println!("\ntargets met."),
        Some(false) => {
            println!("\ntargets not met within the poses asked for: ask for more (--poses).")
        }
        None => {}
    }
}
