//! Faults in the closed loop (issue 9): things that go wrong on a real robot, each off by
//! default, each seeded so a run is reproducible. A test or a user turns them on to check that
//! the robot stays safe and that the run's report says what happened ([`FaultCounts`]).
//!
//! - a starved solver: on chosen cycles the planner gets only `budget_iterations` solver
//!   iterations, as if it hit its time limit; the LIP-MPC then executes its last feasible plan
//!   shifted (a *fallback* cycle);
//! - a skipped cycle: the planner is not called and the plant keeps the last command it got;
//! - a delayed estimate: the planner gets the CoM and heading measured one cycle earlier;
//! - pushes: an external force on the robot's pelvis for a short time (the MuJoCo world; a
//!   disturbance a test applies on purpose, never a support);
//! - obstacles that appear mid-run are part of the scenario (`appear`, [`crate::scenario`]).
//!
//! Measurement noise is a disturbance of the LIP world ([`crate::sim::lip::Disturbances`]).

use crate::sim::lip::Rng;
use serde::{Deserialize, Serialize};

/// A push: a horizontal force (world frame, N) on the pelvis from `time` for `duration` s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Push {
    /// Start time (s).
    pub time: f64,
    /// How long the force acts (s).
    pub duration: f64,
    /// Horizontal force `[fx, fy]` in the world frame (N).
    pub force: [f64; 2],
}

impl Push {
    /// The impulse it gives (N s).
    pub fn impulse(&self) -> f64 {
        self.force[0].hypot(self.force[1]) * self.duration
    }

    /// Parses `TIME:FX,FY[:DURATION]` (duration default 0.1 s), as given to `--push`.
    pub fn parse(s: &str) -> Result<Push, String> {
        let err = |why: &str| format!("--push `{s}`: {why} (expected TIME:FX,FY[:DURATION], e.g. 3.0:80,0:0.1)");
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() < 2 || parts.len() > 3 {
            return Err(err("wrong number of `:`-separated parts"));
        }
        let num = |t: &str, what: &str| t.trim().parse::<f64>().map_err(|_| err(&format!("{what} `{t}` is not a number")));
        let time = num(parts[0], "time")?;
        let (fx, fy) = parts[1].split_once(',').ok_or_else(|| err("the force needs two components FX,FY"))?;
        let force = [num(fx, "FX")?, num(fy, "FY")?];
        let duration = if parts.len() == 3 { num(parts[2], "duration")? } else { 0.1 };
        let p = Push { time, duration, force };
        p.validate().map_err(|e| err(&e))?;
        Ok(p)
    }

    /// Refuse a negative or non-finite time, a duration that is not positive and finite, or a
    /// non-finite force.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.time.is_finite() && self.time >= 0.0) {
            return Err(format!("push `time` must be a finite number >= 0, got {}", self.time));
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(format!("push `duration` must be a finite number > 0, got {}", self.duration));
        }
        if !self.force.iter().all(|f| f.is_finite()) {
            return Err(format!("push `force` must be finite, got {:?}", self.force));
        }
        Ok(())
    }
}

/// Which faults a run suffers. All off by default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Faults {
    /// Seed of the fault stream (the random skips and starved cycles); the suite derives each
    /// run's seed from it and the scenario name.
    pub seed: u64,
    /// Probability that a planner cycle is skipped.
    pub skip_probability: f64,
    /// Cycles (0-based, 20 Hz) that are skipped.
    pub skip_cycles: Vec<usize>,
    /// Probability that a cycle's solver is starved (gets only `budget_iterations`).
    pub starve_probability: f64,
    /// Cycles whose solver is starved.
    pub starve_cycles: Vec<usize>,
    /// Solver iterations of a starved cycle. Default 1.
    pub budget_iterations: usize,
    /// The planner gets the CoM and heading measured one cycle earlier (the contact state,
    /// stance foot and step phase, is current: contact sensing does not lag).
    pub delay: bool,
    /// Pushes on the pelvis (worlds that support them: MuJoCo).
    pub pushes: Vec<Push>,
}

impl Default for Faults {
    fn default() -> Self {
        Faults {
            seed: 0,
            skip_probability: 0.0,
            skip_cycles: Vec::new(),
            starve_probability: 0.0,
            starve_cycles: Vec::new(),
            budget_iterations: 1,
            delay: false,
            pushes: Vec::new(),
        }
    }
}

impl Faults {
    /// Whether any fault is on.
    pub fn any(&self) -> bool {
        self.skip_probability > 0.0
            || !self.skip_cycles.is_empty()
            || self.starve_probability > 0.0
            || !self.starve_cycles.is_empty()
            || self.delay
            || !self.pushes.is_empty()
    }

