//! `lipmpc report DIR...`: merge the results of several `navigate --out` directories (e.g. the
//! shards of one suite) into one Table I and one report.

use crate::cli::exit_usage_error;
use lipmpc::nav::planners::{table_order, PLANNERS};
use lipmpc::params::MpcParams;
use lipmpc::report::write::{read_runs, tables, tables_text, write_summary};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// Result directories written by `lipmpc navigate --out`.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the merged table and report go (default: the first directory).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(args: ReportArgs) -> Result<(), String> {
    let mut results = Vec::new();
    // a directory that holds no readable runs is refused input (exit 2), as in `navigate`
    for d in &args.dirs {
        results.extend(read_runs(d).unwrap_or_else(|e| exit_usage_error(&e)));
    }
    // the same run present twice (e.g. a directory given twice) counts once
    let mut seen = std::collections::HashSet::new();
    results.retain(|r| seen.insert((r.metrics.suite.clone(), r.metrics.planner.clone(), r.metrics.scenario.clone())));
    results.sort_by(|a, b| {
        (&a.metrics.suite, &a.metrics.scenario, table_order(&a.metrics.planner))
            .cmp(&(&b.metrics.suite, &b.metrics.scenario, table_order(&b.metrics.planner)))
    });
    if results.is_empty() {
        exit_usage_error("no run results found");
    }
    // (a planner beyond these with runs here, as lip-mpc-ipopt, is tabled after them)
    let planners: Vec<String> = PLANNERS.iter().map(|s| s.to_string()).collect();
    println!("{}", tables_text(&tables(&results, &planners)));
    let out = args.out.unwrap_or_else(|| args.dirs[0].clone());
    let mpc = MpcParams::default();
    let notes = vec![format!("{} runs merged from {}.", results.len(), args.dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", "))];
    write_summary(&out, &results, &planners, &notes, mpc.safety_margin, mpc.vx)?;
    eprintln!("lipmpc: report: {}", out.join("report.html").display());
    Ok(())
}
