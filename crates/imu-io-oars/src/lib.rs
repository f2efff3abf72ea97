//! # imu-io-oars
//!
//! From a log file to calibration-ready static poses: the OARS SQLite layout of
//! `../shared/oars-format.md` and other loggers' formats, cleaning (duplicates, gaps, NaN rows,
//! screen-off stretches), static segmentation and local gravity from location fixes.
//!
//! Not built yet (issue 5): this crate holds no code so far.
