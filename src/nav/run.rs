//! The closed navigation loop (spec section 5): at 20 Hz of simulated time, predict the
//! end-of-step state from the measured state and the time left in the step, ask the planner for
//! the next footstep, send it to the plant; measure the true path for the metrics.

use super::clock::thread_cpu_time;
use super::faults::{FaultCounts, FaultStream, Faults};
use super::geometry::{Geometry, Shape};
use super::metrics::{percentile, Outcome, RunMetrics};
use super::plant::{Foot, Measurement, Plant, PlantEvent};
use super::planner::{NavPlanner, PlanContext};
use crate::sim::lip::lip_flow;
use serde::{Deserialize, Serialize};

pub use crate::scenario::Scenario as NavScenario;

/// Timing and judging of a run.
#[derive(Clone, Debug)]
pub struct LoopConfig {
    /// Planner rate (Hz of simulated time). Spec: 20.
    pub planner_rate: f64,
    /// Plant sub-steps per planner cycle (metrics are sampled at every sub-step).
    pub substeps: usize,
    /// Spec: 120 s.
    pub max_time: f64,
    /// Spec: 0.5 m.
    pub goal_tolerance: f64,
    /// The planner's model, used to predict the end-of-step state.
    pub com_height: f64,
    /// Gravity of the planner's model (m/s^2).
    pub gravity: f64,
    /// Step duration `T` of the planner's model (s).
    pub step_duration: f64,
    /// Safety margin `d` of the inflated obstacles (for `enter` and the inflated clearance).
    pub safety_margin: f64,
    /// Faults of the loop (default: none).
    pub faults: Faults,
}

impl Default for LoopConfig {
    fn default() -> Self {
        LoopConfig {
            planner_rate: 20.0,
            substeps: 5,
            max_time: 120.0,
            goal_tolerance: 0.5,
            com_height: 1.0,
            gravity: 9.81,
            step_duration: 0.4,
            safety_margin: 0.4,
            faults: Faults::default(),
        }
    }
}

/// One sample of the true motion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Simulated time (s).
    pub t: f64,
    /// `[px, vx, py, vy]`
    pub com: [f64; 4],
    /// Heading (rad).
    pub heading: f64,
}

impl Sample {
    /// Speed along the heading.
    pub fn forward_speed(&self) -> f64 {
        self.heading.cos() * self.com[1] + self.heading.sin() * self.com[3]
    }
    /// Speed to the left of the heading (m/s).
    pub fn lateral_speed(&self) -> f64 {
        -self.heading.sin() * self.com[1] + self.heading.cos() * self.com[3]
    }
}

/// An executed step: the foot that landed, where, and the true state at touchdown.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Footstep {
    /// Touchdown time (s); 0 for the initial stance foot.
    pub t: f64,
    /// The foot that landed.
    pub foot: Foot,
    /// Where it landed (m, global frame).
    pub position: [f64; 2],
    /// True CoM `[px, vx, py, vy]` and heading at touchdown (end of the previous step).
    pub com: [f64; 4],
    /// True heading at touchdown (rad).
    pub heading: f64,
    /// Heading change commanded for the step on this foot.
    pub heading_change: f64,
}

/// One planner cycle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cycle {
    /// Simulated time of the cycle (s).
    pub t: f64,
    /// The predicted end-of-step state the planner got (`x_0`).
    #[serde(default)]
    pub state: [f64; 5],
    /// The foot that lands at the end of the current step (the MPC's `stance`).
    pub stance: Foot,
    /// Solver status (`optimal`, `infeasible`, ...).
    pub status: String,
    /// The returned plan met every constraint (to 1e-6).
    pub feasible: bool,
    /// Solver iterations of the cycle, over all its solves.
    pub iterations: usize,
    /// Solver wall time of the cycle, over all its solves (s).
    pub solve_time_s: f64,
    /// CPU time of the whole planner call (the solves and the planner's own work) on its
    /// thread ([`super::clock`]); 0 where there is no thread clock.
    #[serde(default)]
    pub cpu_time_s: f64,
    /// Largest constraint violation of the returned plan (recomputed from its controls).
    pub max_violation: f64,
    /// Commanded landing position of the swing foot (m).
    pub landing: [f64; 2],
    /// Commanded heading change over the next step (rad).
    pub heading_change: f64,
    /// The solver was starved on purpose this cycle (a fault).
    #[serde(default)]
    pub starved: bool,
    /// The plan was the last feasible one, shifted (the solve stopped early).
    #[serde(default)]
    pub fallback: bool,
}

