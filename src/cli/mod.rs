//! Subcommands of the `lipmpc` binary (one file each).

pub mod navigate;
pub mod report;
pub mod solve;
#[cfg(feature = "mujoco")]
pub mod walk;

/// Refused input: the message (naming the field) on stderr, nothing on stdout, exit code 2.
pub fn exit_input_error(source: &str, msg: &str) -> ! {
    exit_usage_error(&format!("{source}: {msg}"))
}

/// A refused input file, option value (out of range, unknown name, not finite) or combination
/// of options: the message on stderr, nothing on stdout, exit code 2 (clap's own usage errors
/// exit 2 too). Exit code 1 is left for what goes wrong while running (an output that cannot
/// be written, a simulation that fails).
pub fn exit_usage_error(msg: &str) -> ! {
    eprintln!("lipmpc: error: {msg}");
    std::process::exit(2)
}

/// One warning line per field of an input file that was not read (the spec allows extra
/// fields; a misspelt one would otherwise go unnoticed with its default taken).
pub fn warn_unknown(source: &str, unknown: &[lipmpc::input::UnknownField]) {
    for u in unknown {
        eprintln!("lipmpc: warning: {source}: {u}");
    }
}
