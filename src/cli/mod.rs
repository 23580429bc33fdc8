//! Subcommands of the `lipmpc` binary (one file each).