/// Everything a run produced: what is judged and what is drawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunTrace {
    /// The true motion, one sample per planner cycle (plus the final state).
    pub samples: Vec<Sample>,
    /// Executed steps, the initial stance foot first (at `t = 0`).
    pub footsteps: Vec<Footstep>,
    /// The planner cycles that returned a command, in order (a skipped cycle has none).
    pub cycles: Vec<Cycle>,
    /// The planner's predicted CoM path at the first cycle of each step.
    pub plans: Vec<Vec<[f64; 2]>>,
}

/// A run: its metrics and its trace.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// What is judged.
    pub metrics: RunMetrics,
    /// The scenario that was run.
    pub scenario: NavScenario,
    /// What is drawn: motion, steps, cycles and plans.
    pub trace: RunTrace,
}

/// The planner's `x_0`: the measured state flowed to the end of the current step about the
/// stance foot (continuous LIP of the planner's model), the heading at its current rate.
pub fn predict_end_of_step(m: &Measurement, cfg: &LoopConfig) -> [f64; 5] {
    let beta = (cfg.gravity / cfg.com_height).sqrt();
    let left = (cfg.step_duration - m.time_in_step).max(0.0);
    let (px, vx) = lip_flow(m.com[0], m.com[1], m.stance_position[0], beta, left);
    let (py, vy) = lip_flow(m.com[2], m.com[3], m.stance_position[1], beta, left);
    [px, vx, py, vy, m.heading + m.heading_rate * left]
}

/// Running judgement of the true motion.
struct Judge {
    true_shapes: Vec<Shape>,
    inflated: Vec<Shape>,
    min_clear: f64,
    min_clear_inflated: f64,
    enter: bool,
    enter_at_steps: bool,
    path_length: f64,
    last: Option<[f64; 2]>,
}

impl Judge {
    fn new(obstacles: &[Shape], margin: f64) -> Self {
        Judge {
            true_shapes: obstacles.to_vec(),
            inflated: obstacles.iter().map(|s| s.grown(margin)).collect(),
            min_clear: f64::INFINITY,
            min_clear_inflated: f64::INFINITY,
            enter: false,
            enter_at_steps: false,
            path_length: 0.0,
            last: None,
        }
    }
    /// An obstacle that appeared: judged from now on.
    fn add(&mut self, s: Shape, margin: f64) {
        self.true_shapes.push(s);
        self.inflated.push(s.grown(margin));
    }

    fn touchdown(&mut self, p: [f64; 2]) {
        self.enter_at_steps |= self.inflated.iter().any(|s| s.barrier_value(p) < 0.0);
    }

    fn see(&mut self, p: [f64; 2]) {
        for s in &self.true_shapes {
            self.min_clear = self.min_clear.min(s.signed_distance(p));
        }
        for s in &self.inflated {
            self.min_clear_inflated = self.min_clear_inflated.min(s.signed_distance(p));
            self.enter |= s.barrier_value(p) < 0.0;
        }
        if let Some(q) = self.last {
            self.path_length += ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
        }
        self.last = Some(p);
    }
}

