//! `imu-calib calibrate`: every requested method on every requested input, one table.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use imu_calibrate::InputKind;
use imu_calibrate::request::CalibrationRequest;
use imu_calibrate::wavelet::{DenoiseOptions, Mode, ThresholdRule, Wavelet};
use imu_calibrate::{
    Calibrated, DenoiseSettings, Gravity, GyroBiasSource, RobustWeights, Settings,
};
use imu_calibrate::{ErrorModel, SensorKind};

use crate::input::{LogArgs, count_in, in_range, positive_up_to};
use crate::output::Guard;
use crate::{errln, out, outln};

/// The name a flag's value is given by (`all`, `md`, ...).
pub(crate) fn value_name(v: impl ValueEnum) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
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
    /// Gyroscope scale and misalignment from one whole turn (360 degrees) about each axis
    /// between still poses (Ferraris's method, as imucal; a turn about the vertical counts).
    Turns,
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

/// Wavelet options shared by `calibrate --input dd` and `denoise`.
#[derive(Args, Clone, Debug)]
pub struct WaveletArgs {
    /// Wavelet (haar, db1-db20, sym2-sym20, coif1-coif5, bior1.1-bior6.8, rbio1.1-rbio6.8).
    #[arg(long, default_value = "db4")]
    pub wavelet: String,
    /// Decomposition level, 1 to 32 (default: the maximum for the length, at most 6).
    #[arg(long, value_parser = count_in(1, 32))]
    pub level: Option<usize>,
    /// Threshold rule.
    #[arg(long, value_enum, default_value_t = ThresholdRule::Soft)]
    pub threshold: ThresholdRule,
    /// Signal-extension mode (as PyWavelets).
    #[arg(long, default_value = "symmetric")]
    pub mode: String,
}

impl WaveletArgs {
    /// The library's denoising settings.
    pub fn settings(&self) -> DenoiseSettings {
        let mut d = DenoiseSettings::default();
        d.wavelet = self.wavelet.clone();
        d.mode = self.mode.clone();
        d.level = self.level;
        d.threshold = self.threshold.to_string();
        d
    }

