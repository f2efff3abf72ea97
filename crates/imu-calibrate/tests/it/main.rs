//! The library's behaviour as a caller sees it, one test binary (one link) with a module a
//! subject.

mod denoised_stds;
mod diagnostics;
mod feed;
mod formats;
mod g_sensitivity;
mod gyro_units;
mod html;
mod inputs;
mod inspect;
mod output;
mod plan;
mod still_logs;
