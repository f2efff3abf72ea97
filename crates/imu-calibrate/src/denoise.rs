//! Denoising whole recordings and tables: a log's inertial streams, each axis, written
//! back in the unit it was read in; a text table of numbers, each column (the CLI's
//! `denoise`).
//!
//! ```
//! use imu_calibrate::denoise::denoise_table;
//! use imu_calibrate::wavelet::DenoiseOptions;
//! let rows: String = (0..256).map(|i| format!("{},{}\n", i, (i as f64 * 0.1).sin())).collect();
//! let out = denoise_table("t.csv", &format!("t,y\n{rows}"), &DenoiseOptions::default())?;
//! assert!(out.text.starts_with("t,y\n"));
//! assert_eq!(out.text.lines().count(), 257);
//! assert_eq!(out.thresholds.len(), 2);
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use imu_io_oars::{Log, StreamKind};
use imu_model::{InputUnit, SensorKind};
use imu_wavelet::{DenoiseOptions, DenoiseReport};

use crate::CalibrateError;

macro_rules! fail {
    ($($t:tt)*) => {
        return Err(CalibrateError::InvalidInput(format!($($t)*)))
    };
}

/// A denoised table: its text (the header line kept, the separator the input's) and the
/// threshold each column was denoised with.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct DenoisedTable {
    /// The table.
    pub text: String,
    /// Each column's threshold at its finest level.
    pub thresholds: Vec<f64>,
}

/// Denoises every column of a text table of numbers (commas, semicolons, tabs or spaces;
/// a header line kept; lines starting with `#` are comments, kept at the top), named
/// `name` in messages.
pub fn denoise_table(
    name: &str,
    text: &str,
    opts: &DenoiseOptions,
) -> Result<DenoisedTable, CalibrateError> {
    let table = read_table(name, text)?;
    let mut thresholds = Vec::new();
    let mut outcols = Vec::new();
    for (k, c) in table.columns.iter().enumerate() {
        let (y, r) = imu_wavelet::denoise(c, opts)
            .map_err(|e| CalibrateError::InvalidInput(format!("{name}: column {}: {e}", k + 1)))?;
        thresholds.push(r.thresholds[0]);
        outcols.push(y);
    }
    let mut s = String::new();
    for c in &table.comments {
        s.push_str(c);
        s.push('\n');
    }
    if let Some(h) = table.header {
        s.push_str(&h);
        s.push('\n');
    }
    for i in 0..outcols[0].len() {
        let row: Vec<String> = outcols.iter().map(|c| format!("{}", c[i])).collect();
        s.push_str(&row.join(table.separator.join()));
        s.push('\n');
    }
    Ok(DenoisedTable {
        text: s,
        thresholds,
    })
}

/// A stream denoised in place by [`denoise_log`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct DenoisedStream {
    /// The stream.
    pub kind: StreamKind,
    /// What denoising did to each axis, x, y, z.
    pub reports: [DenoiseReport; 3],
    /// The unit of the reports' noise levels and thresholds: the sensor's SI unit, in which
    /// a stream read in g or deg/s is denoised, or counts for a stream read in counts.
    pub unit: InputUnit,
}

/// Denoises a log's accelerometer and gyroscope streams in place, each axis, and leaves
/// them in the unit each was read in (`units`: the accelerometer's and the gyroscope's, as
/// [`crate::rewrite::rewrite_log`] hands them over; readings in g or deg/s were converted to
/// SI when read, and are divided by the same factor again: denoising commutes with a scale);
/// each stream's reports. The samples are
/// denoised where they are, an axis at a time (no second copy of a stream); on an error
/// what was denoised before it stays so (the caller drops the log).
///
/// ```
/// use imu_calibrate::denoise::denoise_log;
/// use imu_calibrate::wavelet::DenoiseOptions;
/// use imu_calibrate::{InputUnit, Recording, SensorKind};
/// # let (t, v) = imu_calibrate::doc_support::attitudes();
/// let mut log = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?.log;
/// let si = [SensorKind::Accelerometer, SensorKind::Gyroscope].map(InputUnit::si);
/// let done = denoise_log(&mut log, si, &DenoiseOptions::default())?;
/// assert_eq!(done.len(), 1);
/// assert_eq!(log.stream_for(SensorKind::Accelerometer).unwrap().samples.len(), t.len());
/// # Ok::<(), imu_calibrate::CalibrateError>(())
/// ```
pub fn denoise_log(
    log: &mut Log,
    units: [InputUnit; 2],
    opts: &DenoiseOptions,
) -> Result<Vec<DenoisedStream>, CalibrateError> {
    let mut out = Vec::new();
    for sensor in [SensorKind::Accelerometer, SensorKind::Gyroscope] {
        let kind = log.stream_kind_for(sensor);
        if let Some(s) = kind.and_then(|k| log.streams.get_mut(&k)) {
            // Axis by axis: one axis's working memory beside the log, not three (the
            // rewriting, not the denoising, takes most of a whole log's time).
            let reports =
                imu_wavelet::denoise_xyz_in_place_by_axis(&mut s.samples, opts).map_err(|e| {
                    CalibrateError::InvalidInput(format!("denoising the {} stream: {e}", s.kind))
                })?;
            let read = crate::units::of_sensor(units, sensor);
            let unit = match read.to_si_factor() {
                Some(k) => {
                    for v in &mut s.samples {
                        *v /= k;
                    }
                    InputUnit::si(sensor)
                }
                None => read,
            };
            out.push(DenoisedStream {
                kind: s.kind,
                reports,
                unit,
            });
        }
    }
    Ok(out)
}

