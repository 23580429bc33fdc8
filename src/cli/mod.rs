//! Subcommands of the `lipmpc` binary (one file each).
pub mod navigate;
pub mod report;
