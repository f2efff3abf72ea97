//! A text table being read: each line's fields parsed into the rows (time stamps and each
//! stream's samples, stored once), a long batch of lines on several threads with the rows
//! the same as on one.

use std::path::{Path, PathBuf};

use imu_model::nalgebra::Vector3;

use crate::IoError;
use crate::clean::sanitize;
use crate::fields::{parse_field, parse_plain, trim};
use crate::files::LineBatch;
use crate::log::{Log, StreamKind};
use crate::text::{Column, ColumnSpec, Separator};

/// A text table being read, a line or a batch of lines at a time: the time stamps and each
/// stream's samples, each column parsed straight into them.
pub(crate) struct TextTable {
    layout: Layout,
    /// Rows taken out by [`TextTable::take`] before `rows`'s (the row count is the time
    /// base without a time column).
    rows_taken: usize,
    rows: Rows,
    seen_data: bool,
    scratch: Scratch,
    /// Threads a long batch of lines is parsed on ([`TextTable::push_batch`]).
    threads: usize,
    /// The rows of the other threads' parts, kept for the next batch.
    spare: Vec<Rows>,
}

/// How a line's fields make a row: fixed when the table is made, shared by the threads.
struct Layout {
    path: PathBuf,
    spec: ColumnSpec,
    rate_hz: Option<f64>,
    sep: Separator,
    time_col: Option<usize>,
    index_col: Option<usize>,
    kinds: Vec<StreamKind>,
    /// For each stream, the columns of its x, y and z.
    axes: Vec<[usize; 3]>,
}

/// Rows read: their time stamps and each stream's samples.
struct Rows {
    ts: Vec<i64>,
    data: Vec<Vec<Vector3<f64>>>,
}

impl Rows {
    fn new(streams: usize) -> Self {
        Self {
            ts: Vec::new(),
            data: vec![Vec::new(); streams],
        }
    }

    fn clear(&mut self) {
        self.ts.clear();
        self.data.iter_mut().for_each(Vec::clear);
    }
}

/// What parsing a line needs besides the layout.
struct Scratch {
    values: Vec<f64>,
    /// A field with its decimal comma made a point (semicolon tables).
    decimal: String,
}

impl Scratch {
    /// Room for `columns` values, and never less than a few cache lines: each thread's
    /// values are written for every line, and two threads' small buffers side by side would
    /// share a line (measured: that doubled the parts' time).
    fn new(columns: usize) -> Self {
        Self {
            values: Vec::with_capacity(columns.max(64)),
            decimal: String::with_capacity(512),
        }
    }
}

/// `v.round() as i64` (half away from zero) for `|v| < 2^63`, without the library call
/// `f64::round` is on a processor without SSE4.1 (the baseline x86-64 build): one per row.
/// The integer part by truncation is exact, and so is the fraction left.
fn round_to_i64(v: f64) -> i64 {
    let i = v as i64;
    let fraction = v - i as f64;
    if fraction >= 0.5 {
        i + 1
    } else if fraction <= -0.5 {
        i - 1
    } else {
        i
    }
}

/// Lines a thread takes at least in [`TextTable::push_batch`]: below that a thread costs
/// more than it saves.
const LINES_PER_THREAD: usize = 4096;

impl TextTable {
    pub(crate) fn new(
        path: &Path,
        spec: &ColumnSpec,
        rate_hz: Option<f64>,
        sep: Separator,
    ) -> Self {
        let kinds: Vec<StreamKind> = [
            StreamKind::Accelerometer,
            StreamKind::Gyroscope,
            StreamKind::Magnetometer,
        ]
        .into_iter()
        .filter(|k| {
            spec.columns
                .iter()
                .any(|c| matches!(c, Column::Axis(kk, _) if kk == k))
        })
        .collect();
        let layout = Layout {
            path: path.to_path_buf(),
            spec: spec.clone(),
            rate_hz,
            sep,
            time_col: spec
                .columns
                .iter()
                .position(|c| matches!(c, Column::Time(_))),
            index_col: spec.columns.iter().position(|c| *c == Column::Index),
            axes: kinds
                .iter()
                .map(|kind| {
                    let mut axes = [0; 3];
                    for (c, col) in spec.columns.iter().enumerate() {
                        if let Column::Axis(k, axis) = col
                            && k == kind
                        {
                            axes[*axis] = c;
                        }
                    }
                    axes
                })
                .collect(),
            kinds,
        };
        Self {
            rows: Rows::new(layout.kinds.len()),
            layout,
            rows_taken: 0,
            seen_data: false,
            scratch: Scratch::new(spec.columns.len()),
            threads: 1,
            spare: Vec::new(),
        }
    }