    pub fn options(&self) -> Result<DenoiseOptions> {
        Ok(DenoiseOptions {
            wavelet: Wavelet::from_name(&self.wavelet)?,
            mode: self.mode.parse::<Mode>()?,
            level: self.level,
            rule: self.threshold,
            per_level_sigma: false,
            threads: 0,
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
    #[arg(help_heading = "Fit", long, value_enum)]
    pub sensor: SensorKind,
    /// Method(s).
    #[arg(help_heading = "Fit", long, value_enum, default_value_t = MethodArg::Mp)]
    pub method: MethodArg,
    /// Input kind(s).
    #[arg(help_heading = "Fit", long, value_enum, default_value_t = InputArg::Md)]
    pub input: InputArg,
    /// Error model (default: 9 for accel, bias for gyro).
    #[arg(help_heading = "Fit", long, value_enum)]
    pub model: Option<ErrorModel>,
    /// The gyroscope's still model: `bias`, or `bias+g`, the bias and its g-sensitivity G
    /// (raw = w + G a + B, nine more unknowns, from the pose means). Either way the report
    /// gives the F-test of G where five or more poses allow it.
    #[arg(help_heading = "Fit", long, default_value = "bias", value_parser = ["bias", "bias+g"])]
    pub gyro_model: String,
    /// A log of check poses to judge the calibration on (RMSE on check data).
    #[arg(help_heading = "Output", long)]
    pub check: Option<PathBuf>,
    /// Local gravity: `auto` (the log's location fixes, else 9.80665 with a warning) or m/s^2
    /// (above 0, at most 100; outside Earth's 9.76-9.84 with a warning).
    #[arg(help_heading = "Reference", long, default_value = "auto", value_parser = gravity_arg)]
    pub gravity: String,
    /// Height of the site above the WGS84 ellipsoid, m (-500 to 9000), where the location
    /// fixes carry none (gravity falls by about 3.1e-4 m/s^2 per 100 m).
    #[arg(help_heading = "Reference", long, allow_hyphen_values = true, value_parser = in_range(-500.0, 9000.0))]
    pub height: Option<f64>,
    /// Latitude of the site, degrees (-90 to 90), where the log has no location fixes: local
    /// gravity is computed there (with --height), and the gyroscope bias has Earth rate's
    /// vertical component removed.
    #[arg(help_heading = "Reference", long, allow_hyphen_values = true, value_parser = in_range(-90.0, 90.0))]
    pub latitude: Option<f64>,
    /// Write the device calibration file (JSON, format version 2) with the preferred fit
    /// (MP before SPS before RLS; MD before DD before RD), for `apply` and the library; `-`
    /// writes it on standard output instead of the table.
    #[arg(help_heading = "Output", long)]
    pub out: Option<PathBuf>,
    /// With --out: an earlier device calibration file whose other sensor is carried into
    /// the new one (so that one file holds both sensors; the earlier file is not changed).
    #[arg(help_heading = "Output", long, requires = "out")]
    pub add_to: Option<PathBuf>,
    /// With --out: the device's name (model, serial) for the file.
    #[arg(help_heading = "Output", long, requires = "out")]
    pub device: Option<String>,
    /// With --out: a free comment for the file.
    #[arg(help_heading = "Output", long, requires = "out")]
    pub comment: Option<String>,
    /// Write SVG figures into this folder.
    #[arg(help_heading = "Output", long)]
    pub plots: Option<PathBuf>,
    /// Write one self-contained HTML page (open it first when a result looks wrong): the
    /// recording's timeline with every pose and excluded stretch, the table, the notes,
    /// each pose's residual and w-test, the figures, and where it all came from.
    #[arg(help_heading = "Output", long, value_name = "FILE.html")]
    pub report: Option<PathBuf>,
    /// Print JSON instead of the table (an object for one result, an array for several).
    #[arg(help_heading = "Output", long)]
    pub json: bool,
    /// RD: the std of one sample per axis, `SX,SY,SZ` in the log's units; the weights become
    /// absolute (sigma0 near 1 when the model fits, chi-square test in the result).
    #[arg(help_heading = "Weights", 
        long,
        value_delimiter = ',',
        num_args = 1..=3,
        value_parser = positive_up_to(1e9),
        conflicts_with = "noise_from"
    )]
    pub sample_noise: Option<Vec<f64>>,
    /// The sensor's noise: a still recording (its Allan curves) or a Kalibr `imu.yaml` (its
    /// noise density N and random walk K). RD gets the per-sample noise N sqrt(rate) per
    /// axis; MD each pose mean's variance at the pose's length (the Allan variance; from
    /// Kalibr's figures N^2/tau + K^2 tau/3), which holds the serial correlation (bias
    /// instability) that the default, sample covariance over n, ignores.
    #[arg(help_heading = "Weights", long)]
    pub noise_from: Option<PathBuf>,
    /// Robust adjustment: every method down-weights outlying samples within a pose (a tap, a
    /// burst) with Tukey's biweight (c = 4.685, removes them) or Huber's weights (k = 2.5,
    /// bounds their pull); MP also down-weights outlying poses (Huber). Both are named in the
    /// warnings. SPS and RLS need all six faces, so a bumped face is flagged (sigma0's
    /// chi-square test), not removed. `--robust` alone means `--robust=tukey`.
    #[arg(help_heading = "Fit", 
        long,
        value_enum,
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = "tukey"
    )]
    pub robust: Option<RobustKind>,
    /// Threads: fits to run at once, threads within one MP fit, and threads parsing a long
    /// text log (default: the available cores). The results do not depend on it.
    #[arg(help_heading = "Fit", long, short = 'j', value_parser = count_in(1, 1024))]
    pub jobs: Option<usize>,
    /// For --method rotations: the accelerometer calibration that defines the frame
    /// (default: MP on pose means from this log).
    #[arg(help_heading = "Rotation method (--method rotations)", long)]
    pub accel_calib: Option<PathBuf>,
    /// The gyroscope's nominal scale for raw counts, counts per rad/s (e.g. 4770; 1e-6 to
    /// 1e9 in magnitude): the rotation method's start value, and Earth rate in counts for
    /// the bias from pose means (1: rad/s, or for counts unknown).
    #[arg(help_heading = "Rotation method (--method rotations)", long, default_value_t = 1.0, value_parser = scale_guess_arg)]
    pub gyro_scale_guess: f64,
    /// For --method rotations: the gyroscope bias from `mp` (the bias-only multi-position
    /// fit on pose means, which removes Earth rate) or `first` (the mean of the first static
    /// segment, as imu_tk does; it holds that pose's share of Earth rate).
    #[arg(help_heading = "Rotation method (--method rotations)", long, value_enum, default_value_t = GyroBiasArg::Mp)]
    pub gyro_bias: GyroBiasArg,
    #[command(flatten, next_help_heading = "Denoising (DD)")]
    pub wavelet: WaveletArgs,
    #[command(flatten, next_help_heading = "Reading the log")]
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

