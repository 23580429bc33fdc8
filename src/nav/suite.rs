//! Many independent runs: scenarios x planners, split deterministically into shards for batch
//! schedulers and run in parallel on threads. Results come back in job order whatever the
//! thread count, and every run's randomness depends only on the base seed and the scenario.

use super::faults::Faults;
use super::geometry::Shape;
use super::metrics::{Outcome, RunMetrics};
use super::planners;
use super::safe::SafeOptions;
use super::run::{run, LoopConfig, NavScenario, RunResult, RunTrace};
use crate::params::{MpcParams, RobotParams};
use crate::sim::lip::{Disturbances, LipPlant, LipPlantConfig};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Which world the runs happen in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sim {
    /// The exact LIP world ([`LipPlant`]).
    Lip,
    /// The Digit-class robot in MuJoCo under its 1 kHz task-space controller (needs the
    /// `mujoco` feature).
    Mujoco,
}

/// One run to do.
#[derive(Clone, Debug)]
pub struct Job {
    /// Name of the group the scenario came from (a directory name, or `files`).
    pub suite: String,
    /// The scenario to run.
    pub scenario: NavScenario,
    /// Name of the planner, as [`planners::make`] takes it.
    pub planner: String,
}

/// Settings shared by every run of a suite.
#[derive(Clone, Debug)]
pub struct SuiteConfig {
    /// Parameters of the robot.
    pub robot: RobotParams,
    /// The modified LIP-MPC's parameters (the other planners derive theirs).
    pub mpc: MpcParams,
    /// The world the runs happen in.
    pub sim: Sim,
    /// Disturbances of the LIP world; the seed is the suite's base seed.
    pub disturbances: Disturbances,
    /// The robot falls when the CoM is this far from the stance foot (LIP world).
    pub fall_distance: f64,
    /// Options of `lip-mpc-safe` (default [`SafeOptions::default`]).
    pub safe: SafeOptions,
    /// Faults of the loop; the seed is the suite's base seed.
    pub faults: Faults,
}

impl SuiteConfig {
    /// Settings for `robot` and `mpc`: the LIP world, no disturbances or faults, a fall at twice
    /// the leg reach, [`SafeOptions::default`].
    pub fn new(robot: RobotParams, mpc: MpcParams) -> SuiteConfig {
        SuiteConfig {
            robot,
            mpc,
            sim: Sim::Lip,
            disturbances: Disturbances::default(),
            fall_distance: 2.0 * mpc.leg_reach,
            safe: SafeOptions::default(),
            faults: Faults::default(),
        }
    }

    /// The exact LIP world of a run of `scenario`, at rest at its start, with the scenario's
    /// own disturbance stream.
    pub fn lip_plant(&self, scenario: &NavScenario) -> LipPlant {
        let mut disturbances = self.disturbances.clone();
        disturbances.seed = run_seed(self.disturbances.seed, &scenario.name);
        let pc = LipPlantConfig {
            com_height: self.robot.com_height,
            gravity: self.robot.gravity,
            step_duration: self.robot.step_duration,
            fall_distance: self.fall_distance,
            collision_growth: 0.2,
            disturbances,
        };
        let obstacles: &[Shape] = &scenario.obstacles;
        LipPlant::new(&pc, scenario.start.position, scenario.start.heading, obstacles)
    }

    /// The loop settings of a run: the robot's model, the MPC's safety margin and the suite's
    /// faults, the rest [`LoopConfig::default`].
    pub fn loop_config(&self) -> LoopConfig {
        LoopConfig {
            com_height: self.robot.com_height,
            gravity: self.robot.gravity,
            step_duration: self.robot.step_duration,
            safety_margin: self.mpc.safety_margin,
            faults: self.faults.clone(),
            ..LoopConfig::default()
        }
    }
}

/// Every (scenario, planner) pair, groups and scenarios in the given order, planners inner.
pub fn jobs(groups: &[(String, Vec<NavScenario>)], planners: &[String]) -> Vec<Job> {
    let mut out = Vec::new();
    for (suite, scenarios) in groups {
        for s in scenarios {
            for p in planners {
                out.push(Job { suite: suite.clone(), scenario: s.clone(), planner: p.clone() });
            }
        }
    }
    out
}

/// Parses `i/n` (0 <= i < n).
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let err = || format!("--shard must be `i/n` with 0 <= i < n, got `{s}`");
    let (a, b) = s.split_once('/').ok_or_else(err)?;
    let (i, n): (usize, usize) = (a.trim().parse().map_err(|_| err())?, b.trim().parse().map_err(|_| err())?);
    if n == 0 || i >= n {
        return Err(err());
    }
    Ok((i, n))
}

/// The jobs of shard `i` of `n`: every `n`-th job starting at `i` (shards are disjoint and
/// together cover all jobs).
pub fn shard(jobs: Vec<Job>, i: usize, n: usize) -> Vec<Job> {
    jobs.into_iter().enumerate().filter(|(k, _)| k % n == i).map(|(_, j)| j).collect()
}

/// FNV-1a, to derive a run's seed from the scenario name.
fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// The seed of a scenario's random stream (the same for every planner, so they face the same
/// disturbance statistics).
pub fn run_seed(base: u64, scenario: &str) -> u64 {
    base ^ fnv(scenario)
}

