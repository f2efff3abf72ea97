//! `cargo xtask`: maintainers' tasks for imu-calib.
//!
//! Run `cargo xtask --help` for the list (and `cargo xtask TASK --help` for a task's flags). The tidy checks live in `tests/it/tidy.rs` and run with
//! `cargo test`.

mod peers;
mod peers_ros;
mod report;
mod screenshot;
mod synth;

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};
use imu_model::nalgebra::Rotation3;
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use serde_json::json;
use synth::{Faults, Scenario, SensorSim, Site};

/// The allocator of the `imu-calib` binary, so that the peers' in-process timings are those
/// of the binary users run.
#[global_allocator]
static ALLOCATOR: imu_calibrate::alloc::HugePageAlloc = imu_calibrate::alloc::HugePageAlloc;

/// Maintainers' tasks for imu-calib.
#[derive(Parser, Debug)]
#[command(name = "cargo xtask", bin_name = "cargo xtask", about, long_about = None)]
struct Xtask {
    #[command(subcommand)]
    task: Task,
}

#[derive(Subcommand, Debug)]
enum Task {
    /// Write a simulated phone log and its truth (FILE.truth.json beside it).
    Synth(SynthArgs),
    /// Regenerate docs/report.md (simulated sessions and the real imu_tk set).
    Report(ReportArgs),
    /// Our MP, SPS, denoise and Allan against scipy, the imu-calib crate, imucal, PyWavelets
    /// and allantools (a local venv from PyPI), timed in one run on the same data: the peers
    /// section of docs/benchmarks.md.
    Peers,
    /// Reading ROS bags (ROS 1, ROS 2 SQLite and MCAP; three hours at 200 Hz) against the
    /// rosbags Python reader and the same samples in an OARS log, with peak memory: the ROS
    /// section of docs/benchmarks.md.
    PeersRos,
    /// Regenerate fixtures/example.sqlite, example-check.sqlite and example.truth.json.
    Example,
    /// Take docs/report.png, the README's picture of the example's HTML report, in headless
    /// Chromium (needs Debian's chromium and a Python with Pillow); the page is checked in
    /// the browser first.
    Screenshot(ScreenshotArgs),
    /// Regenerate crates/imu-wavelet/src/filters.rs from PyWavelets (needs python3 and
    /// PyWavelets).
    GenWavelets,
    /// Regenerate the reference fixtures under fixtures/ (needs python3 with numpy, scipy,
    /// PyWavelets, imucal, allantools).
    Fixtures,
    /// Before a release: every library crate packaged and built as crates.io builds it
    /// (`cargo publish --workspace --dry-run` in a fresh target directory) and the Python
    /// wheel built as users' wheels are (profile `wheel`; needs maturin on PATH). Takes several minutes; `.ci/run` runs
    /// the quick part (`cargo package --no-verify`) on every change.
    ReleaseCheck,
}

/// The scenarios of `synth`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ScenarioArg {
    /// The six faces (levelling error --level-deg) and --poses edges and corners.
    Session,
    /// The six faces of the six-position test.
    Sps,
    /// --poses edges, corners and faces.
    Mp,
    /// --poses random attitudes, for check data.
    Check,
    /// One attitude, flat (z up), for --still seconds: a still log, for `allan`.
    Still,
}

#[derive(Args, Debug)]
struct SynthArgs {
    /// Which attitudes.
    #[arg(long, value_enum, default_value_t = ScenarioArg::Session)]
    scenario: ScenarioArg,
    /// The random seed (the same seed gives the same log).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The log to write (an existing one is replaced: a maintainers' tool).
    #[arg(long, default_value = "synth.sqlite")]
    out: PathBuf,
    /// Attitudes besides the faces (default: 6 for check, else 18).
    #[arg(long)]
    poses: Option<usize>,
    /// Levelling error of the faces, degrees.
    #[arg(long, default_value_t = 0.3)]
    level_deg: f64,
    /// Seconds still in each pose.
    #[arg(long, default_value_t = 8.0)]
    still: f64,
    /// Seconds of each turn between poses.
    #[arg(long, default_value_t = 2.0)]
    turn: f64,
    /// Seconds still before the first pose.
    #[arg(long, default_value_t = 0.0)]
    initial_still: f64,
    /// True parameters (and noise, bias walk, rate) from a TOML file.
    #[arg(long)]
    truth: Option<PathBuf>,
    /// Rows of NaN values to add.
    #[arg(long, default_value_t = 0)]
    nan: usize,
    /// Rows repeating a timestamp to add.
    #[arg(long, default_value_t = 0)]
    dup: usize,
    /// A screen-off stretch in the middle.
    #[arg(long)]
    screen_off: bool,
    /// Mark the screen-off stretch with events.
    #[arg(long)]
    mark_events: bool,
    /// Write the accelerometer in raw counts (415 counts per m/s^2 around 33000).
    #[arg(long)]
    counts: bool,
}

