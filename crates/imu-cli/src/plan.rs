//! `imu-calib plan`: the next attitudes to record for MP, with the stds they lead to; with
//! `--follow`, a guided recording: each pose reported as it finishes, the next one asked
//! for, and the calibration at the end.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use imu_calibrate::plan::{GroupTargets, Plan, PlanRequest};
use imu_calibrate::{ErrorModel, ReadSettings, Recording, SensorKind};

use crate::{errln, out, outln};

/// Arguments of `plan`.
#[derive(Args, Debug)]
pub struct PlanArgs {
    /// A log recorded so far (its still poses count); without it, a session from scratch.
    #[arg(conflicts_with = "follow")]
    pub log: Option<PathBuf>,
    /// Guide a recording: follow this log while a logger writes it (a file, checked every
    /// --poll seconds for what it has new, or `-`: a text stream on standard input, e.g.
    /// `t,ax,ay,az` lines after a header line or with --columns), report each still pose as
    /// it finishes, and a disturbed one at once, ask for the next attitude until the targets
    /// (or --count) are met, then calibrate. Standard input is not stored: pipe it through
    /// `tee` to keep the recording.
    #[arg(long, help_heading = "Guided recording")]
    pub follow: Option<PathBuf>,
    /// With --follow FILE: seconds between reads of the file.
    #[arg(long, default_value_t = 1.0, help_heading = "Guided recording", value_parser = crate::input::positive_up_to(60.0))]
    pub poll: f64,
    /// With --follow FILE: stop when the file has not grown for this many seconds.
    #[arg(long, default_value_t = 60.0, help_heading = "Guided recording", value_parser = crate::input::positive_up_to(86400.0))]
    pub idle: f64,
    /// With --follow: still again at the same attitude within this many seconds means the
    /// pose was disturbed (a tap), not left.
    #[arg(long, default_value_t = 3.0, help_heading = "Guided recording", value_parser = crate::input::positive_up_to(60.0))]
    pub settle: f64,
    /// The sensor: `accel` (the attitudes for MP) or `gyro` (the turns between still poses
    /// for `calibrate --method rotations`, from scratch).
    #[arg(long, value_enum, default_value = "accel")]
    pub sensor: SensorKind,
    /// With --sensor gyro: the gyroscope's noise, rad/s per sample (a phone's: about 0.003).
    #[arg(long, default_value_t = 0.003, help_heading = "Gyroscope turns (--sensor gyro)", value_parser = crate::input::positive_up_to(10.0))]
    pub gyro_noise: f64,
    /// With --sensor gyro: the gyroscope's sample rate, Hz.
    #[arg(long, default_value_t = 100.0, help_heading = "Gyroscope turns (--sensor gyro)", value_parser = crate::input::positive_up_to(1e5))]
    pub gyro_rate: f64,
    /// With --sensor gyro: how fast the device is turned, rad/s (keep it well inside the
    /// gyroscope's range).
    #[arg(long, default_value_t = 1.0, help_heading = "Gyroscope turns (--sensor gyro)", value_parser = crate::input::positive_up_to(30.0))]
    pub turn_rate: f64,
    /// Error model: 9 or 12 (12's rotation is not observable from magnitudes and stays
    /// undetermined).
    #[arg(long, value_enum, default_value = "9")]
    pub model: ErrorModel,
    /// At most this many further poses (1 to 1000).
    #[arg(long = "count", default_value_t = 12, value_parser = crate::input::count_in(1, 1000))]
    pub poses: usize,
    /// Stop when every std is at most its group's target, e.g.
    /// `bias=0.002,scale=0.0005,misalignment=0.0005`, in the readings' units (for raw counts:
    /// counts for the bias, counts per m/s^2 for scale and misalignment); the next
    /// pose is then the one that lowers the worst std/target most.
    #[arg(long, value_parser = target_std_arg)]
    pub target_std: Option<GroupTargets>,
    /// Leave out the attitudes that balance on a corner (they need a jig).
    #[arg(long)]
    pub avoid_hard: bool,
    /// Noise std of one sample per axis, in the sensor's units (default: from the log's
    /// poses, else 0.01 m/s^2, a phone's).
    #[arg(long = "sample-std", value_parser = crate::input::positive_up_to(1e6))]
    pub noise: Option<f64>,
    /// Samples per planned pose (default 500: 5 s at 100 Hz; at most 1e8).
    #[arg(long, default_value_t = 500, value_parser = crate::input::count_in(1, 100_000_000))]
    pub samples: usize,
    /// Local gravity in m/s^2, up to 100 (default 9.80665 without a log).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::input::positive_up_to(100.0))]
    pub gravity: Option<f64>,
    /// Print the plan as JSON (with --follow: one JSON object a line, each pose event and
    /// plan, then the calibration report).
    #[arg(long)]
    pub json: bool,
    #[command(flatten, next_help_heading = "Reading the log")]
    pub source: crate::input::SourceArgs,
    #[command(flatten, next_help_heading = "Reading the log")]
    pub detect: crate::input::DetectArgs,
}

