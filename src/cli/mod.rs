//! Subcommands of the `lipmpc` binary (one file each).
#[cfg(feature = "mujoco")]
pub mod walk;