#[derive(Args, Debug)]
struct ReportArgs {
    /// The simulated sessions' seed.
    #[arg(long, conflicts_with = "check")]
    seed: Option<u64>,
    /// Monte Carlo runs (400 takes about a minute in release).
    #[arg(long, conflicts_with = "check")]
    monte_carlo: Option<u64>,
    /// Seeds of the sweep.
    #[arg(long, conflicts_with = "check")]
    sweep_seeds: Option<u64>,
    /// Fail when the committed file (default settings) is not what the code produces now.
    #[arg(long)]
    check: bool,
}

#[derive(Args, Debug)]
struct ScreenshotArgs {
    /// Fail when docs/report.png shows another page than the code makes now (no browser).
    #[arg(long)]
    check: bool,
    /// The Python to run the browser script with (it needs Pillow).
    #[arg(long, default_value = "python3")]
    python: String,
    /// Chromium.
    #[arg(long, default_value = "/usr/bin/chromium")]
    chromium: String,
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

fn python(script: &str) -> Result<()> {
    let path = root().join(script);
    let status = Command::new("python3")
        .arg(&path)
        .current_dir(root())
        .status()
        .with_context(|| format!("running python3 {}: is python3 on PATH?", path.display()))?;
    if !status.success() {
        bail!(
            "{} failed ({status}); install its Python packages (see the script's docstring)",
            path.display()
        );
    }
    Ok(())
}

fn main() -> Result<()> {
    match Xtask::parse().task {
        Task::GenWavelets => {
            python("crates/imu-wavelet/scripts/generate_filters.py")?;
            let status = Command::new("cargo")
                .args(["fmt", "-p", "imu-wavelet"])
                .current_dir(root())
                .status()?;
            if !status.success() {
                bail!("cargo fmt failed");
            }
            Ok(())
        }
        Task::Synth(a) => synth_cmd(&a),
        Task::Example => example(),
        Task::Screenshot(a) => screenshot::run(&root(), a.check, &a.python, &a.chromium),
        Task::Peers => peers::run(&root()),
        Task::PeersRos => peers_ros::run(&root()),
        Task::Report(a) => report_cmd(&a),
        Task::ReleaseCheck => release_check(),
        Task::Fixtures => {
            for s in [
                "fixtures/gauss_helmert/generate.py",
                "fixtures/wavelet/generate.py",
                "fixtures/imu_tk_xsens/generate.py",
                "fixtures/imucal/generate.py",
                "fixtures/allan/generate.py",
                "fixtures/allan/generate_edf.py",
                "fixtures/ros/generate.py",
            ] {
                python(s)?;
            }
            Ok(())
        }
    }
}

/// Runs `cargo` (or another program) in the workspace root, failing on a non-zero exit.
fn run(program: &str, args: &[&str]) -> Result<()> {
    println!("== {program} {}", args.join(" "));
    let status = Command::new(program)
        .args(args)
        .current_dir(root())
        .status()
        .with_context(|| format!("running {program}: is it on PATH?"))?;
    if !status.success() {
        bail!("{program} {} failed ({status})", args.join(" "));
    }
    Ok(())
}

fn release_check() -> Result<()> {
    // A target directory of its own, new each time: cargo extracts the packaged crates from
    // a temporary registry under it into CARGO_HOME, keyed by that registry's path, and
    // never extracts them again, so a path used before would verify an earlier packaging.
    let target = tempfile::tempdir()?;
    let target_dir = target.path().to_string_lossy().into_owned();
    run(
        "cargo",
        &[
            "publish",
            "--workspace",
            "--dry-run",
            "--target-dir",
            &target_dir,
        ],
    )?;
    run(
        "maturin",
        &[
            "build",
            // The profile users' wheels are built with (pyproject.toml: no debug info,
            // stripped).
            "--profile",
            "wheel",
            "--manifest-path",
            "crates/imu-py/Cargo.toml",
            "--out",
            &format!("{target_dir}/wheels"),
        ],
    )?;
    println!("release check passed");
    Ok(())
}

fn report_cmd(args: &ReportArgs) -> Result<()> {
    let path = root().join("docs/report.md");
    let check = args.check;
    let figures = root().join("docs/figures");
    if !check {
        std::fs::create_dir_all(&figures)?;
    }
    // --check regenerates the text only, with the defaults, as the committed file does; the
    // figures are written by the full run.
    let d = report::Settings::default();
    let settings = report::Settings {
        seed: args.seed.unwrap_or(d.seed),
        monte_carlo: args.monte_carlo.unwrap_or(d.monte_carlo),
        sweep_seeds: args.sweep_seeds.unwrap_or(d.sweep_seeds),
    };
    let text = report::generate(&root(), &settings, (!check).then_some(figures.as_path()))?;
    if check {
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        if let Some((i, (a, b))) = committed
            .lines()
            .zip(text.lines())
            .enumerate()
            .find(|(_, (a, b))| a != b)
        {
            bail!(
                "docs/report.md is stale at line {}:\n  committed: {a}\n  now:       {b}\nrun `cargo xtask report`",
                i + 1
            );
        }
        if committed.lines().count() != text.lines().count() {
            bail!("docs/report.md is stale (length differs); run `cargo xtask report`");
        }
        println!("docs/report.md is current");
        return Ok(());
    }
    std::fs::write(&path, text)?;
    println!("wrote {}", path.display());
    Ok(())
}

fn site() -> Site {
    Site {
        latitude_deg: 35.7025,
        longitude_deg: 51.3961,
        height_m: 1190.0,
    }
}

/// The attitudes of a scenario.
fn attitudes(
    scenario: &str,
    poses: usize,
    level_deg: f64,
    rng: &mut ChaCha12Rng,
) -> Result<Vec<Rotation3<f64>>> {
    let faces: Vec<Rotation3<f64>> = (0..6)
        .map(|k| synth::face_attitude(k / 2, if k % 2 == 0 { 1.0 } else { -1.0 }))
        .collect();
    let cube = synth::cube_attitudes();
    // Edges and corners: the cube attitudes that are not faces.
    let others: Vec<Rotation3<f64>> = cube
        .into_iter()
        .filter(|r| {
            let up = r.inverse() * imu_model::nalgebra::Vector3::z();
            up.iter().filter(|c| c.abs() > 1e-9).count() > 1
        })
        .collect();
    Ok(match scenario {
        "still" => vec![faces[4]],
        "sps" => faces
            .iter()
            .map(|r| synth::perturb(r, level_deg, rng))
            .collect(),
        "mp" => others
            .iter()
            .chain(faces.iter())
            .take(poses)
            .map(|r| synth::perturb(r, 3.0, rng))
            .collect(),
        "session" => {
            let mut v: Vec<Rotation3<f64>> = faces
                .iter()
                .map(|r| synth::perturb(r, level_deg, rng))
                .collect();
            v.extend(
                others
                    .iter()
                    .take(poses)
                    .map(|r| synth::perturb(r, 3.0, rng)),
            );
            v
        }
        "check" => (0..poses)
            .map(|_| synth::perturb(&Rotation3::identity(), 60.0, rng))
            .collect(),
        other => bail!("unknown scenario `{other}`; use session, sps, mp or check"),
    })
}

fn truth_json(
    seed: u64,
    scenario: &str,
    sc: &Scenario,
    accel: &SensorSim,
    gyro: &SensorSim,
    faults: &Faults,
) -> Result<serde_json::Value> {
    let s = site();
    let g = imu_model::normal_gravity_mps2(s.latitude_deg, s.height_m)?;
    let params =
        |c: &imu_model::Calibration, m: imu_model::ErrorModel| -> Result<serde_json::Value> {
            let v = c.params(m)?;
            Ok(m.param_names()
                .iter()
                .zip(v)
                .map(|(k, v)| (k.to_string(), json!(v)))
                .collect::<serde_json::Map<_, _>>()
                .into())
        };
    Ok(json!({
        "generator": "cargo xtask synth (xtask/src/synth.rs)",
        "seed": seed, "scenario": scenario, "site": s, "gravity_mps2": g,
        "poses": sc.attitudes.len(), "still_s": sc.still_s, "turn_s": sc.turn_s, "initial_still_s": sc.initial_still_s,
        "accel": {"model": accel.truth.smallest_model(), "parameters": params(&accel.truth, accel.truth.smallest_model())?, "sim": accel},
        "gyro": {"model": gyro.truth.smallest_model(), "parameters": params(&gyro.truth, gyro.truth.smallest_model())?, "sim": gyro},
        "faults": faults,
    }))
}

fn write_synth(
    out: &Path,
    seed: u64,
    scenario: &str,
    sc: &Scenario,
    accel: &SensorSim,
    gyro: &SensorSim,
    faults: &Faults,
) -> Result<()> {
    if out.exists() {
        std::fs::remove_file(out).with_context(|| format!("removing the old {}", out.display()))?;
    }
    let log = synth::simulate_log(sc, &site(), accel, gyro, faults, seed)?;
    imu_io_oars::write_oars(out, &log)?;
    let truth = truth_json(seed, scenario, sc, accel, gyro, faults)?;
    let tpath = out.with_extension("truth.json");
    std::fs::write(&tpath, serde_json::to_string_pretty(&truth)? + "\n")?;
    println!(
        "wrote {} ({} accel, {} gyro samples) and {}",
        out.display(),
        log.streams.values().next().map(|s| s.len()).unwrap_or(0),
        log.streams.values().nth(1).map(|s| s.len()).unwrap_or(0),
        tpath.display()
    );
    Ok(())
}

fn synth_cmd(args: &SynthArgs) -> Result<()> {
    let scenario = match args.scenario {
        ScenarioArg::Session => "session",
        ScenarioArg::Sps => "sps",
        ScenarioArg::Mp => "mp",
        ScenarioArg::Check => "check",
        ScenarioArg::Still => "still",
    };
    let poses = args
        .poses
        .unwrap_or(if scenario == "check" { 6 } else { 18 });
    let mut rng = ChaCha12Rng::seed_from_u64(args.seed ^ 0x5eed);
    let sc = Scenario {
        attitudes: attitudes(scenario, poses, args.level_deg, &mut rng)?,
        still_s: args.still,
        turn_s: args.turn,
        initial_still_s: args.initial_still,
    };
    let mut accel = synth::phone_accel();
    let mut gyro = synth::phone_gyro();
    if let Some(path) = &args.truth {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        truth_from_toml(&text, &mut accel, &mut gyro)
            .with_context(|| path.display().to_string())?;
    }
    if args.counts {
        // Raw-count mode: 33000 counts of offset, 415 counts per m/s^2, 1-count steps.
        accel.truth.m *= 415.0;
        accel.truth.b =
            accel.truth.b * 415.0 + imu_model::nalgebra::Vector3::new(33124.0, 33275.0, 32364.0);
        accel.noise *= 415.0;
        accel.quantum = 1.0;
    }
    let dur = synth::duration(&sc);
    let faults = Faults {
        screen_off: args.screen_off.then_some((dur * 0.4, dur * 0.4 + 4.0)),
        mark_screen_off: args.mark_events,
        nan_rows: args.nan,
        duplicate_rows: args.dup,
    };
    write_synth(&args.out, args.seed, scenario, &sc, &accel, &gyro, &faults)
}

/// The shipped example: a session of the six table-2 faces (0.3 deg levelling error) and 18
/// edges and corners, 5 s still each, a marked screen-off stretch, a few NaN and duplicate
/// rows; and a check log of six random attitudes.
fn example() -> Result<()> {
    let dir = root().join("fixtures");
    let mut rng = ChaCha12Rng::seed_from_u64(2026);
    let sc = Scenario {
        attitudes: attitudes("session", 18, 0.3, &mut rng)?,
        still_s: 5.0,
        turn_s: 1.5,
        initial_still_s: 0.0,
    };
    let faults = Faults {
        screen_off: Some((61.0, 64.0)),
        mark_screen_off: true,
        nan_rows: 3,
        duplicate_rows: 2,
    };
    write_synth(
        &dir.join("example.sqlite"),
        2026,
        "session",
        &sc,
        &synth::phone_accel(),
        &synth::phone_gyro(),
        &faults,
    )?;
    let sc = Scenario {
        attitudes: attitudes("check", 6, 0.0, &mut rng)?,
        still_s: 5.0,
        turn_s: 1.5,
        initial_still_s: 0.0,
    };
    write_synth(
        &dir.join("example-check.sqlite"),
        2027,
        "check",
        &sc,
        &synth::phone_accel(),
        &synth::phone_gyro(),
        &Faults::default(),
    )
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct TruthFile {
    accel: Option<SensorTruth>,
    gyro: Option<SensorTruth>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorTruth {
    /// `bias`, `9` or `12`.
    model: String,
    parameters: std::collections::BTreeMap<String, f64>,
    noise: Option<f64>,
    bias_walk: Option<f64>,
    rate_hz: Option<f64>,
}

/// Reads the true parameters (and optionally noise, bias walk, rate) from TOML:
///
/// ```toml
/// [accel]
/// model = "9"
/// parameters = { bx = 0.05, by = -0.02, bz = 0.1, sx = 0.99, sy = 1.01, sz = 0.98, myx = 0.01, mzx = -0.02, mzy = 0.005 }
/// noise = 0.01
/// [gyro]
/// model = "bias"
/// parameters = { bx = 1e-4, by = 0.0, bz = -2e-4 }
/// ```
fn truth_from_toml(text: &str, accel: &mut SensorSim, gyro: &mut SensorSim) -> Result<()> {
    let t: TruthFile = toml::from_str(text)?;
    for (sec, sim) in [(t.accel, accel), (t.gyro, gyro)] {
        if let Some(sec) = sec {
            let model: imu_model::ErrorModel = sec.model.parse()?;
            sim.truth = imu_model::calibration_from_named(model, &sec.parameters)?;
            if let Some(n) = sec.noise {
                sim.noise = n;
            }
            if let Some(w) = sec.bias_walk {
                sim.bias_walk = w;
            }
            if let Some(r) = sec.rate_hz {
                sim.rate_hz = r;
            }
        }
    }
    Ok(())
}
