//! `cargo xtask`: maintainers' tasks for imu-calib.
//!
//! Run `cargo xtask help` for the list. The tidy checks live in `tests/tidy.rs` and run with
//! `cargo test`.

use anyhow::{Result, bail};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None | Some("help" | "--help" | "-h") => {
            println!("cargo xtask <task>\n\ntasks:\n  help    this text");
            Ok(())
        }
        Some(other) => bail!("unknown task `{other}`; run `cargo xtask help` for the list"),
    }
}
