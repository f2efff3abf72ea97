//! `imu-calib denoise`: wavelet denoising of a log's inertial streams, or of text columns.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use imu_calibrate::wavelet::{DenoiseOptions, denoise, denoise_xyz};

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

/// The separator of a text table, from its first data line.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Separator {
    Comma,
    Semicolon,
    Tab,
    Space,
}

impl Separator {
    fn of(line: &str) -> Self {
        if line.contains(',') && !line.contains(';') {
            Self::Comma
        } else if line.contains(';') {
            Self::Semicolon
        } else if line.contains('\t') {
            Self::Tab
        } else {
            Self::Space
        }
    }
    fn split(self, line: &str) -> Vec<&str> {
        match self {
            Self::Comma => line.split(',').map(str::trim).collect(),
            Self::Semicolon => line.split(';').map(str::trim).collect(),
            Self::Tab => line.split('\t').map(str::trim).collect(),
            Self::Space => line.split_whitespace().collect(),
        }
    }
    fn join(self) -> &'static str {
        match self {
            Self::Comma => ",",
            Self::Semicolon => ";",
            Self::Tab => "\t",
            Self::Space => " ",
        }
    }
}

/// The columns of a text table, with its header line (if any) and separator.
fn read_table(input: &Path) -> Result<(Option<String>, Separator, Vec<Vec<f64>>)> {
    let bytes = crate::output::read_input(input)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        anyhow::anyhow!(
            "{}: not UTF-8 text (invalid byte at byte offset {at}); convert it to UTF-8",
            input.display()
        )
    })?;
    let text = text
        .trim_start_matches('\u{feff}')
        .replace("\r\n", "\n")
        .replace('\r', "\n");
    let mut header: Option<String> = None;
    let mut sep: Option<Separator> = None;
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let s = *sep.get_or_insert_with(|| Separator::of(line));
        let fields = s.split(line);
        let bad = fields.iter().position(|f| f.parse::<f64>().is_err());
        match bad {
            Some(_) if header.is_none() && cols.is_empty() => header = Some(line.to_string()),
            Some(c) => {
                let f = fields[c];
                let hint = if f.contains(',') && s != Separator::Comma {
                    " (decimal commas are not read: use a decimal point)"
                } else {
                    ""
                };
                bail!(
                    "{}:{}: column {}: `{f}` is not a number{hint}",
                    input.display(),
                    i + 1,
                    c + 1
                );
            }
            None => {
                if cols.is_empty() {
                    cols = vec![Vec::new(); fields.len()];
                    if header
                        .as_deref()
                        .is_some_and(|h| s.split(h).len() != fields.len())
                    {
                        // The first line has another number of fields: a separator mismatch.
                        bail!(
                            "{}:{}: {} {:?}-separated fields, the header line has another count; the separator is taken from line 1",
                            input.display(),
                            i + 1,
                            fields.len(),
                            s
                        );
                    }
                }
                if fields.len() != cols.len() {
                    bail!(
                        "{}:{}: {} columns, the first data line has {}",
                        input.display(),
                        i + 1,
                        fields.len(),
                        cols.len()
                    );
                }
                for (c, f) in cols.iter_mut().zip(fields) {
                    c.push(f.parse::<f64>().unwrap_or(f64::NAN));
                }
            }
        }
    }
    if cols.is_empty() || cols[0].is_empty() {
        bail!(
            "{}: no numeric rows (a table of numbers separated by commas, semicolons, tabs or spaces)",
            input.display()
        );
    }
    if let Some((c, r)) = cols
        .iter()
        .enumerate()
        .find_map(|(c, v)| v.iter().position(|x| !x.is_finite()).map(|r| (c, r)))
    {
        bail!(
            "{}: column {} data row {}: not a finite number; denoising needs every value",
            input.display(),
            c + 1,
            r + 1
        );
    }
    Ok((header, sep.unwrap_or(Separator::Comma), cols))
}

fn denoise_text(
    guard: &mut Guard,
    input: &Path,
    out: &Path,
    opts: &DenoiseOptions,
) -> Result<Vec<f64>> {
    let (header, sep, cols) = read_table(input)?;
    let mut thresholds = Vec::new();
    let mut outcols = Vec::new();
    for (k, c) in cols.iter().enumerate() {
        let (y, r) = denoise(c, opts).with_context(|| format!("column {}", k + 1))?;
        thresholds.push(r.thresholds[0]);
        outcols.push(y);
    }
    let mut s = String::new();
    if let Some(h) = header {
        s.push_str(&h);
        s.push('\n');
    }
    for i in 0..outcols[0].len() {
        let row: Vec<String> = outcols.iter().map(|c| format!("{}", c[i])).collect();
        s.push_str(&row.join(sep.join()));
        s.push('\n');
    }
    guard.write_bytes(out, s.as_bytes())?;
    Ok(thresholds)
}

/// Runs `denoise`.
pub fn run(args: &DenoiseArgs, quiet: bool, force: bool) -> Result<()> {
    let mut guard = Guard::new(force);
    guard.maybe_input(args.text.as_deref());
    if let Some(l) = &args.log {
        args.read.inputs(l, &mut guard);
    }
    guard.output(&args.out)?;
    let opts = args.wavelet.options()?;
    if let Some(t) = &args.text {
        let th = denoise_text(&mut guard, t, &args.out, &opts)?;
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
    crate::apply::write_updated_log(&mut guard, &args.read, path, &args.out, quiet, |log| {
        let mut updates = Vec::new();
        for sensor in [
            imu_calibrate::SensorKind::Accelerometer,
            imu_calibrate::SensorKind::Gyroscope,
        ] {
            if let Some(s) = log.stream_for(sensor) {
                let (mut y, reports) = denoise_xyz(&s.samples, &opts)
                    .with_context(|| format!("denoising {}", s.kind))?;
                // Written back in the unit it was read in (denoising commutes with a scale).
                if let Some(k) = args.read.unit(sensor, log).to_si_factor() {
                    for v in &mut y {
                        *v /= k;
                    }
                }
                for (axis, r) in ["x", "y", "z"].iter().zip(reports.iter()) {
                    lines.push(format!(
                        "{} {axis}: {} levels, sigma {:.6e}, threshold {:.6e} ({} {})",
                        s.kind, r.level, r.sigma[0], r.thresholds[0], opts.wavelet, opts.rule
                    ));
                }
                updates.push((s.kind, y));
            }
        }
        Ok(updates)
    })?;
    for l in lines {
        if guard.stdout_taken() {
            crate::errln!("{l}");
        } else {
            outln!("{l}")?;
        }
    }
    Ok(())
}
