//! The `lipmpc` command line: a thin layer over the library.
use std::process::ExitCode;

fn main() -> ExitCode {
    eprintln!("lipmpc: no subcommands yet");
    ExitCode::from(2)
}
