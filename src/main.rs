//! The `lipmpc` command line: a thin layer over the library. Each subcommand lives in
//! `src/cli/<name>.rs` as an `Args` struct and a `run` function returning `Result<(), String>`;
//! an `Err` is printed on stderr and the process exits non-zero.
use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod cli;

#[derive(Parser)]
#[command(name = "lipmpc", version, about = "Unified path and gait planning for bipedal robots (LIP-MPC with DCBFs)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

// (parsed once per process: the size of the navigate variant's options does not matter)
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Solve one LIP-MPC problem file and print the solution as JSON.
    Solve(cli::solve::SolveArgs),
    /// Closed-loop navigation runs with Table I, pictures and an HTML report.
    Navigate(cli::navigate::NavigateArgs),
    /// Merge the results of `navigate --out` directories into one table and report.
    Report(cli::report::ReportArgs),
    /// Walk the MuJoCo Digit-class robot on LIP footsteps (needs the `mujoco` feature).
    #[cfg(feature = "mujoco")]
    Walk(cli::walk::WalkArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), String> = match cli.command {
        Command::Solve(a) => cli::solve::run(a),
        Command::Navigate(a) => cli::navigate::run(a),
        Command::Report(a) => cli::report::run(a),
        #[cfg(feature = "mujoco")]
        Command::Walk(a) => cli::walk::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("lipmpc: error: {msg}");
            ExitCode::FAILURE
        }
    }
}