fn target_std_arg(s: &str) -> std::result::Result<GroupTargets, String> {
    s.parse()
        .map_err(|e: imu_calibrate::CalibrateError| e.to_string())
}

fn model_of(a: &PlanArgs) -> Result<ErrorModel> {
    if a.poses == 0 || a.samples == 0 {
        bail!("plan: --count and --samples must be at least 1");
    }
    match a.model {
        ErrorModel::BiasOnly => {
            bail!("plan: --model bias: a plan is for scale and misalignment; use 9 or 12")
        }
        m => Ok(m),
    }
}

/// How to read the log: the shared reading and detection flags.
pub(crate) fn read_settings(a: &PlanArgs) -> Result<ReadSettings> {
    let mut s = a.source.settings()?;
    s.analysis = a.detect.analysis();
    Ok(s)
}

/// The planner's request from the flags.
pub(crate) fn plan_request(a: &PlanArgs, model: ErrorModel) -> Result<PlanRequest> {
    let mut req = PlanRequest::new(model);
    req.gravity_mps2 = a.gravity;
    req.sample_noise = a.noise;
    req.samples_per_pose = a.samples;
    req.poses = a.poses;
    req.avoid_hard = a.avoid_hard;
    req.targets = a.target_std.map(|t| t.per_parameter(model));
    Ok(req)
}

/// Runs `plan`.
pub fn run(a: &PlanArgs, quiet: bool) -> Result<()> {
    let model = model_of(a)?;
    if a.sensor == SensorKind::Gyroscope {
        return turns(a, model);
    }
    if let Some(src) = &a.follow {
        return crate::follow::run(a, model, src, quiet);
    }
    let rec = match &a.log {
        Some(path) => Some(
            Recording::read(path, &read_settings(a)?)
                .with_context(|| format!("reading {}", path.display()))?,
        ),
        None => None,
    };
    let after = imu_calibrate::plan::plan_after(rec.as_ref(), None, &plan_request(a, model)?)?;
    if !quiet {
        for w in &after.warnings {
            errln!("plan: {}", crate::hint::warning_line(w));
        }
    }
    let (p, recorded) = (after.plan, after.recorded);
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&p)?)
    } else {
        let counts = rec.as_ref().is_some_and(|r| {
            r.input_unit(imu_calibrate::SensorKind::Accelerometer)
                == imu_calibrate::InputUnit::Counts
        });
        print_plan(&p, recorded, counts)
    }
}

fn print_plan(p: &Plan, recorded: usize, counts: bool) -> Result<()> {
    let units = if counts {
        "counts and counts per m/s^2"
    } else {
        "m/s^2 and 1"
    };
    outln!(
        "poses recorded: {recorded}; worst predicted std now (bias, scale, misalignment; in {units}):"
    )?;
    outln!("     {}\n", p.group_worst(&p.std_now))?;
    out!("{}", p.table(recorded))?;
    match p.targets_met {
        Some(true) => outln!("\ntargets met."),
        Some(false) => {
            outln!("\ntargets not met within the poses asked for: ask for more (--count).")
        }
        None => Ok(()),
    }
}

/// `plan --sensor gyro`: the turns for the rotation method.
fn turns(a: &PlanArgs, model: ErrorModel) -> Result<()> {
    if a.log.is_some() || a.follow.is_some() {
        bail!(
            "plan --sensor gyro plans a session from scratch; it does not read a log yet (drop the log, or plan the accelerometer)"
        );
    }
    let g = a.gravity.unwrap_or(imu_calibrate::STANDARD_GRAVITY_MPS2);
    let mut noise = imu_calibrate::TurnNoise::new(
        a.noise.unwrap_or(0.01),
        a.samples,
        g,
        a.gyro_noise,
        a.gyro_rate,
    );
    noise.turn_rate_radps = a.turn_rate;
    let targets = a.target_std.map(|t| t.per_parameter(model)[3..].to_vec());
    let p = imu_calibrate::plan::plan_turns(model, &noise, a.poses, targets.as_deref())?;
    if a.json {
        return outln!("{}", serde_json::to_string_pretty(&p)?);
    }
    outln!(
        "turns for `calibrate --sensor gyro --method rotations` ({model} model): start {}; hold each pose still, then turn at about {} rad/s",
        p.start.words,
        a.turn_rate
    )?;
    outln!()?;
    out!("{}", p.table())?;
    let determined = p.determined_after();
    match determined {
        Some(k) => outln!("\nevery scale and misalignment is determined after {k} turns."),
        None => outln!(
            "\nnot every scale and misalignment is determined within these turns: ask for more (--count)."
        ),
    }?;
    match p.targets_met {
        Some(true) => outln!("targets met."),
        Some(false) => {
            outln!("targets not met within the turns asked for: ask for more (--count).")
        }
        None => Ok(()),
    }
}
