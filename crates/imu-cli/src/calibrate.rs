//! `imu-calib calibrate`: every requested method on every requested input, one table.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use imu_io_oars::{local_gravity, poses_for};
use imu_lsq::{CalibrationResult, InputKind, Method, MpOptions, RlsOptions, Setup, SpsOptions};
use imu_model::{
    EARTH_RATE_RADPS, ErrorModel, InputUnit, ReferenceSource, STANDARD_GRAVITY_MPS2, SensorKind,
    StaticPose,
};
use imu_wavelet::{DenoiseOptions, Mode, ThresholdRule, Wavelet, denoise_xyz};

use crate::input::{LogArgs, count_in, in_range, positive_up_to};
use crate::output::Guard;
use crate::report::{self, Outcome};
use crate::{errln, out, outln};

/// The sensor to calibrate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SensorArg {
    /// The accelerometer (reference: local gravity).
    Accel,
    /// The gyroscope (reference: Earth rate).
    Gyro,
}

impl SensorArg {
    pub fn kind(self) -> SensorKind {
        match self {
            Self::Accel => SensorKind::Accelerometer,
            Self::Gyro => SensorKind::Gyroscope,
        }
    }
}

/// `--method`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Six-position static (poses matching the six faces of table 2).
    Sps,
    /// Recursive least squares (the same six poses).
    Rls,
    /// Multi-position Gauss-Helmert (every distinct attitude).
    Mp,
    /// All three (SPS, RLS, MP).
    All,
    /// Gyroscope scale and misalignment from the rotations between still poses (imu_tk's
    /// method; needs the accelerometer calibration, computed here or given with
    /// --accel-calib).
    Rotations,
}

/// `--gyro-bias`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GyroBiasArg {
    /// The bias-only MP fit on pose means.
    Mp,
    /// The first static segment's mean.
    First,
}

/// `--input`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum InputArg {
    /// Raw data: every sample.
    Rd,
    /// Mean data: per-pose means weighted by their covariance.
    Md,
    /// Denoised data: wavelet-denoised samples.
    Dd,
    /// All three.
    All,
}

/// `--model`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModelArg {
    /// Bias only.
    Bias,
    /// Bias, scale and lower-triangular misalignment.
    #[value(name = "9")]
    Nine,
    /// Bias and a full scale/misalignment matrix.
    #[value(name = "12")]
    Twelve,
}

impl ModelArg {
    pub fn model(self) -> ErrorModel {
        match self {
            Self::Bias => ErrorModel::BiasOnly,
            Self::Nine => ErrorModel::NineParam,
            Self::Twelve => ErrorModel::TwelveParam,
        }
    }
}

/// `--threshold`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ThresholdArg {
    /// Soft thresholding.
    Soft,
    /// Hard thresholding.
    Hard,
    /// Non-negative garrote.
    Garrote,
}

impl ThresholdArg {
    pub fn rule(self) -> ThresholdRule {
        match self {
            Self::Soft => ThresholdRule::Soft,
            Self::Hard => ThresholdRule::Hard,
            Self::Garrote => ThresholdRule::Garrote,
        }
    }
}

/// Wavelet options shared by `calibrate --input dd` and `denoise`.
#[derive(Args, Clone, Debug)]
pub struct WaveletArgs {
    /// Wavelet (haar, db1-db20, sym2-sym20, coif1-coif5).
    #[arg(long, default_value = "db4")]
    pub wavelet: String,
    /// Decomposition level, 1 to 32 (default: the maximum for the length, at most 6).
    #[arg(long, value_parser = count_in(1, 32))]
    pub level: Option<usize>,
    /// Threshold rule.
    #[arg(long, value_enum, default_value_t = ThresholdArg::Soft)]
    pub threshold: ThresholdArg,
    /// Signal-extension mode (as PyWavelets).
    #[arg(long, default_value = "symmetric")]
    pub mode: String,
}

