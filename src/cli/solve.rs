//! `lipmpc solve PROBLEM.json|-`: solves one problem file (spec §3) and prints the solution
//! object (spec §4) on stdout. Refused input prints a message naming the field on stderr, nothing
//! on stdout, and exits with code 2 (as clap does for bad arguments).

use crate::cli::{exit_input_error, warn_unknown};
use lipmpc::mpc::planner::FEASIBILITY_TOL;
use lipmpc::mpc::{Plan, Planner, ProblemFile};
use serde::Serialize;
use std::io::Read;

#[derive(clap::Args, Debug)]
pub struct SolveArgs {
    /// Problem file (JSON, spec section 3), or `-` for standard input.
    pub problem: String,
    /// Pretty-print the solution.
    #[arg(long)]
    pub pretty: bool,
    /// Scaled KKT tolerance of the solver (default 1e-9).
    #[arg(long)]
    pub tol: Option<f64>,
    /// Iteration limit of the solver (default 200).
    #[arg(long)]
    pub max_iter: Option<usize>,
    /// Print one line per solver iteration on stderr (our solver's; IPOPT stays silent, as its
    /// output would go to stdout).
    #[arg(long)]
    pub verbose: bool,
    /// The solver: `stageipm` (ours, the default) or `ipopt` (the reference, from the planner's
    /// first cold guess; needs a build with `--features ipopt`).
    #[arg(long, value_enum, default_value_t = SolverChoice::Stageipm)]
    pub solver: SolverChoice,
}

/// Which solver `solve` uses.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverChoice {
    /// This project's interior-point solver, with the planner's multistart.
    Stageipm,
    /// IPOPT on the same problem (a build with `--features ipopt`).
    Ipopt,
}

/// Spec §4's solution object, fields in the spec's order.
#[derive(Serialize)]
pub struct Solution<'a> {
    pub status: &'static str,
    pub objective: f64,
    pub controls: &'a [[f64; 3]],
    pub states: &'a [[f64; 5]],
    pub iterations: usize,
    pub solve_time_s: f64,
    pub max_violation: f64,
}

impl<'a> Solution<'a> {
    pub fn new(plan: &'a Plan) -> Self {
        Solution {
            status: plan.status_str(),
            objective: plan.objective,
            controls: &plan.controls,
            states: &plan.states,
            iterations: plan.iterations,
            solve_time_s: plan.solve_time_s,
            max_violation: plan.max_violation,
        }
    }
}

/// A plan that is not `optimal` is still printed (spec §4: the status says so, exit code 0), and
/// one line on stderr says what was printed instead, so a script that reads only the exit code or
/// a person reading the terminal is not handed an unsafe plan unnoticed.
fn warn_unmet(source: &str, plan: &Plan) {
    let (status, reported) = (plan.status.as_str(), plan.status_str());
    let why = match reported {
        "optimal" => return,
        "infeasible" => "no plan meets every constraint; printed the least-violating plan found".to_string(),
        _ if status == reported => format!("the solver stopped before optimality ({status}); printed its best plan"),
        _ => format!("the solver stopped before optimality ({status}, reported as `{reported}`); printed its best plan"),
    };
    let rows = if plan.max_violation <= FEASIBILITY_TOL {
        "it meets every constraint".to_string()
    } else {
        format!("it breaks a constraint by {:.2e}", plan.max_violation)
    };
    eprintln!("lipmpc: warning: {source}: {why}, and {rows}");
}

pub fn run(args: SolveArgs) -> Result<(), String> {
    // The planner contains a panic inside the solver (that attempt is discarded); say so in
    // one line instead of the default panic report.
    std::panic::set_hook(Box::new(|info| {
        eprintln!("lipmpc: warning: internal solver failure, attempt discarded: {info}");
    }));
    let text = if args.problem == "-" {
        let mut s = String::new();
        if let Err(e) = std::io::stdin().read_to_string(&mut s) {
            exit_input_error("standard input", &e.to_string());
        }
        s
    } else {
        std::fs::read_to_string(&args.problem).unwrap_or_else(|e| exit_input_error(&args.problem, &e.to_string()))
    };
    let file = ProblemFile::parse(&text).unwrap_or_else(|e| exit_input_error(&args.problem, &e.to_string()));
    warn_unknown(&args.problem, &file.unknown);
    let mut settings = Planner::default_settings();
    if let Some(tol) = args.tol {
        if !(tol.is_finite() && tol > 0.0) {
            exit_input_error("--tol", "must be positive and finite");
        }
        settings.tol = tol;
    }
    if let Some(m) = args.max_iter {
        if m == 0 {
            exit_input_error("--max-iter", "must be at least 1");
        }
        settings.max_iter = m;
    }
    settings.verbose = args.verbose;
    let plan = match args.solver {
        SolverChoice::Stageipm => {
            let mut planner = Planner::with_settings(file.robot, file.mpc, settings)
                .unwrap_or_else(|e| exit_input_error(&args.problem, &e.to_string()));
            planner.plan(&file.request).unwrap_or_else(|e| exit_input_error(&args.problem, &e.to_string()))
        }
        SolverChoice::Ipopt => plan_with_ipopt(&args, &file)?,
    };
    warn_unmet(&args.problem, &plan);
    let v = Solution::new(&plan);
    let out = if args.pretty { serde_json::to_string_pretty(&v) } else { serde_json::to_string(&v) }
        .map_err(|e| format!("writing the solution: {e}"))?;
    println!("{out}");
    Ok(())
}

/// `--solver ipopt`: IPOPT at the command's `--tol` and `--max-iter` (else IPOPT's 3000
/// iterations; ours count per cold start, IPOPT makes one solve).
/// A refused input exits 2 as for our solver; IPOPT failing to run is a failure (exit 1).
#[cfg(feature = "ipopt")]
fn plan_with_ipopt(args: &SolveArgs, file: &ProblemFile) -> Result<Plan, String> {
    use lipmpc::mpc::reference::{plan_with_ipopt, ReferenceError, ReferenceSettings};
    let d = ReferenceSettings::default();
    let reference = ReferenceSettings { tol: args.tol.unwrap_or(d.tol), max_iter: args.max_iter.unwrap_or(d.max_iter) };
    match plan_with_ipopt(file.robot, file.mpc, &file.request, reference) {
        Ok(plan) => Ok(plan),
        Err(ReferenceError::Input(e)) => exit_input_error(&args.problem, &e.to_string()),
        Err(e) => Err(e.to_string()),
    }
}

/// `--solver ipopt` in a build without IPOPT: refused as an option value this build cannot use.
#[cfg(not(feature = "ipopt"))]
fn plan_with_ipopt(_args: &SolveArgs, _file: &ProblemFile) -> Result<Plan, String> {
    crate::cli::exit_usage_error("--solver ipopt: this build has no IPOPT (rebuild with `--features ipopt`, which links coinor-libipopt)")
}