    /// The table parsing a long batch of lines on up to `threads` threads (the rows are
    /// the same whatever their number).
    pub(crate) fn with_threads(mut self, threads: usize) -> Self {
        self.threads = threads.max(1);
        self
    }

    /// Takes line `line_no`.
    pub(crate) fn push(&mut self, line_no: usize, line: &str) -> Result<(), IoError> {
        self.layout.parse(
            &mut self.scratch,
            &mut self.rows,
            &mut self.seen_data,
            self.rows_taken,
            line_no,
            line,
        )
    }

    /// Takes a batch of lines as [`TextTable::push`] takes each in order: a long batch is
    /// cut into parts parsed on threads of their own, their rows put together in order and
    /// the first line in error the one reported.
    pub(crate) fn push_batch(&mut self, batch: &LineBatch<'_>) -> Result<(), IoError> {
        let parts = self.threads.min(batch.len() / LINES_PER_THREAD);
        // Threads only once the header is settled (it is asked of the first data line), and
        // where no time of the row count can leave its range: the time grows with the row,
        // so the batch's last row tells.
        if parts < 2
            || !self.seen_data
            || !self
                .layout
                .row_time_in_range(self.rows_taken + self.rows.ts.len() + batch.len())
        {
            return batch.lines().try_for_each(|(no, line)| self.push(no, line));
        }
        let n = batch.len();
        let bounds: Vec<std::ops::Range<usize>> = (0..parts)
            .map(|k| k * n / parts..(k + 1) * n / parts)
            .collect();
        let streams = self.layout.kinds.len();
        self.spare.resize_with(parts - 1, || Rows::new(streams));
        let layout = &self.layout;
        let (scratch, rows, seen_data, rows_taken) = (
            &mut self.scratch,
            &mut self.rows,
            &mut self.seen_data,
            self.rows_taken,
        );
        let spare = &mut self.spare;
        let parts: Vec<_> = bounds[1..]
            .iter()
            .map(|range| batch.part(range.clone()))
            .zip(spare.drain(..))
            .collect();
        let (first, others) = imu_threads::map_beside(
            parts,
            |(part, mut part_rows)| {
                part_rows.clear();
                let mut scratch = Scratch::new(layout.spec.columns.len());
                let mut seen_data = true;
                // Row-count times are put right as the rows join the table.
                let r = part.lines().try_for_each(|(no, line)| {
                    layout.parse(&mut scratch, &mut part_rows, &mut seen_data, 0, no, line)
                });
                (r, part_rows)
            },
            || {
                batch
                    .part(bounds[0].clone())
                    .lines()
                    .try_for_each(|(no, line)| {
                        layout.parse(scratch, rows, seen_data, rows_taken, no, line)
                    })
            },
        );
        let mut result = first;
        for (r, part_rows) in others {
            if result.is_ok() {
                result = r.map(|()| self.append(&part_rows));
            }
            self.spare.push(part_rows);
        }
        result
    }

    /// Appends rows parsed apart, their row-count times (no time or index column) made
    /// those of their place in the table.
    fn append(&mut self, rows: &Rows) {
        let start = self.rows.ts.len();
        self.rows.ts.extend_from_slice(&rows.ts);
        if self.layout.time_col.is_none() && self.layout.index_col.is_none() {
            for (i, t) in self.rows.ts[start..].iter_mut().enumerate() {
                *t = round_to_i64(self.layout.row_time(self.rows_taken + start + i));
            }
        }
        for (mine, theirs) in self.rows.data.iter_mut().zip(&rows.data) {
            mine.extend_from_slice(theirs);
        }
    }