struct Table {
    comments: Vec<String>,
    header: Option<String>,
    separator: Separator,
    columns: Vec<Vec<f64>>,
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
fn read_table(name: &str, text: &str) -> Result<Table, CalibrateError> {
    let text = text
        .trim_start_matches('\u{feff}')
        .replace("\r\n", "\n")
        .replace('\r', "\n");
    let mut header: Option<String> = None;
    let mut comments = Vec::new();
    let mut sep: Option<Separator> = None;
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        if line.trim_start().starts_with('#') {
            comments.push(line.to_string());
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
                fail!(
                    "{}:{}: column {}: `{f}` is not a number{hint}",
                    name,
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
                        fail!(
                            "{}:{}: {} {:?}-separated fields, the header line has another count; the separator is taken from line 1",
                            name,
                            i + 1,
                            fields.len(),
                            s
                        );
                    }
                }
                if fields.len() != cols.len() {
                    fail!(
                        "{}:{}: {} columns, the first data line has {}",
                        name,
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
        fail!(
            "{}: no numeric rows (a table of numbers separated by commas, semicolons, tabs or spaces)",
            name
        );
    }
    if let Some((c, r)) = cols
        .iter()
        .enumerate()
        .find_map(|(c, v)| v.iter().position(|x| !x.is_finite()).map(|r| (c, r)))
    {
        fail!(
            "{}: column {} data row {}: not a finite number; denoising needs every value",
            name,
            c + 1,
            r + 1
        );
    }
    Ok(Table {
        comments,
        header,
        separator: sep.unwrap_or(Separator::Comma),
        columns: cols,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each stream in place: `denoise_xyz` of its samples (the reference), over the factor
    /// of the unit it was read in, to the last bit.
    #[test]
    fn a_log_is_denoised_in_place_as_denoise_xyz_over_the_factor() {
        let (t, a, w) = crate::doc_support::imu(
            &imu_model::nalgebra::Matrix3::zeros(),
            &imu_model::nalgebra::Vector3::new(0.01, -0.02, 0.005),
        );
        let log = crate::Recording::from_imu((&t, &a), (&t, &w), Default::default())
            .unwrap()
            .log;
        let opts = DenoiseOptions::default();
        use InputUnit::*;
        // Read in g and deg/s: converted to SI on reading, denoised there, and set back by
        // the literal factors; the reports in SI. Read in counts: never converted, the
        // reports in counts.
        let cases = [
            (
                [StandardGravity, DegreesPerSecond],
                [9.80665, std::f64::consts::PI / 180.0],
                [MetersPerSecondSquared, RadiansPerSecond],
            ),
            ([Counts, Counts], [1.0, 1.0], [Counts, Counts]),
        ];
        for (units, factors, report_units) in cases {
            let mut denoised = log.clone();
            let done = denoise_log(&mut denoised, units, &opts).unwrap();
            assert_eq!(done.len(), 2);
            for (k, sensor) in [SensorKind::Accelerometer, SensorKind::Gyroscope]
                .into_iter()
                .enumerate()
            {
                let raw = log.stream_for(sensor).unwrap();
                let (mut want, reports) = imu_wavelet::denoise_xyz(&raw.samples, &opts).unwrap();
                want.iter_mut().for_each(|v| *v /= factors[k]);
                let got = denoised.stream_for(sensor).unwrap();
                let bits = |v: &[imu_model::nalgebra::Vector3<f64>]| {
                    v.iter()
                        .flat_map(|x| x.iter().map(|c| c.to_bits()))
                        .collect::<Vec<_>>()
                };
                assert_eq!(
                    bits(&got.samples),
                    bits(&want),
                    "{sensor:?} read in {units:?}"
                );
                assert_eq!(got.timestamps_ns, raw.timestamps_ns);
                assert!(
                    done.iter().any(|d| d.kind == got.kind
                        && d.reports == reports
                        && d.unit == report_units[k]),
                    "{sensor:?} read in {units:?}: {done:?}"
                );
            }
        }
    }
}