impl WaveletArgs {
    pub fn options(&self) -> Result<DenoiseOptions> {
        Ok(DenoiseOptions {
            wavelet: Wavelet::from_name(&self.wavelet)?,
            mode: self.mode.parse::<Mode>()?,
            level: self.level,
            rule: self.threshold.rule(),
            per_level_sigma: false,
        })
    }
}

/// The weights of `--robust`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RobustKind {
    /// Huber's weights (k = 2.5): bounded influence.
    Huber,
    /// Tukey's biweight (c = 4.685): redescending, removes outlying samples.
    Tukey,
}

/// Arguments of `calibrate`.
#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// The log to calibrate from.
    pub log: PathBuf,
    /// The sensor.
    #[arg(long, value_enum)]
    pub sensor: SensorArg,
    /// Method(s).
    #[arg(long, value_enum, default_value_t = MethodArg::Mp)]
    pub method: MethodArg,
    /// Input kind(s).
    #[arg(long, value_enum, default_value_t = InputArg::Md)]
    pub input: InputArg,
    /// Error model (default: 9 for accel, bias for gyro).
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,
    /// A log of check poses to judge the calibration on (RMSE on check data).
    #[arg(long)]
    pub check: Option<PathBuf>,
    /// Local gravity: `auto` (the log's location fixes, else 9.80665 with a warning) or m/s^2
    /// (above 0, at most 100; outside Earth's 9.76-9.84 with a warning).
    #[arg(long, default_value = "auto", value_parser = gravity_arg)]
    pub gravity: String,
    /// Height of the site above the WGS84 ellipsoid, m (-500 to 9000), where the location
    /// fixes carry none (gravity falls by about 3.1e-4 m/s^2 per 100 m).
    #[arg(long, allow_hyphen_values = true, value_parser = in_range(-500.0, 9000.0))]
    pub height: Option<f64>,
    /// Latitude of the site, degrees (-90 to 90), where the log has no location fixes: local
    /// gravity is computed there (with --height), and the gyroscope bias has Earth rate's
    /// vertical component removed.
    #[arg(long, allow_hyphen_values = true, value_parser = in_range(-90.0, 90.0))]
    pub latitude: Option<f64>,
    /// Write the calibration (MP preferred, MD preferred) as JSON for `apply`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write SVG figures into this folder.
    #[arg(long)]
    pub plots: Option<PathBuf>,
    /// Print JSON instead of the table (an object for one result, an array for several).
    #[arg(long)]
    pub json: bool,
    /// RD: the std of one sample per axis, `SX,SY,SZ` in the log's units; the weights become
    /// absolute (sigma0 near 1 when the model fits, chi-square test in the result).
    #[arg(
        long,
        value_delimiter = ',',
        num_args = 1..=3,
        value_parser = positive_up_to(1e9),
        conflicts_with = "noise_from"
    )]
    pub sample_noise: Option<Vec<f64>>,
    /// A still recording's noise: for RD the per-sample noise from its Allan white-noise
    /// density (sigma = N sqrt(rate) per axis); for MD each pose mean's variance is its
    /// Allan variance at the pose's length, which holds the serial correlation (bias
    /// instability) that the default, sample covariance over n, ignores.
    #[arg(long)]
    pub noise_from: Option<PathBuf>,
    /// Robust adjustment: every method down-weights outlying samples within a pose (a tap, a
    /// burst) with Tukey's biweight (c = 4.685, removes them) or Huber's weights (k = 2.5,
    /// bounds their pull); MP also down-weights outlying poses (Huber). Both are named in the
    /// warnings. SPS and RLS need all six faces, so a bumped face is flagged (sigma0's
    /// chi-square test), not removed. `--robust` alone means `--robust=tukey`.
    #[arg(
        long,
        value_enum,
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = "tukey"
    )]
    pub robust: Option<RobustKind>,
    /// Threads: fits to run at once, and threads within one MP fit (default: the available
    /// cores). The results do not depend on it.
    #[arg(long, short = 'j', value_parser = count_in(1, 1024))]
    pub jobs: Option<usize>,
    /// For --method rotations: the accelerometer calibration that defines the frame
    /// (default: MP on pose means from this log).
    #[arg(long)]
    pub accel_calib: Option<PathBuf>,
    /// For --method rotations: start value of the gyroscope scale (1 for rad/s; the nominal
    /// counts per rad/s for raw counts, e.g. 4770; 1e-6 to 1e9 in magnitude).
    #[arg(long, default_value_t = 1.0, value_parser = scale_guess_arg)]
    pub gyro_scale_guess: f64,
    /// For --method rotations: the gyroscope bias from `mp` (the bias-only multi-position
    /// fit on pose means, which removes Earth rate) or `first` (the mean of the first static
    /// segment, as imu_tk does; it holds that pose's share of Earth rate).
    #[arg(long, value_enum, default_value_t = GyroBiasArg::Mp)]
    pub gyro_bias: GyroBiasArg,
    #[command(flatten)]
    pub wavelet: WaveletArgs,
    #[command(flatten)]
    pub read: LogArgs,
}