    /// The rows pushed since the last call, as a log (each stream cleaned: [`sanitize`]);
    /// the table goes on with the next line.
    pub(crate) fn take(&mut self) -> Log {
        let mut log = Log::default();
        self.rows_taken += self.rows.ts.len();
        let n = self.layout.kinds.len();
        let mut ts = Some(std::mem::take(&mut self.rows.ts));
        for (i, (kind, samples)) in self
            .layout
            .kinds
            .iter()
            .zip(&mut self.rows.data)
            .enumerate()
        {
            let stamps = if i + 1 == n {
                ts.take().unwrap_or_default()
            } else {
                ts.clone().unwrap_or_default()
            };
            let (s, f) = sanitize(*kind, stamps, std::mem::take(samples), Vec::new());
            log.findings.extend(f);
            if !s.is_empty() {
                log.streams.insert(*kind, s);
            }
        }
        log
    }

    /// [`Layout::parse_split`] of the table's layout.
    #[cfg(test)]
    pub(crate) fn parse_split(&mut self, body: &str) -> (usize, Option<(usize, String)>) {
        self.layout.parse_split(&mut self.scratch, body)
    }

    /// The values of the last line's fields parsed.
    #[cfg(test)]
    pub(crate) fn values(&self) -> &[f64] {
        &self.scratch.values
    }

    /// The spec the table reads by.
    pub(crate) fn spec(&self) -> &ColumnSpec {
        &self.layout.spec
    }

    /// The log of the lines taken: each stream cleaned (the time stamps moved into the
    /// last, copied for the others).
    pub(crate) fn finish(self) -> Result<Log, IoError> {
        let mut log = Log::default();
        let n = self.layout.kinds.len();
        let mut ts = Some(self.rows.ts);
        for (i, (kind, samples)) in self
            .layout
            .kinds
            .into_iter()
            .zip(self.rows.data)
            .enumerate()
        {
            let stamps = if i + 1 == n {
                ts.take().unwrap_or_default()
            } else {
                ts.clone().unwrap_or_default()
            };
            let (s, f) = sanitize(kind, stamps, samples, Vec::new());
            log.findings.extend(f);
            if !s.is_empty() {
                log.streams.insert(kind, s);
            }
        }
        if log.streams.is_empty() {
            return Err(IoError::EmptyTable {
                path: self.layout.path,
                table: "(text)".into(),
            });
        }
        Ok(log)
    }
}

impl Layout {
    /// Parses line `line_no` into `rows` (see [`TextTable::push`]); `rows_taken` rows came
    /// before `rows`'s (the row-count time base).
    fn parse(
        &self,
        scratch: &mut Scratch,
        rows: &mut Rows,
        seen_data: &mut bool,
        rows_taken: usize,
        line_no: usize,
        line: &str,
    ) -> Result<(), IoError> {
        let body = trim(line);
        if body.is_empty() || body.starts_with('#') {
            return Ok(());
        }
        let sep = self.sep;
        let ncols = self.spec.columns.len();
        let plain = parse_plain(
            body.as_bytes(),
            &self.spec.columns,
            sep,
            &mut scratch.values,
        );
        let (nfields, bad) = if plain {
            (ncols, None)
        } else {
            self.parse_split(scratch, body)
        };
        let spec = &self.spec;
        if let Some((col, text)) = bad {
            // A first line with a word in it is the header (an empty field makes none).
            if !*seen_data
                && sep
                    .split(body)
                    .any(|f| !f.is_empty() && parse_field(sep, f, &mut scratch.decimal).is_none())
            {
                *seen_data = true;
                return Ok(());
            }
            return Err(IoError::Parse {
                path: self.path.to_path_buf(),
                line: line_no,
                column: col.to_string(),
                detail: if text.is_empty() {
                    format!(
                        "an empty field where the columns name `{}`",
                        spec.columns[col - 1]
                    )
                } else {
                    format!("`{}` is not a number", sep.as_read(&text))
                },
            });
        }
        *seen_data = true;
        if nfields != ncols {
            return Err(IoError::Parse {
                path: self.path.to_path_buf(),
                line: line_no,
                column: (nfields.min(ncols) + 1).to_string(),
                detail: format!(
                    "{nfields} fields {}, the columns name {ncols} ({spec}): name every field, `_` for one to skip",
                    sep.describe(),
                ),
            });
        }
        let values = &scratch.values;
        let t = match self.time_col {
            Some(c) => {
                let Column::Time(scale) = spec.columns[c] else {
                    unreachable!()
                };
                let v = values[c] * scale as f64;
                if !(v.is_finite() && v.abs() < 9.2e18) {
                    return Err(IoError::Parse {
                        path: self.path.to_path_buf(),
                        line: line_no,
                        column: (c + 1).to_string(),
                        detail: "time is not finite or beyond 292 years in ns".into(),
                    });
                }
                round_to_i64(v)
            }
            None => {
                let k = match self.index_col {
                    Some(c) => values[c],
                    None => (rows_taken + rows.ts.len()) as f64,
                };
                let t = k * 1e9 / self.rate_hz.unwrap_or(1.0);
                if !(t.is_finite() && t.abs() < 9.2e18) {
                    return Err(IoError::Parse {
                        path: self.path.to_path_buf(),
                        line: line_no,
                        column: self
                            .index_col
                            .map_or("(row)".into(), |c| (c + 1).to_string()),
                        detail: "the sample index gives no time in range".into(),
                    });
                }
                round_to_i64(t)
            }
        };
        rows.ts.push(t);
        for (samples, axes) in rows.data.iter_mut().zip(&self.axes) {
            samples.push(Vector3::new(
                values[axes[0]],
                values[axes[1]],
                values[axes[2]],
            ));
        }
        Ok(())
    }