/// Drive `plant` with `planner` on `scenario` until the goal, a failure, or the time limit.
pub fn run(scenario: &NavScenario, planner: &mut dyn NavPlanner, plant: &mut dyn Plant, cfg: &LoopConfig) -> RunResult {
    let period = 1.0 / cfg.planner_rate;
    let dt = period / cfg.substeps as f64;
    let mut judge = Judge::new(&scenario.obstacles, cfg.safety_margin);
    let mut trace = RunTrace { samples: Vec::new(), footsteps: Vec::new(), cycles: Vec::new(), plans: Vec::new() };
    let mut events = Vec::new();
    let first = plant.measure();
    let truth = plant.truth();
    trace.footsteps.push(Footstep {
        t: 0.0,
        foot: first.stance,
        position: first.stance_position,
        com: truth.com,
        heading: truth.heading,
        heading_change: 0.0,
    });
    judge.see([truth.com[0], truth.com[2]]);
    let mut outcome = None;
    let mut reason = None;
    let mut time_to_goal = None;
    let mut collide = false;
    let mut fell = false;
    let mut cycle = 0usize;
    let mut plan_this_step = true;
    let mut sim_time = 0.0;
    let mut faults = FaultStream::new(&cfg.faults);
    let mut counts = FaultCounts::default();
    // what the planner sees: the scenario's obstacles and those that appeared so far
    let mut visible: Vec<Shape> = scenario.obstacles.clone();
    let mut appeared = 0;
    let mut pushes = cfg.faults.pushes.clone();
    pushes.sort_by(|a, b| a.time.total_cmp(&b.time));
    let mut pushed = 0;
    let mut last_measure: Option<Measurement> = None;
    // the last command's planned steps and the step count when it was made
    let mut last_plan: Option<(Vec<[f64; 3]>, usize)> = None;
    while outcome.is_none() {
        let t = cycle as f64 * period;
        if t >= cfg.max_time - 1e-9 {
            outcome = Some(Outcome::Timeout);
            reason = Some(format!("goal not reached in {} s", cfg.max_time));
            break;
        }
        let truth = plant.truth();
        trace.samples.push(Sample { t: plant.time(), com: truth.com, heading: truth.heading });
        while let Some(a) = scenario.appear.get(appeared).filter(|a| a.time <= t + 1e-9) {
            if let Err(e) = plant.obstacle_appears(&a.obstacle) {
                outcome = Some(Outcome::PlannerError);
                reason = Some(format!("obstacle {} could not appear at t = {t:.2} s: {e}", visible.len()));
                break;
            }
            judge.add(a.obstacle, cfg.safety_margin);
            visible.push(a.obstacle);
            appeared += 1;
        }
        if outcome.is_some() {
            break;
        }
        let measured = plant.measure();
        let m = match (cfg.faults.delay, last_measure) {
            // the estimate of the last cycle; the contact state is current
            (true, Some(old)) => {
                counts.delayed_cycles += 1;
                Measurement { com: old.com, heading: old.heading, ..measured }
            }
            _ => measured,
        };
        last_measure = Some(measured);
        let ctx = PlanContext {
            state: predict_end_of_step(&m, cfg),
            stance: m.stance.other(),
            goal: scenario.goal,
            obstacles: &visible,
            time: t,
        };
        let fault = faults.cycle(cycle);
        let starved = !fault.skip && fault.starve.is_some_and(|b| planner.starve_next_cycle(b));
        let planned = if fault.skip {
            // No new command. Within the step of the last command the plant keeps it; in a
            // later step the loop sends that plan's step for now (the plan shifted).
            counts.skipped_cycles += 1;
            if let Some((steps, at)) = &last_plan {
                let ahead = trace.footsteps.len() - at;
                if let Some(u) = steps.get(ahead).filter(|_| ahead > 0) {
                    plant.command([u[0], u[1]], u[2]);
                }
            }
            None
        } else {
            counts.starved_cycles += starved as usize;
            let cpu0 = thread_cpu_time();
            let planned = planner.plan(&ctx);
            Some((planned, thread_cpu_time().zip(cpu0).map_or(0.0, |(b, a)| b - a)))
        };
        match planned {
            None => {}
            Some((Ok(cmd), cpu_time)) => {
                plant.command(cmd.landing, cmd.heading_change);
                last_plan = Some((cmd.footsteps.clone(), trace.footsteps.len()));
                let s = &cmd.stats;
                trace.cycles.push(Cycle {
                    t,
                    state: ctx.state,
                    stance: ctx.stance,
                    status: s.status.clone(),
                    feasible: s.feasible,
                    iterations: s.iterations,
                    solve_time_s: s.solve_time_s,
                    cpu_time_s: cpu_time,
                    max_violation: s.max_violation,
                    landing: cmd.landing,
                    heading_change: cmd.heading_change,
                    starved,
                    fallback: s.fallback,
                });
                counts.fallback_cycles += s.fallback as usize;
                if plan_this_step {
                    trace.plans.push(cmd.predicted);
                    plan_this_step = false;
                }
            }
            Some((Err(e), _)) => {
                outcome = Some(Outcome::PlannerError);
                reason = Some(format!("planner error at t = {t:.2} s: {e}"));
                break;
            }
        }
        for j in 0..cfg.substeps {
            // time from the tick count: no drift from summing dt
            let now = (cycle * cfg.substeps + j + 1) as f64 * dt;
            let before = (cycle * cfg.substeps + j) as f64 * dt;
            while let Some(p) = pushes.get(pushed).filter(|p| p.time <= before + 1e-9) {
                if let Err(e) = plant.push(p) {
                    outcome.get_or_insert(Outcome::PlannerError);
                    reason.get_or_insert(format!("push at t = {:.2} s could not be applied: {e}", p.time));
                }
                pushed += 1;
            }
            if outcome.is_some() {
                break;
            }
            counts.pushes = pushed;
            sim_time = now;
            events.clear();
            plant.advance(dt, &mut events);
            let truth = plant.truth();
            let p = [truth.com[0], truth.com[2]];
            judge.see(p);
            for e in &events {
                match e {
                    PlantEvent::Landed { time, foot, position, com, heading, heading_change } => {
                        trace.footsteps.push(Footstep {
                            t: *time,
                            foot: *foot,
                            position: *position,
                            com: *com,
                            heading: *heading,
                            heading_change: *heading_change,
                        });
                        judge.touchdown([com[0], com[2]]);
                        plan_this_step = true;
                    }
                    PlantEvent::Collision { time, obstacle } => {
                        collide = true;
                        outcome.get_or_insert(Outcome::Collision);
                        reason.get_or_insert(format!("collision with obstacle {obstacle} at t = {time:.2} s"));
                    }
                    PlantEvent::Fell { time, reason: why } => {
                        fell = true;
                        outcome.get_or_insert(Outcome::Fell);
                        reason.get_or_insert(format!("fell at t = {time:.2} s: {why}"));
                    }
                }
            }
            if outcome.is_some() {
                break;
            }
            if ((p[0] - scenario.goal[0]).powi(2) + (p[1] - scenario.goal[1]).powi(2)).sqrt() < cfg.goal_tolerance {
                time_to_goal = Some(now);
                outcome = Some(Outcome::Finished);
                break;
            }
        }
        cycle += 1;
    }
    let truth = plant.truth();
    trace.samples.push(Sample { t: plant.time(), com: truth.com, heading: truth.heading });
    let outcome = outcome.unwrap_or(Outcome::Timeout);
    let mut times: Vec<f64> = trace.cycles.iter().map(|c| c.solve_time_s).collect();
    let mut cpu: Vec<f64> = trace.cycles.iter().map(|c| c.cpu_time_s).collect();
    let n = trace.cycles.len();
    let metrics = RunMetrics {
        suite: String::new(),
        scenario: scenario.name.clone(),
        planner: planner.name().to_string(),
        outcome,
        reason,
        finish: outcome == Outcome::Finished,
        violate: trace.cycles.iter().any(|c| !c.feasible),
        enter: judge.enter,
        collide,
        fell,
        enter_at_steps: judge.enter_at_steps,
        path_length: judge.path_length,
        time_to_goal,
        sim_time,
        min_clearance: judge.min_clear.is_finite().then_some(judge.min_clear),
        min_clearance_inflated: judge.min_clear_inflated.is_finite().then_some(judge.min_clear_inflated),
        solve_time_p50: percentile(&mut times, 50.0),
        solve_time_p99: percentile(&mut times, 99.0),
        solve_time_max: percentile(&mut times, 100.0),
        cycle_cpu_p99: percentile(&mut cpu, 99.0),
        cycle_cpu_max: percentile(&mut cpu, 100.0),
        iterations_mean: if n > 0 { trace.cycles.iter().map(|c| c.iterations as f64).sum::<f64>() / n as f64 } else { 0.0 },
        iterations_max: trace.cycles.iter().map(|c| c.iterations).max().unwrap_or(0),
        cycles: n,
        violating_cycles: trace.cycles.iter().filter(|c| !c.feasible).count(),
        steps: trace.footsteps.len() - 1,
        faults: FaultCounts { appeared_obstacles: appeared, ..counts },
    };
    RunResult { metrics, scenario: scenario.clone(), trace }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nav::planner::{PlanError, SolveStats, StepCommand};
    use crate::scenario::Start;
    use crate::sim::lip::{Disturbances, LipPlant, LipPlantConfig};

    /// Steps in place (landing under the predicted CoM) and fails from `fail_at` seconds on.
    struct InPlace {
        fail_at: f64,
    }

    impl NavPlanner for InPlace {
        fn name(&self) -> &str {
            "in-place"
        }
        fn plan(&mut self, ctx: &PlanContext) -> Result<StepCommand, PlanError> {
            if ctx.time >= self.fail_at {
                return Err(PlanError("gave up".into()));
            }
            Ok(StepCommand {
                landing: [ctx.state[0], ctx.state[2]],
                heading_change: 0.0,
                stats: SolveStats { status: "optimal".into(), feasible: true, iterations: 1, solve_time_s: 0.0, max_violation: 0.0, fallback: false },
                predicted: vec![],
                footsteps: vec![],
            })
        }
    }

    fn setup() -> (NavScenario, LipPlant, LoopConfig) {
        let s = NavScenario {
            name: "t".into(),
            start: Start { position: [0.0, 0.0], heading: 0.0 },
            goal: [5.0, 0.0],
            obstacles: vec![Shape::Circle { center: [0.0, 1.0], radius: 0.3 }],
            appear: vec![],
        };
        let pc = LipPlantConfig {
            com_height: 1.0,
            gravity: 9.81,
            step_duration: 0.4,
            fall_distance: 0.6,
            collision_growth: 0.2,
            disturbances: Disturbances::default(),
        };
        let plant = LipPlant::new(&pc, s.start.position, s.start.heading, &s.obstacles);
        (s, plant, LoopConfig { max_time: 2.0, ..LoopConfig::default() })
    }

    #[test]
    fn planner_error_ends_the_run_with_its_reason() {
        let (s, mut plant, cfg) = setup();
        let r = run(&s, &mut InPlace { fail_at: 0.2 }, &mut plant, &cfg);
        assert_eq!(r.metrics.outcome, Outcome::PlannerError);
        assert!(r.metrics.reason.as_deref().unwrap().contains("gave up"));
        assert_eq!(r.metrics.cycles, 4);
        assert!(!r.metrics.finish);
    }

    #[test]
    fn standing_still_times_out_with_distances_and_steps() {
        let (s, mut plant, cfg) = setup();
        let r = run(&s, &mut InPlace { fail_at: f64::INFINITY }, &mut plant, &cfg);
        let m = &r.metrics;
        assert_eq!(m.outcome, Outcome::Timeout);
        assert_eq!(m.cycles, 40, "20 Hz for 2 s");
        assert_eq!(m.steps, 5, "a step every 0.4 s");
        assert_eq!(m.path_length, 0.0);
        // CoM at the origin: 0.7 m from the circle, 0.3 m from its inflated region
        assert!((m.min_clearance.unwrap() - 0.7).abs() < 1e-12);
        assert!((m.min_clearance_inflated.unwrap() - 0.3).abs() < 1e-12);
        assert!(!m.enter && !m.collide && !m.violate);
        let feet: Vec<Foot> = r.trace.footsteps.iter().map(|f| f.foot).collect();
        assert_eq!(feet, [Foot::Right, Foot::Left, Foot::Right, Foot::Left, Foot::Right, Foot::Left]);
    }

    #[test]
    fn prediction_is_the_true_end_of_step_state_in_the_exact_world() {
        let (_, mut plant, cfg) = setup();
        plant.command([-0.1, 0.05], 0.1);
        let mut ev = Vec::new();
        for _ in 0..40 {
            plant.advance(0.01, &mut ev);
        }
        // mid-step on the new foot, with some velocity
        for _ in 0..13 {
            plant.advance(0.01, &mut ev);
        }
        let m = plant.measure();
        let x0 = predict_end_of_step(&m, &cfg);
        for _ in 0..27 {
            plant.advance(0.01, &mut ev);
        }
        let Some(PlantEvent::Landed { com, heading, .. }) = ev.last() else { panic!("{ev:?}") };
        for (a, b) in [x0[0], x0[1], x0[2], x0[3], x0[4]].iter().zip([com[0], com[1], com[2], com[3], *heading]) {
            assert!((a - b).abs() < 1e-9, "{x0:?} vs {com:?}");
        }
    }
}