impl CalibrateArgs {
    /// The library's settings from the flags.
    pub fn settings(&self) -> Result<Settings> {
        let sensor = self.sensor;
        let mut s = Settings::new(sensor);
        // The flags' names are the library's: one vocabulary.
        s.select(&value_name(self.method), &value_name(self.input))?;
        s.error_model = self.model;
        s.gyro_model = self.gyro_model.parse()?;
        s.gravity = match self.gravity.as_str() {
            "auto" => Gravity::Auto,
            g => Gravity::Given(g.parse().with_context(|| {
                format!("--gravity `{g}`: give `auto` or a value in m/s^2 such as 9.7943")
            })?),
        };
        s.height_m = self.height;
        s.latitude_deg = self.latitude;
        if let Some(v) = &self.sample_noise {
            let [x, y, z] = v[..] else {
                bail!(
                    "--sample-noise takes three values, SX,SY,SZ (one per axis); {} given",
                    v.len()
                );
            };
            s.sample_noise = Some([x, y, z]);
        }
        s.robust = match self.robust {
            None => RobustWeights::None,
            Some(k) => value_name(k).parse()?,
        };
        s.denoise = self.wavelet.settings();
        s.gyro_scale_guess = self.gyro_scale_guess;
        s.gyro_bias = match self.gyro_bias {
            GyroBiasArg::Mp => GyroBiasSource::Mp,
            GyroBiasArg::First => GyroBiasSource::First,
        };
        s.threads = self.jobs;
        s.validate()?;
        Ok(s)
    }
}

