//! `imu-calib`: the command line that composes the imu-calib crates.
//!
//! Not built yet (issue 6): it only prints its version and says so.

fn main() {
    println!(
        "imu-calib {}: the command line is not built yet (issue 6); the libraries are.",
        env!("CARGO_PKG_VERSION")
    );
}