/// `--gravity`: `auto` or m/s^2 in (0, 100].
fn gravity_arg(s: &str) -> std::result::Result<String, String> {
    if s == "auto" {
        return Ok(s.to_string());
    }
    positive_up_to(100.0)(s)
        .map(|_| s.to_string())
        .map_err(|e| format!("{e} (m/s^2), or `auto`"))
}

/// `--gyro-scale-guess`: a finite scale of magnitude 1e-6 to 1e9, either sign.
fn scale_guess_arg(s: &str) -> std::result::Result<f64, String> {
    let v = in_range(-1e9, 1e9)(s)?;
    if v.abs() < 1e-6 {
        return Err(format!(
            "{v} is out of range: the scale's magnitude must be at least 1e-6"
        ));
    }
    Ok(v)
}

/// Earth's normal gravity lies in 9.780-9.832 m/s^2 at sea level; heights and anomalies
/// widen it a little.
const EARTH_GRAVITY_MPS2: std::ops::RangeInclusive<f64> = 9.76..=9.84;

/// What the log says about Earth's rotation in each gyroscope pose: the site's latitude
/// (`--latitude`, else the location fixes) and each pose's "up" from the accelerometer.
pub fn earth_knowledge(
    args: &CalibrateArgs,
    log: &imu_io_oars::Log,
    segments: &[imu_io_oars::StaticSegment],
    gyro_poses: &[StaticPose],
) -> Result<imu_lsq::EarthRateKnowledge> {
    let latitude = match args.latitude {
        Some(l) => Some(l),
        None => local_gravity(&log.location)?.and_then(|g| match g.source {
            ReferenceSource::Location { latitude_deg, .. } => Some(latitude_deg),
            _ => None,
        }),
    };
    let accel = poses_for(log, segments, SensorKind::Accelerometer);
    let means: Vec<Option<imu_model::nalgebra::Vector3<f64>>> = gyro_poses
        .iter()
        .map(|g| {
            accel.iter().find(|a| a.label == g.label).map(|a| {
                a.samples.iter().sum::<imu_model::nalgebra::Vector3<f64>>() / a.len() as f64
            })
        })
        .collect();
    let mut k = imu_lsq::EarthRateKnowledge::from_accelerometer(latitude, &means);
    if args.read.unit(SensorKind::Gyroscope, log) == InputUnit::Counts {
        k.units_per_radps = args.gyro_scale_guess.abs();
    }
    Ok(k)
}

