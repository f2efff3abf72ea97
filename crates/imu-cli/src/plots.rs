//! The `--plots DIR` figures of `calibrate` (the library's [`Calibrated::figures`]), written
//! through the output guard: every file checked before the first is staged, all committed
//! with the command's other outputs.

use std::path::Path;

use anyhow::Result;
use imu_calibrate::Calibrated;

/// Writes every figure into `dir`.
pub fn write_all(guard: &mut crate::output::Guard, dir: &Path, run: &Calibrated) -> Result<()> {
    let figures = run.figures()?;
    for f in &figures {
        guard.check(&dir.join(&f.file_name))?;
    }
    for f in &figures {
        crate::output::write_bytes(guard, &dir.join(&f.file_name), f.svg.as_bytes())?;
    }
    Ok(())
}
