//! `imu-calib denoise`: wavelet denoising of a log's inertial streams, or of text columns.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;
use imu_calibrate::denoise::{denoise_log, denoise_table};
use imu_calibrate::rewrite::rewrite_log;
use imu_calibrate::wavelet::DenoiseOptions;

use crate::calibrate::WaveletArgs;
use crate::input::LogArgs;
use crate::outln;
use crate::output::Guard;

/// Arguments of `denoise`.
#[derive(Args, Debug)]
pub struct DenoiseArgs {
    /// The log (omit with --text).
    pub log: Option<PathBuf>,
    /// Denoise the numeric columns of a text file instead (separated by commas, semicolons,
    /// tabs or spaces; an optional header line is kept; written back with the same
    /// separator).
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

/// Denoises a text table into `out`; each column's threshold.
fn denoise_text(
    guard: &mut Guard,
    input: &Path,
    out: &Path,
    opts: &DenoiseOptions,
) -> Result<Vec<f64>> {
    let bytes = crate::output::read_input(input)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        anyhow::anyhow!(
            "{}: not UTF-8 text (invalid byte at byte offset {at}); convert it to UTF-8",
            input.display()
        )
    })?;
    let table = denoise_table(&input.display().to_string(), &text, opts)?;
    crate::output::write_bytes(guard, out, table.text.as_bytes())?;
    Ok(table.thresholds)
}

/// Runs `denoise`.
pub fn run(args: &DenoiseArgs, quiet: bool, guard: &mut Guard) -> Result<()> {
    guard.maybe_input(args.text.as_deref());
    if let Some(l) = &args.log {
        args.read.inputs(l, guard);
    }
    guard.check(&args.out)?;
    let opts = args.wavelet.options()?;
    if let Some(t) = &args.text {
        let th = denoise_text(guard, t, &args.out, &opts)?;
        for (i, t) in th.iter().enumerate() {
            // With `--out -` the denoised table is standard output: the notes go to stderr.
            if guard.stdout_taken() {
                crate::errln!("column {}: threshold {t}", i + 1);
            } else {
                outln!("column {}: threshold {t}", i + 1)?;
            }
        }
        return Ok(());
    }
    let Some(path) = &args.log else {
        bail!("give a LOG or --text FILE")
    };
    let mut lines = Vec::new();
    let settings = args.read.source.settings()?;
    let bar = crate::progress::bar(quiet);
    let cb =
        |table: &str, done: u64, total: u64| crate::progress::advance(&bar, table, done, total);
    let mut left_out = Vec::new();
    crate::output::write(guard, &args.out, |tmp| {
        let kind = crate::apply::output_kind(&args.out);
        let written = rewrite_log(path, &settings, tmp, kind, Some(&cb), |log, units| {
            let mut updated = Vec::new();
            for d in denoise_log(log, units, &opts)? {
                for (axis, r) in ["x", "y", "z"].iter().zip(d.reports.iter()) {
                    lines.push(format!(
                        "{} {axis}: {} levels, sigma {:.6e} {unit}, threshold {:.6e} {unit} ({} {})",
                        d.kind,
                        r.level,
                        r.sigma[0],
                        r.thresholds[0],
                        opts.wavelet,
                        opts.rule,
                        unit = d.unit,
                    ));
                }
                updated.push(d.kind);
            }
            Ok(updated)
        })?;
        left_out = written.left_out;
        Ok(())
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    crate::apply::note_left_out(&args.out, &left_out, quiet);
    for l in lines {
        if guard.stdout_taken() {
            crate::errln!("{l}");
        } else {
            outln!("{l}")?;
        }
    }
    Ok(())
}