/// The reference magnitude and where it came from.
fn reference(
    args: &CalibrateArgs,
    log: &imu_io_oars::Log,
    warnings: &mut Vec<String>,
) -> Result<(f64, ReferenceSource)> {
    if args.sensor.kind() == SensorKind::Gyroscope {
        return Ok((EARTH_RATE_RADPS, ReferenceSource::EarthRate));
    }
    if args.gravity != "auto" {
        let g: f64 = args
            .gravity
            .parse()
            .ok()
            .filter(|g: &f64| *g > 0.0 && g.is_finite())
            .with_context(|| {
                format!(
                    "--gravity `{}`: give `auto` or a value in m/s^2 such as 9.7943",
                    args.gravity
                )
            })?;
        if !EARTH_GRAVITY_MPS2.contains(&g) {
            warnings.push(format!(
                "--gravity {g} m/s^2 is outside what Earth's surface allows (about 9.76-9.84 m/s^2); check the value and its unit"
            ));
        }
        return Ok((g, ReferenceSource::Given));
    }
    match local_gravity(&log.location)? {
        Some(g) => {
            let ReferenceSource::Location { latitude_deg, .. } = g.source else {
                return Ok((g.value_mps2, g.source));
            };
            if let Some(h) = args.height {
                let v = imu_model::normal_gravity_mps2(latitude_deg, h)?;
                return Ok((
                    v,
                    ReferenceSource::Location {
                        fixes: log.location.len(),
                        latitude_deg,
                        height_m: h,
                    },
                ));
            }
            if g.fixes_with_height == 0 {
                warnings.push(format!(
                    "the location fixes carry no heights: gravity {:.6} m/s^2 is computed at 0 m (each 100 m of height lowers it by about 3.1e-4 m/s^2, and the scale factors with it); give --height METRES",
                    g.value_mps2
                ));
            }
            Ok((g.value_mps2, g.source))
        }
        None if args.latitude.is_some() => {
            let lat = args.latitude.unwrap_or(0.0);
            let h = args.height.unwrap_or(0.0);
            if args.height.is_none() {
                warnings.push(
                    "no location fixes and no --height: gravity at --latitude is computed at 0 m; give --height METRES".to_string(),
                );
            }
            Ok((
                imu_model::normal_gravity_mps2(lat, h)?,
                ReferenceSource::Position {
                    latitude_deg: lat,
                    height_m: h,
                },
            ))
        }
        None => {
            warnings.push(format!(
                "no location fixes in the log: using standard gravity {STANDARD_GRAVITY_MPS2} m/s^2; give --gravity for your site"
            ));
            Ok((STANDARD_GRAVITY_MPS2, ReferenceSource::StandardGravity))
        }
    }
}

fn denoised(
    poses: &[StaticPose],
    opts: &DenoiseOptions,
    threads: Option<usize>,
) -> Result<Vec<StaticPose>> {
    run_jobs(
        poses,
        threads,
        |p| u32::try_from(p.len()).unwrap_or(u32::MAX),
        |p| -> Result<StaticPose> {
            let (s, _) = denoise_xyz(&p.samples, opts)
                .with_context(|| format!("denoising pose `{}`", p.label))?;
            Ok(StaticPose::new(p.label.clone(), s))
        },
    )?
    .into_iter()
    .collect()
}

/// Runs `work` on every job on up to `threads` threads (default: the available cores), the
/// costliest first (by `cost`); the results come back in the jobs' order.
fn run_jobs<J: Sync, T: Send>(
    jobs: &[J],
    threads: Option<usize>,
    cost: impl Fn(&J) -> u32,
    work: impl Fn(&J) -> T + Sync,
) -> Result<Vec<T>> {
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(cost(&jobs[i])));
    let threads = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, jobs.len().max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut slots: Vec<Option<T>> = (0..jobs.len()).map(|_| None).collect();
    std::thread::scope(|scope| -> Result<()> {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(&i) = order.get(k) else { break };
                        done.push((i, work(&jobs[i])));
                    }
                    done
                })
            })
            .collect();
        for h in handles {
            let done = h
                .join()
                .map_err(|_| anyhow::anyhow!("internal error: a calibration thread panicked"))?;
            for (i, t) in done {
                slots[i] = Some(t);
            }
        }
        Ok(())
    })?;
    slots
        .into_iter()
        .map(|s| s.ok_or_else(|| anyhow::anyhow!("internal error: a calibration job did not run")))
        .collect()
}

