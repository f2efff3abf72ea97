//! `cargo xtask`: maintainers' tasks for imu-calib.
//!
//! Run `cargo xtask help` for the list. The tidy checks live in `tests/tidy.rs` and run with
//! `cargo test`.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

const HELP: &str = "cargo xtask <task>

tasks:
  gen-wavelets   regenerate crates/imu-wavelet/src/filters.rs from PyWavelets (needs python3 + PyWavelets)
  fixtures       regenerate the reference fixtures under fixtures/ (needs python3 + numpy, scipy, PyWavelets)
  help           this text";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

fn python(script: &str) -> Result<()> {
    let path = root().join(script);
    let status = Command::new("python3")
        .arg(&path)
        .current_dir(root())
        .status()
        .with_context(|| format!("running python3 {}: is python3 on PATH?", path.display()))?;
    if !status.success() {
        bail!(
            "{} failed ({status}); install its Python packages (see the script's docstring)",
            path.display()
        );
    }
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None | Some("help" | "--help" | "-h") => {
            println!("{HELP}");
            Ok(())
        }
        Some("gen-wavelets") => {
            python("crates/imu-wavelet/scripts/generate_filters.py")?;
            let status = Command::new("cargo")
                .args(["fmt", "-p", "imu-wavelet"])
                .current_dir(root())
                .status()?;
            if !status.success() {
                bail!("cargo fmt failed");
            }
            Ok(())
        }
        Some("fixtures") => {
            for s in [
                "fixtures/gauss_helmert/generate.py",
                "fixtures/wavelet/generate.py",
                "fixtures/imu_tk_xsens/generate.py",
            ] {
                python(s)?;
            }
            Ok(())
        }
        Some(other) => bail!("unknown task `{other}`; run `cargo xtask help` for the list"),
    }
}