    /// Refuse meaningless values, naming the field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, p) in [("skip_probability", self.skip_probability), ("starve_probability", self.starve_probability)] {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("fault `{name}` must be a probability in [0, 1], got {p}"));
            }
        }
        if self.budget_iterations == 0 {
            return Err("fault `budget_iterations` must be at least 1".into());
        }
        for p in &self.pushes {
            p.validate()?;
        }
        Ok(())
    }

    /// A human summary for reports.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if self.skip_probability > 0.0 || !self.skip_cycles.is_empty() {
            parts.push(format!("skipped cycles (p = {}, list {:?})", self.skip_probability, self.skip_cycles));
        }
        if self.starve_probability > 0.0 || !self.starve_cycles.is_empty() {
            parts.push(format!(
                "starved solver, {} iteration(s) (p = {}, list {:?})",
                self.budget_iterations, self.starve_probability, self.starve_cycles
            ));
        }
        if self.delay {
            parts.push("CoM and heading estimate one cycle late".into());
        }
        for p in &self.pushes {
            parts.push(format!("push {:?} N for {} s at t = {} s", p.force, p.duration, p.time));
        }
        format!("Faults (seed {}): {}.", self.seed, if parts.is_empty() { "none".into() } else { parts.join("; ") })
    }
}

/// The per-cycle draws of one run.
pub struct FaultStream<'a> {
    faults: &'a Faults,
    rng: Rng,
}

/// What happens to one cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CycleFaults {
    /// The planner is not called this cycle.
    pub skip: bool,
    /// Iteration budget the planner's solver gets, when starved.
    pub starve: Option<usize>,
}

impl<'a> FaultStream<'a> {
    /// The draws of a run with `faults`, seeded with `faults.seed`.
    pub fn new(faults: &'a Faults) -> Self {
        FaultStream { faults, rng: Rng::new(faults.seed) }
    }

    /// The faults of cycle `k`. Draws only for the random faults that are on, so a run without
    /// them is the same as before they existed.
    pub fn cycle(&mut self, k: usize) -> CycleFaults {
        let f = self.faults;
        let mut draw = |p: f64| p > 0.0 && self.rng.uniform() < p;
        let skip = f.skip_cycles.contains(&k) | draw(f.skip_probability);
        let starve = f.starve_cycles.contains(&k) | draw(f.starve_probability);
        CycleFaults { skip, starve: starve.then_some(f.budget_iterations) }
    }
}

/// What the faults did in one run (part of the run's metrics).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FaultCounts {
    /// Cycles whose plan was the last feasible plan, shifted (the solve stopped early).
    pub fallback_cycles: usize,
    /// Cycles whose solver was starved on purpose.
    pub starved_cycles: usize,
    /// Cycles not planned at all.
    pub skipped_cycles: usize,
    /// Cycles planned from a one-cycle-old estimate.
    pub delayed_cycles: usize,
    /// Pushes applied.
    pub pushes: usize,
    /// Obstacles that appeared during the run.
    pub appeared_obstacles: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn listed_cycles_always_random_ones_by_seed() {
        let f = Faults { skip_cycles: vec![3], starve_cycles: vec![4], budget_iterations: 2, ..Faults::default() };
        let mut s = FaultStream::new(&f);
        let got: Vec<CycleFaults> = (0..6).map(|k| s.cycle(k)).collect();
        assert!(got[3].skip && got[3].starve.is_none());
        assert_eq!(got[4].starve, Some(2));
        assert_eq!(got.iter().filter(|c| c.skip || c.starve.is_some()).count(), 2);

        let r = Faults { seed: 5, skip_probability: 0.3, ..Faults::default() };
        let draws = |r: &Faults| {
            let mut s = FaultStream::new(r);
            (0..1000).map(|k| s.cycle(k).skip).collect::<Vec<_>>()
        };
        let a = draws(&r);
        assert_eq!(a, draws(&r));
        let n = a.iter().filter(|&&b| b).count();
        assert!((230..370).contains(&n), "{n} of 1000 at p = 0.3");
        assert_ne!(a, draws(&Faults { seed: 6, ..r.clone() }));
    }

    #[test]
    fn bad_values_are_refused_by_name() {
        let e = Faults { skip_probability: 1.5, ..Faults::default() }.validate().unwrap_err();
        assert!(e.contains("skip_probability"), "{e}");
        let e = Faults { budget_iterations: 0, ..Faults::default() }.validate().unwrap_err();
        assert!(e.contains("budget_iterations"), "{e}");
        assert_eq!(Push::parse("2:50,-10").unwrap(), Push { time: 2.0, duration: 0.1, force: [50.0, -10.0] });
        assert_eq!(Push::parse("2:50,0:0.2").unwrap().duration, 0.2);
        assert!(Push::parse("2:50").unwrap_err().contains("two components"));
        assert!(Push::parse("x:1,1").unwrap_err().contains("time `x`"));
        assert!(Push::parse("1:1,1:0").unwrap_err().contains("duration"));
    }
}