/// Runs `calibrate`.
pub fn run(args: &CalibrateArgs, quiet: bool, verbose: bool, guard: &mut Guard) -> Result<()> {
    args.read.inputs(&args.log, guard);
    guard
        .maybe_input(args.check.as_deref())
        .maybe_input(args.noise_from.as_deref())
        .maybe_input(args.accel_calib.as_deref())
        .maybe_input(args.add_to.as_deref());
    for o in [&args.out, &args.report].into_iter().flatten() {
        guard.check(o)?;
    }
    let stdin_inputs: Vec<&str> = [
        (Some(args.log.as_path()), "the log"),
        (args.read.poses.as_deref(), "--poses"),
        (args.check.as_deref(), "--check"),
        (args.read.source.with.as_deref(), "--with"),
        (args.noise_from.as_deref(), "--noise-from"),
        (args.accel_calib.as_deref(), "--accel-calib"),
        (args.add_to.as_deref(), "--add-to"),
    ]
    .into_iter()
    .filter(|(p, _)| p.is_some_and(crate::output::is_stdout))
    .map(|(_, name)| name)
    .collect();
    if stdin_inputs.len() > 1 {
        bail!(
            "{} all name `-`, standard input, which can be read once: give all but one as files",
            stdin_inputs.join(", ")
        );
    }
    if args.json && guard.stdout_taken() {
        bail!(
            "--out - and --json both print to standard output: write the calibration to a file, or drop --json"
        );
    }
    if let Some(d) = &args.plots {
        guard.check_folder(d)?;
    }
    let mut request = CalibrationRequest::new(args.settings()?);
    request.read = args.read.settings()?;
    request.check = args.check.clone();
    request.noise_from = args.noise_from.clone();
    request.accel_calibration = args.accel_calib.clone();
    request.add_to = args.add_to.clone();
    request.device = args.device.clone();
    request.comment = args.comment.clone();
    let settings = &request.settings;
    let sensor = settings.sensor;
    let single_md =
        settings.inputs == [InputKind::Mean] && !settings.methods.iter().any(|m| m.from_motions());
    let bar = crate::progress::bar(quiet);
    let cb =
        |table: &str, done: u64, total: u64| crate::progress::advance(&bar, table, done, total);
    let spin = crate::progress::spinner(
        quiet || single_md,
        &format!("{} fits", settings.methods.len() * settings.inputs.len()),
    );
    let started = std::time::Instant::now();
    let outcome = request
        .run(&args.log, Some(&cb))
        .map_err(|e| crate::input::reading(e, &args.log))?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let (rec, run) = (&outcome.recording, &outcome.calibrated);
    if verbose {
        let n: usize = rec.log.streams.values().map(|s| s.len()).sum();
        let rm = &rec.analysis.segmentation.removed;
        errln!(
            "read {n} samples in {} streams; {} excluded stretches; {} findings",
            rec.log.streams.len(),
            rec.analysis.excluded.len(),
            rec.analysis.findings.len()
        );
        errln!(
            "poses: the accelerometer was still in {} spans; {} fell in excluded stretches, {} were shorter than {} s after trimming: {} accelerometer segments; the gyroscope moved in {} of them: {} segments with both still; {} {sensor} poses used",
            rm.still_spans,
            rm.by_exclusions,
            rm.too_short,
            args.read.detect.min_duration,
            rec.analysis.segmentation.accel_segments.len(),
            rm.gyroscope_moving,
            rec.analysis.segmentation.segments.len(),
            rec.poses(sensor).len()
        );
    }
    if let Some(s) = spin {
        s.finish_and_clear();
    }
    if verbose {
        errln!(
            "reference {} ({}); {} fits in {:.1} ms",
            run.report
                .reference_magnitude
                .map_or("-".to_string(), |r| r.to_string()),
            run.report.reference_source,
            run.report.fits.len(),
            started.elapsed().as_secs_f64() * 1e3
        );
        for e in &run.report.exclusions {
            errln!(
                "excluded {:.1}-{:.1} s ({}{})",
                e.start_s,
                e.end_s,
                e.reason,
                e.stream
                    .as_ref()
                    .map(|s| format!(", {s}"))
                    .unwrap_or_default()
            );
        }
    }
    let mut notes: Vec<String> = run
        .report
        .warnings
        .iter()
        .map(crate::hint::warning_line)
        .collect();
    if !verbose && let Some(line) = exclusion_summary(&rec.analysis.excluded) {
        notes.push(line);
    }
    notes.extend(
        run.report
            .findings
            .iter()
            .map(|f| format!("log finding: {f}")),
    );
    if !quiet {
        for w in &notes {
            errln!("warning: {w}");
        }
    }
    if let Some(dir) = &args.plots {
        crate::plots::write_all(guard, dir, run)
            .with_context(|| format!("writing plots to {}", dir.display()))?;
        if !quiet {
            errln!("plots written to {}", dir.display());
        }
    }
    if let Some(path) = &args.report {
        let page = run.html(rec, &crate::output::provenance(&args.log)?)?;
        crate::output::write_bytes(guard, path, page.as_bytes())?;
        if !quiet {
            errln!("report written to {}", path.display());
        }
    }
    let best = match run.report.preferred() {
        Ok(best) => best,
        Err(e) => {
            print_results(args, run, quiet, guard.stdout_taken())?;
            if let [only] = &run.report.fits[..]
                && only.method.from_motions()
                && let Some(e) = &only.error
            {
                return Err(anyhow::Error::new(e.clone())
                    .context(format!("the {} method could not run", only.method)));
            }
            return Err(e.into());
        }
    };
    if let Some(out) = &args.out {
        let dev = outcome.device_file()?;
        crate::output::write_bytes(guard, out, dev.to_json().as_bytes())?;
        if !quiet {
            errln!(
                "wrote the {}/{} {sensor} calibration to {}",
                best.method,
                best.input,
                out.display()
            );
        }
    }
    print_results(args, run, quiet, guard.stdout_taken())
}

/// The table or the JSON report on standard output (after the files: a reader that closes
/// the pipe early costs no output file).
fn print_results(
    args: &CalibrateArgs,
    run: &Calibrated,
    quiet: bool,
    stdout_taken: bool,
) -> Result<()> {
    if stdout_taken {
        // `--out -`: the file is what standard output carries.
        return Ok(());
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&run.report)?)
    } else {
        out!("{}", crate::hint::table(&run.report, !quiet))
    }
}

/// One line for the excluded stretches: how many, of which kinds, how long in all.
fn exclusion_summary(excluded: &[imu_calibrate::io::Excluded]) -> Option<String> {
    if excluded.is_empty() {
        return None;
    }
    let mut kinds: std::collections::BTreeMap<String, usize> = Default::default();
    for e in excluded {
        *kinds.entry(e.reason.to_string()).or_default() += 1;
    }
    let seconds: f64 = imu_calibrate::io::merged_spans(excluded)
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