/// Runs `calibrate`.
pub fn run(args: &CalibrateArgs, quiet: bool, verbose: bool, force: bool) -> Result<()> {
    let mut guard = Guard::new(force);
    args.read.inputs(&args.log, &mut guard);
    guard
        .maybe_input(args.check.as_deref())
        .maybe_input(args.noise_from.as_deref())
        .maybe_input(args.accel_calib.as_deref());
    if let Some(o) = &args.out {
        guard.output(o)?;
    }
    if let Some(d) = &args.plots {
        guard.output_dir(d)?;
    }
    if let Some(v) = &args.sample_noise
        && v.len() != 3
    {
        bail!(
            "--sample-noise takes three values, SX,SY,SZ (one per axis); {} given",
            v.len()
        );
    }
    let sensor = args.sensor.kind();
    let model = args
        .model
        .map(ModelArg::model)
        .unwrap_or(sensor.default_model());
    let (log, analysis, pose_warnings) = args.read.load_checked(&args.log, quiet)?;
    let model = if args.method == MethodArg::Rotations && args.model.is_none() {
        ErrorModel::TwelveParam
    } else {
        model
    };
    if log.stream_for(sensor).is_none() {
        bail!("{}: the log has no {sensor} stream", args.log.display());
    }
    let mut warnings = pose_warnings;
    let (r, source) = reference(args, &log, &mut warnings)?;
    if verbose {
        for e in &analysis.excluded {
            warnings.push(format!(
                "excluded {:.1}-{:.1} s ({:?}{})",
                e.start_ns as f64 * 1e-9,
                e.end_ns as f64 * 1e-9,
                e.reason,
                e.stream.map(|s| format!(", {s}")).unwrap_or_default()
            ));
        }
    } else if let Some(line) = exclusion_summary(&analysis.excluded) {
        warnings.push(line);
    }
    for f in &analysis.findings {
        warnings.push(format!("log finding: {}", report::finding_text(f)));
    }
    let mut poses = poses_for(&log, analysis.segmentation.for_sensor(sensor), sensor);
    if verbose {
        let n: usize = log.streams.values().map(|s| s.len()).sum();
        let rm = &analysis.segmentation.removed;
        errln!(
            "read {n} samples in {} streams; {} excluded stretches; {} findings; reference {r} ({source})",
            log.streams.len(),
            analysis.excluded.len(),
            analysis.findings.len()
        );
        errln!(
            "poses: the accelerometer was still in {} spans; {} fell in excluded stretches, {} were shorter than {} s after trimming: {} accelerometer segments; the gyroscope moved in {} of them: {} segments with both still; {} {sensor} poses used",
            rm.still_spans,
            rm.by_exclusions,
            rm.too_short,
            args.read.min_duration,
            analysis.segmentation.accel_segments.len(),
            rm.gyroscope_moving,
            analysis.segmentation.segments.len(),
            poses.len()
        );
    }
    if poses.is_empty() {
        bail!(
            "{}: no static segments found; the phone must lie still for at least {} s in each pose (see `imu-calib inspect`)",
            args.log.display(),
            args.read.min_duration
        );
    }
    let check_poses = match &args.check {
        Some(p) => {
            let (clog, ca) = args.read.load(p, quiet)?;
            let cp = poses_for(&clog, ca.segmentation.for_sensor(sensor), sensor);
            if cp.is_empty() {
                bail!("{}: the check log has no static segments", p.display());
            }
            cp
        }
        None => Vec::new(),
    };
    if args.method == MethodArg::Rotations {
        let o = crate::rotations::run(args, &log, &analysis, model, &mut warnings, quiet)?;
        let ctx = report::Context {
            sensor,
            model: o.result.as_ref().map(|r| r.model).unwrap_or(model),
            units: args.read.unit(sensor, &log).calibration_units(sensor),
            input_unit: args.read.unit(sensor, &log),
            reference: f64::NAN,
            source: ReferenceSource::AccelerometerDirections,
            warnings: warnings.clone(),
        };
        let outcomes = vec![o];
        if let Err(e) = &outcomes[0].result {
            print_results(args, &ctx, &outcomes, quiet)?;
            bail!("the rotation method could not run: {e}");
        }
        if let Some(out) = &args.out {
            write_out(&mut guard, out, &ctx, &outcomes[0])?;
        }
        return print_results(args, &ctx, &outcomes, quiet);
    }
    let methods: Vec<Method> = match args.method {
        MethodArg::Sps => vec![Method::Sps],
        MethodArg::Rls => vec![Method::Rls],
        MethodArg::Mp => vec![Method::Mp],
        MethodArg::All => Method::ALL.to_vec(),
        MethodArg::Rotations => unreachable!("handled above"),
    };
    let inputs: Vec<InputKind> = match args.input {
        InputArg::Rd => vec![InputKind::Raw],
        InputArg::Md => vec![InputKind::Mean],
        InputArg::Dd => vec![InputKind::Denoised],
        InputArg::All => InputKind::ALL.to_vec(),
    };
    let dd_opts = args.wavelet.options()?;
    let (sample_noise, allan) = match sample_noise(args, sensor, quiet, &mut warnings)? {
        Some((s, curves)) => (Some(s), curves),
        None => (None, None),
    };
    // With a still log, each pose mean's variance is the Allan variance at the pose's length,
    // which holds the sensor's serial correlation (bias instability): MD weighs by it (and
    // the robust shift test judges a pose's mean by it). Set on the poses themselves, no copy.
    if let (Some(curves), Some(stream)) = (&allan, log.stream_for(sensor)) {
        let rate = imu_io_oars::stream_stats(stream).map_or(f64::NAN, |st| st.rate_hz);
        let mut beyond = 0;
        for p in &mut poses {
            let tau = p.len() as f64 / rate;
            let mut var = imu_model::nalgebra::Vector3::zeros();
            for (a, curve) in curves.iter().enumerate() {
                let (adev, clamped) = adev_at(curve, tau);
                beyond += usize::from(clamped);
                var[a] = adev * adev;
            }
            p.mean_covariance = Some(imu_model::nalgebra::Matrix3::from_diagonal(&var));
        }
        if inputs.contains(&InputKind::Mean) {
            warnings.push(format!(
                "MD weights: each pose mean's variance is the Allan variance of {} at the pose's length (instead of the sample covariance over n)",
                args.noise_from.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
            ));
            if beyond > 0 {
                warnings.push(
                    "some poses are longer than the still log's longest cluster time: their variance is the last point's (record the still log longer)".to_string(),
                );
            }
        }
    }
    let input_unit = args.read.unit(sensor, &log);
    let units = input_unit.calibration_units(sensor);
    let robust = match args.robust {
        None => imu_lsq::Robust::None,
        Some(RobustKind::Huber) => imu_lsq::Robust::HUBER,
        Some(RobustKind::Tukey) => imu_lsq::Robust::TUKEY,
    };
    // Every method x input is one job. The DD samples are denoised once, before the fits.
    let jobs: Vec<(Method, InputKind)> = methods
        .iter()
        .flat_map(|m| inputs.iter().map(move |i| (*m, *i)))
        .collect();
    let denoised_poses: Option<std::result::Result<Vec<StaticPose>, String>> = inputs
        .contains(&InputKind::Denoised)
        .then(|| denoised(&poses, &dd_opts, args.jobs).map_err(|e| format!("{e:#}")));
    let earth = if sensor == SensorKind::Gyroscope && model == ErrorModel::BiasOnly {
        Some(earth_knowledge(
            args,
            &log,
            &analysis.segmentation.segments,
            &poses,
        )?)
    } else {
        None
    };
    let fit_one = |method: Method, input: InputKind| -> Result<CalibrationResult> {
        if sensor == SensorKind::Gyroscope && method != Method::Mp {
            bail!(
                "{method} for the gyroscope needs known rates (a rate table); a static log has only Earth rate: use mp"
            );
        }
        // Check data are always judged on their raw samples.
        let fit: &[StaticPose] = match (input, &denoised_poses) {
            (InputKind::Denoised, Some(Ok(d))) => d,
            (InputKind::Denoised, Some(Err(e))) => bail!("{e}"),
            _ => &poses,
        };
        let setup = Setup {
            model,
            input,
            check_poses: &check_poses,
            sample_noise,
            robust,
            ..Setup::new(sensor, r)
        };
        Ok(match method {
            Method::Sps => imu_lsq::sps(fit, &setup, &SpsOptions::default()),
            Method::Rls => imu_lsq::rls(fit, &setup, &RlsOptions::default()),
            Method::Mp => {
                let mut o = MpOptions::default();
                o.iteration.threads = args.jobs.unwrap_or(0);
                match &earth {
                    // The gyroscope bias: the estimate the data support.
                    Some(k) => {
                        let mut g = imu_lsq::GyroBiasOptions::default();
                        g.mp = o;
                        imu_lsq::gyro_bias(fit, &setup, k, &g)
                    }
                    None => imu_lsq::mp(fit, &setup, &o),
                }
            }
            Method::Rotations => unreachable!("handled above"),
        }?)
    };
    let spin = crate::progress::spinner(
        quiet || inputs == [InputKind::Mean],
        &format!("{} fits", jobs.len()),
    );
    // Rough relative costs, so that the long fits start first: MP > RLS > SPS, samples > means.
    let cost = |&(m, i): &(Method, InputKind)| {
        let m = match m {
            Method::Mp => 3,
            Method::Rls => 2,
            _ => 1,
        };
        m * if i == InputKind::Mean { 1 } else { 10 }
    };
    let results = run_jobs(&jobs, args.jobs, cost, |&(method, input)| {
        let started = std::time::Instant::now();
        let result = fit_one(method, input);
        if verbose {
            errln!(
                "{method}/{input}: {} in {:.1} ms",
                if result.is_ok() { "done" } else { "failed" },
                started.elapsed().as_secs_f64() * 1e3
            );
        }
        result.map_err(|e| format!("{e:#}"))
    })?;
    if let Some(s) = spin {
        s.finish_and_clear();
    }
    let outcomes: Vec<Outcome> = jobs
        .iter()
        .zip(results)
        .map(|(&(method, input), result)| Outcome {
            method,
            input,
            result,
        })
        .collect();
    let ran: Vec<&Outcome> = outcomes.iter().filter(|o| o.result.is_ok()).collect();
    let ctx = report::Context {
        sensor,
        model,
        units,
        input_unit,
        reference: r,
        source: source.clone(),
        warnings: warnings.clone(),
    };
    if !quiet {
        for w in &warnings {
            errln!("warning: {w}");
        }
    }
    if let Some(dir) = &args.plots {
        crate::plots::write_all(&mut guard, dir, &ctx, &outcomes, &poses)
            .with_context(|| format!("writing plots to {}", dir.display()))?;
        if !quiet {
            errln!("plots written to {}", dir.display());
        }
    }
    if ran.is_empty() {
        let reasons: Vec<String> = outcomes
            .iter()
            .filter_map(|o| {
                o.result
                    .as_ref()
                    .err()
                    .map(|e| format!("{}/{}: {e}", o.method, o.input))
            })
            .collect();
        print_results(args, &ctx, &outcomes, quiet)?;
        bail!("no method could run: {}", reasons.join("; "));
    }
    if let Some(out) = &args.out {
        let best = preferred(&ran);
        write_out(&mut guard, out, &ctx, best)?;
        if !quiet {
            errln!(
                "wrote the {}/{} calibration to {}",
                best.method,
                best.input,
                out.display()
            );
        }
    }
    print_results(args, &ctx, &outcomes, quiet)
}

