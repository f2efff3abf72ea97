//! The estimators' behaviour against known truth and references, one test binary (one link) with a module a subject.

mod common;
mod equivalences;
mod errors;
mod gyro_bias;
mod gyro_g;
mod plan;
mod properties;
mod raw_counts;
mod reference;
mod reliability;
mod robust;
mod rotations;
mod synthetic;