fn failed(job: &Job, reason: String) -> RunResult {
    RunResult {
        metrics: RunMetrics {
            suite: job.suite.clone(),
            scenario: job.scenario.name.clone(),
            planner: job.planner.clone(),
            outcome: Outcome::PlannerError,
            reason: Some(reason),
            finish: false,
            violate: false,
            enter: false,
            collide: false,
            fell: false,
            enter_at_steps: false,
            path_length: 0.0,
            time_to_goal: None,
            sim_time: 0.0,
            min_clearance: None,
            min_clearance_inflated: None,
            solve_time_p50: 0.0,
            solve_time_p99: 0.0,
            solve_time_max: 0.0,
            cycle_cpu_p99: 0.0,
            cycle_cpu_max: 0.0,
            iterations_mean: 0.0,
            iterations_max: 0,
            cycles: 0,
            violating_cycles: 0,
            steps: 0,
            faults: Default::default(),
        },
        scenario: job.scenario.clone(),
        trace: RunTrace { samples: vec![], footsteps: vec![], cycles: vec![], plans: vec![] },
    }
}

/// One run. A planner that cannot be built gives a failed run with the reason.
pub fn run_job(job: &Job, cfg: &SuiteConfig) -> RunResult {
    let mut planner = match planners::make(&job.planner, &cfg.robot, &cfg.mpc, &cfg.safe) {
        Ok(p) => p,
        Err(e) => return failed(job, format!("planner could not be built: {e}")),
    };
    let mut lc = cfg.loop_config();
    lc.faults.seed = run_seed(cfg.faults.seed, &job.scenario.name);
    if let Err(e) = world_supports(cfg.sim, &job.scenario, &cfg.faults) {
        return failed(job, e);
    }
    let mut result = match cfg.sim {
        Sim::Lip => {
            let mut plant = cfg.lip_plant(&job.scenario);
            run(&job.scenario, planner.as_mut(), &mut plant, &lc)
        }
        Sim::Mujoco => match mujoco_plant(job, cfg) {
            Ok(mut plant) => run(&job.scenario, planner.as_mut(), plant.as_mut(), &lc),
            Err(e) => return failed(job, e),
        },
    };
    result.metrics.suite = job.suite.clone();
    result
}

/// Faults a world cannot produce are refused before the run: obstacles appear only in the LIP
/// world (the MuJoCo scene is built once), pushes need a body (MuJoCo).
pub fn world_supports(sim: Sim, scenario: &NavScenario, faults: &Faults) -> Result<(), String> {
    if sim == Sim::Mujoco && !scenario.appear.is_empty() {
        return Err(format!("scenario `{}`: obstacles that appear (`appear`) need the LIP world", scenario.name));
    }
    if sim == Sim::Lip && !faults.pushes.is_empty() {
        return Err("pushes need the MuJoCo world (the LIP world has velocity kicks: `kick_rate`)".into());
    }
    Ok(())
}

#[cfg(feature = "mujoco")]
fn mujoco_plant(job: &Job, cfg: &SuiteConfig) -> Result<Box<dyn super::plant::Plant>, String> {
    let plant = crate::sim::mujoco::plant::MujocoPlant::new(&job.scenario, cfg.robot.com_height, cfg.robot.step_duration)
        .map_err(|e| format!("the MuJoCo simulation could not be built: {e}"))?;
    Ok(Box::new(plant))
}

#[cfg(not(feature = "mujoco"))]
fn mujoco_plant(_: &Job, _: &SuiteConfig) -> Result<Box<dyn super::plant::Plant>, String> {
    Err("this build has no MuJoCo simulation (build with `--features mujoco`)".into())
}

/// Run `jobs` on `threads` threads; `progress(done, total)` is called after each run.
/// Results are in job order.
pub fn run_all(jobs: &[Job], cfg: &SuiteConfig, threads: usize, progress: &(dyn Fn(usize, usize) + Sync)) -> Vec<RunResult> {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<RunResult>>> = Mutex::new(vec![None; jobs.len()]);
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1).min(jobs.len().max(1)) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= jobs.len() {
                    break;
                }
                // a planner that panics fails its run, not the suite
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_job(&jobs[i], cfg)))
                    .unwrap_or_else(|p| {
                        let msg = p
                            .downcast_ref::<String>()
                            .cloned()
                            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                            .unwrap_or_else(|| "unknown panic".into());
                        failed(&jobs[i], format!("the run panicked: {msg}"))
                    });
                slots.lock().expect("no panics while holding the lock")[i] = Some(r);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, jobs.len());
            });
        }
    });
    slots.into_inner().expect("threads joined").into_iter().map(|r| r.expect("every job ran")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_jobs() {
        assert_eq!(parse_shard("1/3"), Ok((1, 3)));
        assert!(parse_shard("3/3").is_err() && parse_shard("a/2").is_err() && parse_shard("1").is_err());
        let s = |n: &str| NavScenario {
            name: n.into(),
            start: crate::scenario::Start { position: [0.0, 0.0], heading: 0.0 },
            goal: [1.0, 1.0],
            obstacles: vec![],
            appear: vec![],
        };
        let all = jobs(&[("g".into(), vec![s("a"), s("b"), s("c")])], &["p".into(), "q".into()]);
        assert_eq!(all.len(), 6);
        let mut seen: Vec<(String, String)> = (0..4)
            .flat_map(|i| shard(all.clone(), i, 4))
            .map(|j| (j.scenario.name, j.planner))
            .collect();
        seen.sort();
        let mut want: Vec<(String, String)> = all.iter().map(|j| (j.scenario.name.clone(), j.planner.clone())).collect();
        want.sort();
        assert_eq!(seen, want);
    }
}
