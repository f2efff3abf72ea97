//! `imu-calib`: calibrate a phone's accelerometer and gyroscope from a static recording.
//!
//! The binary composes the library crates (imu-io-oars reads and segments, imu-wavelet
//! denoises, imu-lsq estimates, imu-model holds the calibration) and holds no numerics of
//! its own.

mod allan;
mod apply;
mod calibrate;
mod denoise;
mod input;
mod inspect;
mod plots;
mod progress;
mod report;
mod rotations;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Calibrate a MEMS IMU (a phone's accelerometer and gyroscope) from static poses.
#[derive(Parser, Debug)]
#[command(name = "imu-calib", version, about, long_about = None, propagate_version = true)]
struct Cli {
    /// Print only the results (no warnings, no progress).
    #[arg(short, long, global = true)]
    quiet: bool,
    /// Print more detail on stderr (poses found, exclusions, time per method).
    #[arg(short, long, global = true)]
    verbose: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Show the streams, rates, gaps, excluded stretches, static segments and local gravity
    /// of a log.
    #[command(
        after_help = "Example:\n  imu-calib inspect fixtures/example.sqlite\n  imu-calib inspect ../shared/data/imu_tk_xsens/xsens_acc.txt --format text --columns t,ax,ay,az"
    )]
    Inspect(inspect::InspectArgs),
    /// Estimate bias, scale and misalignment with SPS, RLS and/or MP.
    #[command(
        after_help = "Example:\n  imu-calib calibrate fixtures/example.sqlite --sensor accel --method all --input all\n  imu-calib calibrate fixtures/example.sqlite --sensor accel --out accel.json"
    )]
    Calibrate(calibrate::CalibrateArgs),
    /// Correct a log with a calibration.
    #[command(
        after_help = "Example:\n  imu-calib apply accel.json fixtures/example.sqlite --out corrected.sqlite"
    )]
    Apply(apply::ApplyArgs),
    /// Noise of a still recording: Allan deviation, white noise, bias instability, random walk.
    #[command(
        after_help = "Example:\n  imu-calib allan still.sqlite --sensor gyro --plot adev.svg --kalibr imu.yaml"
    )]
    Allan(allan::AllanArgs),
    /// Wavelet-denoise a log's inertial streams, or the numeric columns of a CSV file.
    #[command(
        after_help = "Example:\n  imu-calib denoise fixtures/example.sqlite --out denoised.sqlite --wavelet db4\n  imu-calib denoise --text in.csv --out out.csv --wavelet sym8 --threshold hard"
    )]
    Denoise(denoise::DenoiseArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let quiet = cli.quiet;
    let r = match &cli.command {
        Command::Inspect(a) => inspect::run(a, quiet),
        Command::Calibrate(a) => calibrate::run(a, quiet, cli.verbose && !quiet),
        Command::Apply(a) => apply::run(a, quiet),
        Command::Denoise(a) => denoise::run(a, quiet),
        Command::Allan(a) => allan::run(a, quiet),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