/// The table or the JSON on standard output (after the files: a reader that closes the
/// pipe early costs no output file).
fn print_results(
    args: &CalibrateArgs,
    ctx: &report::Context,
    outcomes: &[Outcome],
    quiet: bool,
) -> Result<()> {
    if args.json {
        outln!("{}", report::json(ctx, outcomes)?)
    } else {
        out!("{}", report::table(ctx, outcomes, !quiet))
    }
}

/// One line for the excluded stretches: how many, of which kinds, how long in all.
fn exclusion_summary(excluded: &[imu_io_oars::Excluded]) -> Option<String> {
    if excluded.is_empty() {
        return None;
    }
    let mut kinds: std::collections::BTreeMap<String, usize> = Default::default();
    for e in excluded {
        *kinds.entry(format!("{:?}", e.reason)).or_default() += 1;
    }
    let seconds: f64 = imu_io_oars::merged_spans(excluded)
        .iter()
        .map(|(a, b)| (b - a) as f64 * 1e-9)
        .sum();
    let kinds: Vec<String> = kinds.iter().map(|(k, n)| format!("{k} {n}")).collect();
    Some(format!(
        "{} stretches excluded ({}), {seconds:.1} s in all; -v lists them",
        excluded.len(),
        kinds.join(", ")
    ))
}