    /// The fields of `body` split by the separator, each trimmed, parsed into `values` (see
    /// [`Layout::parse_fields`]): the general way, for any line.
    fn parse_split(&self, scratch: &mut Scratch, body: &str) -> (usize, Option<(usize, String)>) {
        // One loop per separator, each over its own split (no dispatch per field).
        // Fields are short: a character test splits them faster than a `char` pattern, whose
        // search calls memchr once per field (measured: 8 % of reading a CSV log).
        #[allow(
            clippy::manual_pattern_char_comparison,
            reason = "the closure is the faster split for short fields"
        )]
        match self.sep {
            Separator::Comma => self.parse_fields(scratch, body.split(|c| c == ',').map(trim)),
            Separator::Semicolon => self.parse_fields(scratch, body.split(|c| c == ';').map(trim)),
            Separator::Whitespace => self.parse_fields(scratch, body.split_whitespace()),
        }
    }

    /// Parses the fields the spec names into `values`, up to the first that is not a
    /// number: the number of fields, and that field (its column from 1, its text).
    fn parse_fields<'l>(
        &self,
        scratch: &mut Scratch,
        fields: impl Iterator<Item = &'l str>,
    ) -> (usize, Option<(usize, String)>) {
        let columns = &self.spec.columns;
        scratch.values.clear();
        let mut bad = None;
        let mut nfields = 0;
        for f in fields {
            let k = nfields;
            nfields += 1;
            if k >= columns.len() || bad.is_some() {
                continue;
            }
            if columns[k] == Column::Skip {
                scratch.values.push(0.0); // never parsed: `_` skips whatever the column holds
                continue;
            }
            match parse_field(self.sep, f, &mut scratch.decimal) {
                Some(v) => scratch.values.push(v),
                None => bad = Some((k + 1, f.to_string())),
            }
        }
        (nfields, bad)
    }

    /// The time of row `k` of the row count, ns (before rounding).
    fn row_time(&self, k: usize) -> f64 {
        k as f64 * 1e9 / self.rate_hz.unwrap_or(1.0)
    }

    /// Whether every row up to `k` has its time in range (always, with a time or index
    /// column).
    fn row_time_in_range(&self, k: usize) -> bool {
        let t = self.row_time(k);
        self.time_col.is_some() || self.index_col.is_some() || (t.is_finite() && t.abs() < 9.2e18)
    }
}

#[cfg(test)]
mod tests {
    /// The rounding of times is `f64::round`'s: halves, the neighbours of halves, integers
    /// beyond 2^52, signs.
    #[test]
    fn times_round_as_f64_round_does() {
        let mut v = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            0.49999999999999994,
            -0.49999999999999994,
        ];
        for x in [
            0.5f64,
            1.5,
            2.5,
            1e6 + 0.5,
            4503599627370495.5,
            2f64.powi(52),
            2f64.powi(53) + 2.0,
            9.2e18,
        ] {
            for y in [x, x.next_up(), x.next_down()] {
                v.extend([y, -y]);
            }
        }
        let mut lcg = crate::testing::Lcg(3);
        for _ in 0..10_000 {
            let u = lcg.uniform();
            v.push(u * 10f64.powi((lcg.0 % 19) as i32));
        }
        for x in v {
            assert_eq!(super::round_to_i64(x), x.round() as i64, "{x:e}");
        }
    }
}
