//! One self-contained HTML page that shows a calibration and the recording behind it
//! (feature `html`): the recording's timeline with every pose and every excluded stretch,
//! the comparison table, the notes, the figures, each pose's residual and w-test linked to
//! its place on the timeline, and where it all came from. No script, no font, no request:
//! the figures are inline SVG and the style is in the page, so it opens offline, on a
//! phone, and prints.
//!
//! ```
//! use imu_calibrate::html::Provenance;
//! use imu_calibrate::{Calibrator, Recording, SensorKind, Settings};
//! # let (t, v) = imu_calibrate::doc_support::attitudes();
//! let rec = Recording::from_samples(SensorKind::Accelerometer, &t, &v, Default::default())?;
//! let run = Calibrator::new(&Settings::all(SensorKind::Accelerometer)).run(&rec)?;
//! let page = run.html(&rec, &Provenance::default())?;
//! assert!(page.starts_with("<!DOCTYPE html>"));
//! assert!(page.contains(r#"id="pose-1""#));
//! # Ok::<(), imu_calibrate::CalibrateError>(())
//! ```

use std::io::Read;
use std::path::Path;

use maud::{DOCTYPE, Markup, PreEscaped, html};
use sha2::{Digest, Sha256};

use crate::{CalibrateError, Hint};

mod calibration;
mod pages;
mod timeline;

/// Where a page's result came from, for its provenance section.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct Provenance {
    /// The command line (or call) that made it.
    pub command_line: Option<String>,
    /// The input file.
    pub input: Option<InputFile>,
    /// When it was made (RFC 3339); `None`: now.
    pub generated: Option<String>,
}

impl Provenance {
    /// A result made by `command_line` (a command line, or a library call in its own
    /// words) from the file `input` (digested here; `None` for standard input), now.
    pub fn of_call(command_line: String, input: Option<&Path>) -> Result<Self, CalibrateError> {
        Ok(Self {
            command_line: Some(command_line),
            input: input.map(InputFile::of).transpose()?,
            generated: None,
        })
    }
}

/// A file's name, size and SHA-256 digest.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct InputFile {
    /// Its name as given.
    pub name: String,
    /// Its size, bytes (a folder's: the sum of its files').
    pub size_bytes: u64,
    /// The SHA-256 of its bytes (of a folder's files in name order), in hex.
    pub sha256: String,
}

impl InputFile {
    /// Reads a file (or a folder's files, as ROS 2 bags are) once to digest it.
    ///
    /// ```
    /// let dir = tempfile::tempdir().unwrap();
    /// let p = dir.path().join("x");
    /// std::fs::write(&p, b"abc").unwrap();
    /// let f = imu_calibrate::html::InputFile::of(&p)?;
    /// assert_eq!(f.size_bytes, 3);
    /// // FIPS 180-2's example.
    /// assert_eq!(f.sha256, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    /// # Ok::<(), imu_calibrate::CalibrateError>(())
    /// ```
    pub fn of(path: &Path) -> Result<Self, CalibrateError> {
        let unreadable = |e: std::io::Error| {
            CalibrateError::file(path, format!("could not be read for its digest: {e}"))
        };
        let mut files = if path.is_dir() {
            let mut v: Vec<_> = std::fs::read_dir(path)
                .map_err(unreadable)?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .collect();
            v.sort();
            v
        } else {
            vec![path.to_path_buf()]
        };
        let mut hasher = Sha256::new();
        let mut size = 0u64;
        let mut buf = vec![0u8; 1 << 20];
        for f in files.drain(..) {
            let mut file = std::fs::File::open(&f).map_err(unreadable)?;
            loop {
                let n = file.read(&mut buf).map_err(unreadable)?;
                if n == 0 {
                    break;
                }
                size += n as u64;
                hasher.update(&buf[..n]);
            }
        }
        let digest = hasher.finalize();
        Ok(Self {
            name: path.display().to_string(),
            size_bytes: size,
            sha256: digest.iter().map(|b| format!("{b:02x}")).collect(),
        })
    }
}

/// How a page words a hint: the setting's description and the value to give it (each front
/// end words hints its own way in its own messages; a page read anywhere names settings).
pub(crate) fn hint_words(h: &Hint) -> String {
    match &h.value {
        Some(v) => format!("set {} to {v}", h.setting),
        None => format!("set {}", h.setting),
    }
}

/// The style of every page (inlined: a page fetches nothing).
const STYLE: &str = include_str!("style.css");

/// The page around the sections.
pub(crate) fn page(title: &str, body: Markup) -> String {
    html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                meta name="viewport" content="width=device-width, initial-scale=1";
                // Nothing leaves the page: no script, no font, no image that is not inline.
                meta http-equiv="Content-Security-Policy" content="default-src 'none'; style-src 'unsafe-inline'; img-src data:";
                title { (title) }
                style { (PreEscaped(STYLE)) }
            }
            body { (body) }
        }
    }
    .into_string()
}

/// The provenance section.
pub(crate) fn provenance(
    p: &Provenance,
    tool: &crate::report::Tool,
    settings: Option<&str>,
) -> Markup {
    let generated = p.generated.clone().unwrap_or_else(|| {
        humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string()
    });
    html! {
        section id="provenance" {
            h2 { "Provenance" }
            dl {
                dt { "tool" } dd { (tool.name) " " (tool.version) }
                @if let Some(c) = &p.command_line { dt { "command" } dd { code { (c) } } }
                @if let Some(f) = &p.input {
                    dt { "input" } dd { (f.name) }
                    dt { "size" } dd { (f.size_bytes) " bytes" }
                    dt { "SHA-256" } dd { code { (f.sha256) } }
                }
                dt { "generated" } dd { (generated) }
            }
            @if let Some(s) = settings {
                details { summary { "settings" } pre { (s) } }
            }
        }
    }
}