/// The Allan deviation of a curve at `tau`, interpolated log-log between its points; the
/// nearest end (and `true`) outside them.
fn adev_at(a: &imu_allan::AllanDeviation, tau: f64) -> (f64, bool) {
    let (t, d) = (&a.tau_s, &a.adev);
    if t.is_empty() {
        return (f64::NAN, true);
    }
    if tau <= t[0] {
        return (d[0], tau < t[0]);
    }
    for i in 1..t.len() {
        if tau <= t[i] {
            let u = (tau.ln() - t[i - 1].ln()) / (t[i].ln() - t[i - 1].ln());
            return ((d[i - 1].ln() * (1.0 - u) + d[i].ln() * u).exp(), false);
        }
    }
    (d[d.len() - 1], true)
}

/// Allan curves of the three axes of a still log.
type AllanCurves = Vec<imu_allan::AllanDeviation>;

/// The per-sample noise from `--sample-noise` or `--noise-from` (with the still log's Allan
/// curves, for the MD weights).
fn sample_noise(
    args: &CalibrateArgs,
    sensor: SensorKind,
    quiet: bool,
    warnings: &mut Vec<String>,
) -> Result<Option<(imu_model::nalgebra::Vector3<f64>, Option<AllanCurves>)>> {
    if let Some(v) = &args.sample_noise {
        return Ok(Some((
            imu_model::nalgebra::Vector3::new(v[0], v[1], v[2]),
            None,
        )));
    }
    let Some(path) = &args.noise_from else {
        return Ok(None);
    };
    let log = args.read.read(path, quiet)?;
    let s = log
        .stream_for(sensor)
        .with_context(|| format!("{}: no {sensor} stream", path.display()))?;
    let st = imu_io_oars::stream_stats(s).context("the still log has fewer than two samples")?;
    let mut sigma = imu_model::nalgebra::Vector3::zeros();
    let mut curves = Vec::with_capacity(3);
    for axis in 0..3 {
        let y: Vec<f64> = s.samples.iter().map(|v| v[axis]).collect();
        let a = imu_allan::overlapping_adev(&y, st.rate_hz, imu_allan::Taus::Octave)?;
        sigma[axis] = imu_allan::fit_noise(&a).white_noise_density * st.rate_hz.sqrt();
        curves.push(a);
    }
    warnings.push(format!(
        "sample noise from the Allan white-noise density of {}: {:.3e} / {:.3e} / {:.3e} per sample",
        path.display(),
        sigma.x,
        sigma.y,
        sigma.z
    ));
    Ok(Some((sigma, Some(curves))))
}

/// MP before SPS before RLS; MD before DD before RD.
fn preferred<'a>(ran: &[&'a Outcome]) -> &'a Outcome {
    let rank = |o: &Outcome| {
        let m = match o.method {
            Method::Mp | Method::Rotations => 0,
            Method::Sps => 1,
            Method::Rls => 2,
        };
        let i = match o.input {
            InputKind::Mean => 0,
            InputKind::Denoised => 1,
            InputKind::Raw => 2,
        };
        m * 3 + i
    };
    ran.iter()
        .min_by_key(|o| rank(o))
        .copied()
        .unwrap_or(ran[0])
}

fn write_out(guard: &mut Guard, path: &Path, ctx: &report::Context, o: &Outcome) -> Result<()> {
    let v = report::outcome_json(ctx, o)?;
    let text = serde_json::to_string_pretty(&v)? + "\n";
    guard.write_bytes(path, text.as_bytes())
}
