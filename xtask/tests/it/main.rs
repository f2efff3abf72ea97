//! The maintainers' tasks and the workspace's tidy rules, one test binary (one link) with a module a subject.

mod args;
mod report;
mod report_claims;
mod tidy;
