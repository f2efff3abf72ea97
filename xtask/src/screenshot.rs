//! `cargo xtask screenshot`: the README's picture of the example's HTML report
//! (`docs/report.png`), taken in headless Chromium by `xtask/browser/report_in_browser.py`,
//! which checks the page on the way. `docs/report.png.source` holds the SHA-256 of the page
//! the picture shows; `--check` makes the page again and fails when it differs, so the
//! picture is kept current as `docs/report.md` is.

use std::path::Path;
use std::process::Command;

use anyhow::{Context, Result, bail};
use imu_calibrate::html::{InputFile, Provenance};
use imu_calibrate::{Calibrator, InputKind, Method, ReadSettings, Recording, SensorKind, Settings};

/// The command line the page names (the README's).
const COMMAND: &str = "imu-calib calibrate fixtures/example.sqlite --sensor accel --method all --input all --check fixtures/example-check.sqlite --report calibration.html";

/// The example's accelerometer calibration page, as `COMMAND` writes it, with a fixed time
/// so that the same code makes the same page.
fn page(root: &Path) -> Result<String> {
    let fixtures = root.join("fixtures");
    // Named as the command line names them, not by where this checkout lies.
    let mut rec = Recording::read(fixtures.join("example.sqlite"), &ReadSettings::default())?;
    rec.name = "fixtures/example.sqlite".into();
    let mut check = Recording::read(
        fixtures.join("example-check.sqlite"),
        &ReadSettings::default(),
    )?;
    check.name = "fixtures/example-check.sqlite".into();
    let mut s = Settings::new(SensorKind::Accelerometer);
    s.methods = Method::ALL.to_vec();
    s.inputs = InputKind::ALL.to_vec();
    let run = Calibrator::new(&s).check(&check).run(&rec)?;
    let mut made = Provenance::default();
    made.command_line = Some(COMMAND.into());
    let mut input = InputFile::of(&fixtures.join("example.sqlite"))?;
    input.name = "fixtures/example.sqlite".into();
    made.input = Some(input);
    made.generated = Some("2026-01-01T00:00:00Z".into());
    Ok(run.html(&rec, &made)?)
}

/// The SHA-256 of a page, in hex.
fn digest(dir: &Path, page: &str) -> Result<String> {
    let p = dir.join("calibration.html");
    std::fs::write(&p, page)?;
    Ok(InputFile::of(&p)?.sha256)
}

/// Takes the picture (or, with `check`, only checks that the committed one shows the page
/// the code makes now).
pub fn run(root: &Path, check: bool, python: &str, chromium: &str) -> Result<()> {
    let dir = tempfile::tempdir()?;
    let page = page(root)?;
    let sha = digest(dir.path(), &page)?;
    let source = root.join("docs/report.png.source");
    if check {
        let committed = std::fs::read_to_string(&source).unwrap_or_default();
        if committed.trim() != sha {
            bail!(
                "docs/report.png shows a page the code no longer makes (SHA-256 {} committed, {sha} now); run `cargo xtask screenshot`",
                committed.trim()
            );
        }
        return Ok(());
    }
    let png = dir.path().join("report.png");
    let status = Command::new(python)
        .arg(root.join("xtask/browser/report_in_browser.py"))
        .args(["--chromium", chromium, "--screenshot"])
        .arg(&png)
        .arg(dir.path().join("calibration.html"))
        .status()
        .with_context(|| format!("running {python}: a Python with Pillow is needed"))?;
    if !status.success() {
        bail!("the page failed its checks in Chromium ({status}): the picture is not taken");
    }
    std::fs::copy(&png, root.join("docs/report.png"))?;
    std::fs::write(&source, format!("{sha}\n"))?;
    println!("docs/report.png written (page SHA-256 {sha})");
    Ok(())
}
