//! A text log's label column: the poses a recording names itself, row by row (as
//! imucal's annotated sessions carry a `part` column).

use std::path::Path;

use crate::IoError;
use crate::text::Separator;

/// A run of consecutive data rows that carry the same label.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct LabelRun {
    /// The label.
    pub label: String,
    /// The run's first data row (0 is the first row after the header).
    pub start_row: usize,
    /// The first data row after the run (half-open).
    pub end_row: usize,
}

/// A text log's label column, read as runs of equal labels.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct LabelColumn {
    /// The runs of rows with a label, in the order of the file; rows with an empty field
    /// are in none.
    pub runs: Vec<LabelRun>,
    /// The data rows of the file (the lines after the header, comments and blank lines
    /// not counted).
    pub rows: usize,
}

/// Reads the column named `column` (its header's name, compared without case and quotes)
/// of a text log with a header, as runs of consecutive rows with the same label. The rows
/// are counted as the text reader counts them: every non-empty line after the header that
/// does not start with `#`.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("session.csv");
/// std::fs::write(&path, "part,acc_x\nx_p,1\nx_p,1\n,0\nx_a,-1\n").unwrap();
/// let labels = imu_io_oars::label_column(&path, "PART").unwrap();
/// assert_eq!(labels.rows, 4);
/// assert_eq!(labels.runs.len(), 2);
/// assert_eq!((labels.runs[1].label.as_str(), labels.runs[1].start_row, labels.runs[1].end_row), ("x_a", 3, 4));
/// assert!(imu_io_oars::label_column(&path, "phase").is_err());
/// ```
pub fn label_column(path: &Path, column: &str) -> Result<LabelColumn, IoError> {
    if crate::files::is_stdin(path) {
        return Err(IoError::Spec(format!(
            "the label column `{column}` of standard input: the log is read once from a pipe; save it to a file to read its labels"
        )));
    }
    let text = crate::files::read_text_file(path)?;
    let sep = Separator::of(&text);
    let unquote = |f: &str| f.trim().trim_matches('"').trim().to_ascii_lowercase();
    let want = unquote(column);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err(IoError::EmptyTable {
            path: path.to_path_buf(),
            table: "(text)".into(),
        });
    };
    let names: Vec<String> = sep.fields(header).iter().map(|f| unquote(f)).collect();
    let Some(index) = names.iter().position(|n| *n == want) else {
        return Err(IoError::Spec(format!(
            "{}: no column `{column}` in the header (its columns: {})",
            path.display(),
            names.join(", ")
        )));
    };
    let mut runs: Vec<LabelRun> = Vec::new();
    let mut rows = 0;
    for (line_no, line) in lines {
        let fields = sep.fields(line);
        let Some(label) = fields.get(index) else {
            return Err(IoError::Parse {
                path: path.to_path_buf(),
                line: line_no,
                column: (fields.len() + 1).to_string(),
                detail: format!(
                    "{} fields, and the label column `{column}` is field {}",
                    fields.len(),
                    index + 1
                ),
            });
        };
        let label = label.trim_matches('"');
        if !label.is_empty() {
            match runs.last_mut() {
                Some(r) if r.end_row == rows && r.label == label => r.end_row += 1,
                _ => runs.push(LabelRun {
                    label: label.to_string(),
                    start_row: rows,
                    end_row: rows + 1,
                }),
            }
        }
        rows += 1;
    }
    Ok(LabelColumn { runs, rows })
}
