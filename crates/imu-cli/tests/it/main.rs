//! End-to-end tests of the `imu-calib` binary, one test binary (one link) with a module a subject.

mod cli;
mod common;
mod files;
mod first_try;
mod follow;
mod g_sensitivity;
mod hostile;
mod json_schema;
mod outputs;
mod poses;
mod ros;
mod still_units;
mod threads;
mod turns;
mod units;
