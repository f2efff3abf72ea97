//! `imu-calib`: calibrate a phone's accelerometer and gyroscope from a static recording.
//!
//! A front end of `imu-calibrate`, the only crate of ours it depends on: it parses the
//! flags into the library's settings, words the library's hints as flags, prints, and
//! writes every output safely (`output.rs`); it holds no numerics of its own.

mod allan;
mod apply;
mod calibrate;
mod denoise;
mod export;
mod follow;
mod hint;
mod input;
mod inspect;
mod output;
mod plan;
mod plots;
mod progress;

use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

/// Calibrate a MEMS IMU (a phone's accelerometer and gyroscope) from static poses.
#[derive(Parser, Debug)]
#[command(
    name = "imu-calib",
    version,
    about,
    long_about = None,
    propagate_version = true,
    after_help = "Outputs: an existing output file is an error unless --force; an output that is one of the command's inputs (or an input's SQLite -journal, -wal or -shm name), a device, a FIFO or a socket is always refused; a command's outputs are written beside their targets and moved into place together only when the whole command succeeded (none appears after an error or Ctrl-C).\n\nEnvironment: IMU_CALIB_HUGE_PAGES=0 keeps large blocks of memory (a long recording's columns, coefficients, corrections) off the kernel's transparent huge pages, which are otherwise asked for them (fewer page faults; the results are the same)."
)]
struct Cli {
    /// Print only the results (no warnings, no progress).
    #[arg(short, long, global = true)]
    quiet: bool,
    /// Print more detail on stderr (poses found, exclusions, time per method).
    #[arg(short, long, global = true)]
    verbose: bool,
    /// Replace output files that exist already. Without it an existing output is an error.
    /// Either way an output is never one of the command's inputs nor a special file, and a
    /// command's outputs appear complete and together, or not at all.
    #[arg(long, global = true)]
    force: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Show the streams, rates, gaps, excluded stretches, static segments and local gravity
    /// of a log.
    #[command(
        after_help = "Example:\n  imu-calib inspect fixtures/example.sqlite\n  imu-calib inspect fixtures/imu_tk_xsens/acc_static_100.txt --format text --columns _,t,ax,ay,az --units counts"
    )]
    Inspect(inspect::InspectArgs),
    /// Estimate bias, scale and misalignment with SPS, RLS and/or MP.
    #[command(
        after_help = "Example:\n  imu-calib calibrate fixtures/example.sqlite --sensor accel --method all --input all\n  imu-calib calibrate fixtures/example.sqlite --sensor accel --out accel.json"
    )]
    Calibrate(Box<calibrate::CalibrateArgs>),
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
    /// Which attitudes to record next for MP, and the std of every parameter they lead to
    /// (from nothing, or after the poses of a log); with --follow, a guided recording.
    #[command(
        after_help = "Example:\n  imu-calib plan --count 14 --avoid-hard\n  imu-calib plan fixtures/example.sqlite --target-std bias=0.002,scale=0.0005,misalignment=0.0005\n  imu-calib plan --follow session.sqlite --target-std bias=0.002,scale=0.0005,misalignment=0.0005\n  logger | imu-calib plan --follow - --columns t,ax,ay,az --count 14"
    )]
    Plan(Box<plan::PlanArgs>),
    /// Write a calibration in the files other tools read: OpenVINS's kalibr_imu_chain.yaml,
    /// Kalibr's imu.yaml, imucal's JSON.
    #[command(
        after_help = "Example:\n  imu-calib export device.json --to openvins --noise-from imu.yaml --out kalibr_imu_chain.yaml\n  imu-calib export device.json --to imucal --out imucal.json"
    )]
    Export(export::ExportArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell) on stdout.
    #[command(
        after_help = "Example:\n  imu-calib completions bash > ~/.local/share/bash-completion/completions/imu-calib"
    )]
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print the man page (roff) on stdout.
    #[command(after_help = "Example:\n  imu-calib manpage > imu-calib.1 && man ./imu-calib.1")]
    Manpage,
}

/// Long recordings' blocks on transparent huge pages: their first touch mapped 2 MiB at a
/// time (`imu_calibrate::alloc`).
#[global_allocator]
static ALLOCATOR: imu_calibrate::alloc::HugePageAlloc = imu_calibrate::alloc::HugePageAlloc;

fn main() -> ExitCode {
    let cli = Cli::parse();
    output::install_signal_cleanup();
    let quiet = cli.quiet;
    // Every output of the command, committed together once it succeeded.
    let mut outputs = output::Guard::new(cli.force);
    let guard = &mut outputs;
    let r = match &cli.command {
        Command::Inspect(a) => inspect::run(a, quiet, guard),
        Command::Calibrate(a) => calibrate::run(a, quiet, cli.verbose && !quiet, guard),
        Command::Apply(a) => apply::run(a, quiet, guard),
        Command::Denoise(a) => denoise::run(a, quiet, guard),
        Command::Allan(a) => allan::run(a, quiet, guard),
        Command::Export(a) => export::run(a, quiet, guard),
        Command::Plan(a) => plan::run(a, quiet),
        Command::Completions { shell } => {
            let mut buf = Vec::new();
            clap_complete::generate(*shell, &mut Cli::command(), "imu-calib", &mut buf);
            output::print(format_args!("{}", String::from_utf8_lossy(&buf)))
        }
        Command::Manpage => {
            let mut buf = Vec::new();
            match clap_mangen::Man::new(Cli::command()).render(&mut buf) {
                Ok(()) => output::print(format_args!("{}", String::from_utf8_lossy(&buf))),
                Err(e) => Err(e.into()),
            }
        }
    };
    let r = r.and_then(|()| output::commit(outputs));
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(_) if output::interrupted() => {
            // The signal handler removed the outputs under our feet and is about to exit
            // with 130; its exit, not this error, is the command's end.
            loop {
                std::thread::park();
            }
        }
        Err(e) => {
            errln!("error: {}", error_line(&e));
            if let Some(h) = imu_calibrate::hint_of(e.as_ref()) {
                errln!("hint: {}", hint::words(&h));
            }
            ExitCode::from(1)
        }
    }
}

/// The error and its causes on one line, a cause left out where the text before it says it
/// already (the library errors name their source in their own message).
fn error_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if line.contains(&c) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&c);
    }
    line.replace('\n', " ")
}
