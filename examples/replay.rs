//! Replays a closed-loop run's planning cycles through the LIP-MPC planner, to look into one
//! cycle (its iteration log, its time alone) with the planner's warm state as it was in the run.
//!
//! `cargo build --release --example replay && target/release/examples/replay RUN [FROM [TO]]`:
//! `RUN` is a run's JSON from `lipmpc navigate --out DIR` (`DIR/runs/SUITE/PLANNER/NAME.json`, a
//! run of `lip-mpc` or `lip-mpc-original` on the LIP plant without faults; it holds its map and
//! its planner's name). Every cycle is planned again from the request the run gave the planner
//! (the recorded `x_0` and stance, the goal, the obstacles visible then); for the cycles
//! `FROM..=TO` (default: none) it prints the run's and the replay's iterations, status and solve
//! time, and at the end how many cycles of the whole run took other iterations than recorded (0:
//! the replay is faithful; the plant is not simulated, so a difference does not propagate).
//! `VERBOSE=1`: the solver's iteration log for the cycles in range; `REPEAT=r`: the run
//! replayed `r` times, reporting each cycle's fastest solve time (the minimum keeps out most of
//! the machine's interruptions). `PACE_SHIFT=off`: a new step's warm start repeats the last
//! control (`PlannerOptions::pace_shift`, on in the realtime options since session 17);
//! `WARM_SLACK_RATIO=r`: the solver's `warm_slack_ratio` (`inf`: keep every stored slack, as
//! before session 17); `RETRACK=off`: warm starts roll the last plan's steps out unchanged
//! (`PlannerOptions::retrack`, on since session 26). A replay with other options than the run's
//! takes other iterations.

use lipmpc::mpc::planner::PlannerOptions;
use lipmpc::mpc::{PlanRequest, Planner};
use lipmpc::params::{MpcParams, RobotParams};
use lipmpc::report::write::read_run;
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("replay: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [run, rest @ ..] = args.as_slice() else {
        return Err("usage: replay RUN [FROM [TO]]".into());
    };
    let result = read_run(Path::new(run))?;
    let (map, cycles) = (&result.scenario, &result.trace.cycles);
    let mpc = match result.metrics.planner.as_str() {
        "lip-mpc" => MpcParams::default(),
        "lip-mpc-original" => MpcParams::original(),
        other => return Err(format!("{run}: a run of `{other}`; the replay plans lip-mpc and lip-mpc-original")),
    };
    let number = |i: usize| -> Result<Option<usize>, String> {
        rest.get(i).map(|v| v.parse::<usize>().map_err(|e| format!("cycle `{v}`: {e}"))).transpose()
    };
    let from = number(0)?.unwrap_or(usize::MAX);
    let to = number(1)?.unwrap_or(from);
    let verbose = std::env::var("VERBOSE").is_ok();
    let repeat: usize = std::env::var("REPEAT").ok().and_then(|v| v.parse().ok()).unwrap_or(1).max(1);
    let pace_shift = std::env::var("PACE_SHIFT").map_or(true, |v| v != "off");
    let retrack = std::env::var("RETRACK").map_or(true, |v| v != "off");
    let mut settings = Planner::default_settings();
    if let Ok(v) = std::env::var("WARM_SLACK_RATIO") {
        settings.warm_slack_ratio = v.parse().map_err(|e| format!("WARM_SLACK_RATIO `{v}`: {e}"))?;
    }

    let mut fastest = vec![f64::INFINITY; cycles.len()];
    let mut replayed = Vec::with_capacity(cycles.len());
    for round in 0..repeat {
        let mut planner = Planner::with_settings(RobotParams::default(), mpc, settings.clone()).map_err(|e| e.to_string())?;
        planner.set_options(PlannerOptions { pace_shift, retrack, ..PlannerOptions::realtime() });
        replayed.clear();
        for (i, c) in cycles.iter().enumerate() {
            let shown = (from..=to).contains(&i) && round == 0;
            planner.set_verbose(verbose && shown);
            if shown && verbose {
                eprintln!("cycle {i} (t = {:.2} s):", c.t);
            }
            // the obstacles the planner saw: the map's and those that had appeared by then
            let mut obstacles = map.obstacles.clone();
            obstacles.extend(map.appear.iter().filter(|a| a.time <= c.t + 1e-9).map(|a| a.obstacle));
            let req = PlanRequest { state: c.state, stance: c.stance, goal: map.goal, obstacles };
            let plan = planner.plan(&req).map_err(|e| format!("cycle {i}: {e}"))?;
            fastest[i] = fastest[i].min(plan.solve_time_s);
            replayed.push((plan.iterations, plan.status_str()));
        }
    }
    for i in (from..=to).filter(|&i| i < cycles.len()) {
        let (c, (iters, status)) = (&cycles[i], replayed[i]);
        println!(
            "cycle {i:4} t {:6.2} s | run: {:3} it {:<14} {:8.3} ms | replay: {:3} it {:<14} {:8.3} ms{}",
            c.t,
            c.iterations,
            c.status,
            c.solve_time_s * 1e3,
            iters,
            status,
            fastest[i] * 1e3,
            if repeat > 1 { format!(" (fastest of {repeat})") } else { String::new() }
        );
    }
    let differ = cycles.iter().zip(&replayed).filter(|(c, r)| c.iterations != r.0).count();
    println!("{} cycles, {differ} with other iterations than the run's", cycles.len());
    Ok(())
}
