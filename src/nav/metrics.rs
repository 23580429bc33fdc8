//! Per-run metrics and the suite's Table I (the paper's counts, plus distances and timings).

use super::run::{Cycle, RunResult};
use serde::{Deserialize, Serialize};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// CoM within the goal tolerance.
    Finished,
    /// Touched a true obstacle.
    Collision,
    /// The robot fell (the plant reported a fall).
    Fell,
    /// Simulated time ran out.
    Timeout,
    /// The planner returned an error (see `reason`).
    PlannerError,
}

/// Metrics of one run (the spec's section 5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunMetrics {
    /// Group of the scenario (its directory name, or `files`); empty for a lone run.
    #[serde(default)]
    pub suite: String,
    /// Name of the scenario.
    pub scenario: String,
    /// Name of the planner (`lip-mpc`, `dd-mpc`, ...).
    pub planner: String,
    /// How the run ended.
    pub outcome: Outcome,
    /// Why the run failed, when it did.
    pub reason: Option<String>,
    /// Reached the goal.
    pub finish: bool,
    /// Some cycle returned no solution meeting every constraint.
    pub violate: bool,
    /// The CoM entered some inflated obstacle (`h < 0`).
    pub enter: bool,
    /// The robot touched a true obstacle (LIP world: CoM inside the true obstacle grown by 0.2 m).
    pub collide: bool,
    /// The robot fell.
    pub fell: bool,
    /// The CoM was inside an inflated obstacle at some touchdown (the instants the DCBF
    /// constrains); `enter` also counts the motion within steps.
    #[serde(default)]
    pub enter_at_steps: bool,
    /// Length of the CoM path (m).
    pub path_length: f64,
    /// Simulated time at which the goal was reached.
    pub time_to_goal: Option<f64>,
    /// Simulated time of the run.
    pub sim_time: f64,
    /// Smallest signed distance (m) of the CoM to a true obstacle and to an inflated one
    /// (none without obstacles).
    pub min_clearance: Option<f64>,
    /// Smallest signed distance (m) of the CoM to an obstacle inflated by the safety margin `d`;
    /// none without obstacles.
    pub min_clearance_inflated: Option<f64>,
    /// Planner solve-time percentiles over the run's cycles (s).
    pub solve_time_p50: f64,
    /// 99th percentile (nearest rank) of the cycles' solve times (s).
    pub solve_time_p99: f64,
    /// Largest solve time of the run's cycles (s).
    pub solve_time_max: f64,
    /// Percentiles of the planner calls' thread CPU time (s; [`super::clock`]): the whole
    /// cycle's work, the planner's own beside its solves.
    #[serde(default)]
    pub cycle_cpu_p99: f64,
    /// Largest thread CPU time of the run's planner calls (s); 0 where there is no thread clock.
    #[serde(default)]
    pub cycle_cpu_max: f64,
    /// Mean solver iterations per cycle; 0 without cycles.
    pub iterations_mean: f64,
    /// Most solver iterations of one cycle.
    pub iterations_max: usize,
    /// Planner cycles recorded: the calls that returned a command (skipped cycles and a failed
    /// call are not counted).
    pub cycles: usize,
    /// Cycles whose solution did not meet every constraint.
    pub violating_cycles: usize,
    /// Executed steps (touchdowns), the initial stance foot not counted.
    pub steps: usize,
    /// What the loop's faults did (all zero without faults).
    #[serde(default)]
    pub faults: super::faults::FaultCounts,
}

/// Nearest-rank percentile of `v` (sorted in place); 0 for an empty slice.
pub fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let rank = ((p / 100.0) * v.len() as f64).ceil() as usize;
    v[rank.clamp(1, v.len()) - 1]
}

/// One row of Table I.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    /// Planner name.
    pub planner: String,
    /// Runs of this planner.
    pub runs: usize,
    /// Runs that reached the goal.
    pub finish: usize,
    /// Runs with some cycle whose solution did not meet every constraint.
    pub violate: usize,
    /// Runs whose CoM entered some inflated obstacle.
    pub enter: usize,
    /// Runs that touched a true obstacle.
    pub collide: usize,
    /// Runs in which the robot fell.
    pub fell: usize,
    /// Runs whose CoM was inside an inflated obstacle at some touchdown.
    #[serde(default)]
    pub enter_at_steps: usize,
    /// Runs that ended in [`Outcome::PlannerError`] (also planners that could not be built,
    /// unsupported worlds and runs that panicked).
    pub planner_errors: usize,
    /// Mean over finished runs.
    pub mean_time_to_goal: Option<f64>,
    /// Mean CoM path length over finished runs (m).
    pub mean_path_length: Option<f64>,
    /// Smallest over all runs.
    pub min_clearance: Option<f64>,
    /// Smallest inflated clearance over all runs (m).
    pub min_clearance_inflated: Option<f64>,
    /// Over all cycles of all runs.
    pub solve_time_p50: f64,
    /// 99th percentile of the solve times over all cycles of all runs (s).
    pub solve_time_p99: f64,
    /// Largest solve time over all cycles of all runs (s).
    pub solve_time_max: f64,
    /// Over all cycles of all runs: the planner calls' thread CPU time.
    #[serde(default)]
    pub cycle_cpu_p99: f64,
    /// Largest thread CPU time of one planner call over all runs (s).
    #[serde(default)]
    pub cycle_cpu_max: f64,
    /// Mean solver iterations per cycle over all cycles of all runs; 0 without cycles.
    pub iterations_mean: f64,
    /// Most solver iterations of one cycle over all runs.
    pub iterations_max: usize,
}

/// Table I over runs (grouped by planner, in the order `planners` gives): the counts from the
/// runs' metrics, the time percentiles over the cycles of their traces.
pub fn table(planners: &[String], results: &[&RunResult]) -> Vec<TableRow> {
    let runs: Vec<&RunMetrics> = results.iter().map(|r| &r.metrics).collect();
    let cycle_times = |i: usize, time: fn(&Cycle) -> f64| results[i].trace.cycles.iter().map(time);
    planners
        .iter()
        .map(|p| {
            let idx: Vec<usize> = (0..runs.len()).filter(|&i| &runs[i].planner == p).collect();
            let count = |f: &dyn Fn(&RunMetrics) -> bool| idx.iter().filter(|&&i| f(runs[i])).count();
            let fin: Vec<&RunMetrics> = idx.iter().map(|&i| runs[i]).filter(|r| r.finish).collect();
            let mean = |f: &dyn Fn(&RunMetrics) -> f64| {
                (!fin.is_empty()).then(|| fin.iter().map(|r| f(r)).sum::<f64>() / fin.len() as f64)
            };
            let mut times: Vec<f64> = idx.iter().flat_map(|&i| cycle_times(i, |c| c.solve_time_s)).collect();
            let mut cpu: Vec<f64> = idx.iter().flat_map(|&i| cycle_times(i, |c| c.cpu_time_s)).collect();
            let cycles: usize = idx.iter().map(|&i| runs[i].cycles).sum();
            let iters: f64 = idx.iter().map(|&i| runs[i].iterations_mean * runs[i].cycles as f64).sum();
            TableRow {
                planner: p.clone(),
                runs: idx.len(),
                finish: count(&|r| r.finish),
                violate: count(&|r| r.violate),
                enter: count(&|r| r.enter),
                collide: count(&|r| r.collide),
                fell: count(&|r| r.fell),
                enter_at_steps: count(&|r| r.enter_at_steps),
                planner_errors: count(&|r| r.outcome == Outcome::PlannerError),
                mean_time_to_goal: mean(&|r| r.time_to_goal.unwrap_or(f64::NAN)),
                mean_path_length: mean(&|r| r.path_length),
                min_clearance: idx.iter().filter_map(|&i| runs[i].min_clearance).reduce(f64::min),
                min_clearance_inflated: idx.iter().filter_map(|&i| runs[i].min_clearance_inflated).reduce(f64::min),
                solve_time_p50: percentile(&mut times, 50.0),
                solve_time_p99: percentile(&mut times, 99.0),
                solve_time_max: percentile(&mut times, 100.0),
                cycle_cpu_p99: percentile(&mut cpu, 99.0),
                cycle_cpu_max: percentile(&mut cpu, 100.0),
                iterations_mean: if cycles > 0 { iters / cycles as f64 } else { 0.0 },
                iterations_max: idx.iter().map(|&i| runs[i].iterations_max).max().unwrap_or(0),
            }
        })
        .collect()
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("-".to_string(), |x| format!("{x:.digits$}"))
}

impl TableRow {
    /// The row's cells in table order, formatted once for the text table and the HTML report:
    /// planner, runs, the paper's four counts, enter at touchdowns, fell, errors, mean time to
    /// goal, mean path, clearances (true, inflated), solve time p50/p99/max in ms, the planner
    /// calls' CPU time p99/max in ms, mean iterations.
    pub fn cells(&self) -> [String; 19] {
        [
            self.planner.clone(),
            self.runs.to_string(),
            self.finish.to_string(),
            self.violate.to_string(),
            self.enter.to_string(),
            self.collide.to_string(),
            self.enter_at_steps.to_string(),
            self.fell.to_string(),
            self.planner_errors.to_string(),
            opt(self.mean_time_to_goal, 1),
            opt(self.mean_path_length, 2),
            opt(self.min_clearance, 3),
            opt(self.min_clearance_inflated, 3),
            format!("{:.3}", self.solve_time_p50 * 1e3),
            format!("{:.3}", self.solve_time_p99 * 1e3),
            format!("{:.3}", self.solve_time_max * 1e3),
            format!("{:.3}", self.cycle_cpu_p99 * 1e3),
            format!("{:.3}", self.cycle_cpu_max * 1e3),
            format!("{:.1}", self.iterations_mean),
        ]
    }
}

/// Table I as plain text (the paper's four counts first).
pub fn format_table(rows: &[TableRow]) -> String {
    let mut s = format!(
        "{:<18} {:>5} {:>6} {:>7} {:>5} {:>7} | {:>7} {:>4} {:>6} {:>8} {:>7} {:>7} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>6}\n",
        "Planner", "Runs", "Finish", "Violate", "Enter", "Collide", "Enter@T", "Fell", "Errors", "T_goal/s", "Path/m",
        "Clr/m", "ClrInf", "p50/ms", "p99/ms", "max/ms", "cpu99/ms", "cpumax/ms", "Iters"
    );
    for r in rows {
        let c = r.cells();
        s += &format!(
            "{:<18} {:>5} {:>6} {:>7} {:>5} {:>7} | {:>7} {:>4} {:>6} {:>8} {:>7} {:>7} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>6}\n",
            c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13], c[14], c[15], c[16], c[17], c[18]
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let mut v: Vec<f64> = (1..=100).rev().map(|i| i as f64).collect();
        assert_eq!(percentile(&mut v, 50.0), 50.0);
        assert_eq!(percentile(&mut v, 99.0), 99.0);
        assert_eq!(percentile(&mut v, 100.0), 100.0);
        assert_eq!(percentile(&mut [3.0], 50.0), 3.0);
        assert_eq!(percentile(&mut [], 50.0), 0.0);
    }
}
