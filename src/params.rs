//! Robot and MPC parameters (spec sections 1–3), with the paper's Table II defaults.
//!
//! Both structs derive serde with per-field defaults for embedding; the command line reads them
//! with [`RobotParams::from_json`] / [`MpcParams::from_json`], which name the offending field.
//! Unknown fields are not read (the spec allows extra optional fields); `FIELDS` lists the known
//! ones, so [`crate::input::unknown_fields`] can name the others for a warning.

use crate::input::{self, Field, FieldError};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::f64::consts::PI;

/// Largest accepted horizon: beyond this a 20 Hz planner is meaningless and memory grows.
pub const MAX_HORIZON: usize = 1000;
/// Largest accepted `in_step_samples`: the CoM path is smooth, a few instants cover it.
pub const MAX_IN_STEP_SAMPLES: usize = 50;

/// The pendulum: CoM height `H`, step duration `T`, gravity `g`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RobotParams {
    /// `H`, metres (default 1.0).
    pub com_height: f64,
    /// `T`, seconds (default 0.4).
    pub step_duration: f64,
    /// `g`, m/s^2 (default 9.81).
    pub gravity: f64,
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams { com_height: 1.0, step_duration: 0.4, gravity: 9.81 }
    }
}

/// The optimal-control problem's weights and limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MpcParams {
    /// `N`, steps in the horizon (default 3).
    pub horizon: usize,
    /// Goal-distance weight (default 1).
    pub q: f64,
    /// Heading-error weight (default 50; unused when `heading_cost` is false).
    pub r: f64,
    /// Longitudinal velocity bounds `[vx_min, vx_max]` in the local frame (default [0.4, 0.8]).
    pub vx: [f64; 2],
    /// Lateral velocity magnitude bounds `[vy_min, vy_max]` (default [0.15, 0.35]).
    pub vy: [f64; 2],
    /// `L_max`, largest CoM-to-foot distance (default 0.3 m).
    pub leg_reach: f64,
    /// `Omega_max`, largest heading change per step (default pi/16).
    pub turn_rate_max: f64,
    /// Maneuverability coefficient `alpha` (default 3.6).
    pub alpha: f64,
    /// DCBF decay rate `gamma` in (0, 1] (default 0.3).
    pub gamma: f64,
    /// Obstacle inflation `d` (default 0.4 m).
    pub safety_margin: f64,
    /// Beyond the spec: the planned states' forward-speed limit is `vx_max - speed_margin`
    /// (the velocity rows on `x_1..x_N` and the maneuverability rows on `x_1..x_{N-1}`); the
    /// stage-0 maneuverability row, on the given `x_0`, keeps `vx_max`. A walking robot
    /// overshoots the LIP's speed, and a measured `x_0` beyond `vx_max` breaks that row whatever
    /// the controls; planning below the limit keeps the robot under it. Default 0, as the spec.
    pub speed_margin: f64,
    /// Include the heading term `r * e_k^2` (modified LIP-MPC, default true).
    pub heading_cost: bool,
    /// Include the two maneuverability rows per stage (modified LIP-MPC, default true).
    pub maneuverability: bool,
    /// Beyond the spec: exact L1 penalty weight of elastic DCBF rows (`h` rows may then be
    /// violated at a cost of this much per unit of violation). Default 0: hard rows, as the spec.
    /// Large enough (above the rows' multipliers) it changes nothing on a feasible problem, and
    /// an infeasible one still gets the least-violating (safest) plan instead of a diverged one.
    pub soft_dcbf: f64,
    /// Beyond the spec: in-step CoM rows `h_j(p(t_i)) >= 0` at this many equally spaced instants
    /// inside each step (the DCBF constrains the step ends only, and the CoM swings between
    /// them). Default 0: off, as the spec.
    pub in_step_samples: usize,
    /// Beyond the spec: leave an obstacle's rows out of the stages where the speed and reach
    /// limits prove them inactive at every feasible plan (see [`crate::mpc::problem`]): the
    /// same optimum from fewer rows. Default true; false keeps every row of the spec.
    pub prune_far_obstacles: bool,
    /// Beyond the spec: the heading term's bearing is followed continuously from `x_0`'s
    /// (each stage's `atan2` moved by `2 pi` to within `pi` of it). Spec §2's `atan2` jumps by
    /// `2 pi` on the half-line from the goal along `+x`, so a plan whose CoM crosses that line
    /// (a robot walking towards `-x`, swaying across the goal's `py`) sees its heading term
    /// jump by up to `r (2 pi)^2`, and the optimum sits on the line, where no Newton step
    /// converges. The two agree wherever a plan's bearings stay within `pi` of `x_0`'s. Default
    /// false: spec §2 exactly, as `solve` must be.
    pub continuous_bearing: bool,
}

impl Default for MpcParams {
    fn default() -> Self {
        MpcParams {
            horizon: 3,
            q: 1.0,
            r: 50.0,
            vx: [0.4, 0.8],
            vy: [0.15, 0.35],
            leg_reach: 0.3,
            turn_rate_max: PI / 16.0,
            alpha: 3.6,
            gamma: 0.3,
            safety_margin: 0.4,
            speed_margin: 0.0,
            heading_cost: true,
            maneuverability: true,
            soft_dcbf: 0.0,
            in_step_samples: 0,
            prune_far_obstacles: true,
            continuous_bearing: false,
        }
    }
}

impl MpcParams {
    /// The paper's "original LIP-MPC": no heading term, no maneuverability rows.
    pub fn original() -> Self {
        MpcParams { heading_cost: false, maneuverability: false, ..MpcParams::default() }
    }

    /// The forward-speed limit of the planned states `x_1..x_N`: `vx_max - speed_margin`.
    pub fn vx_max_planned(&self) -> f64 {
        self.vx[1] - self.speed_margin
    }

    /// Heading weight actually used (`0` when the heading term is off).
    pub fn heading_weight(&self) -> f64 {
        if self.heading_cost {
            self.r
        } else {
            0.0
        }
    }
}

fn finite(field: &str, x: f64) -> Result<(), FieldError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(FieldError::new(field, "must be finite"))
    }
}

fn positive(field: &str, x: f64) -> Result<(), FieldError> {
    finite(field, x)?;
    if x > 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(field, format!("must be positive, got {x}")))
    }
}

fn non_negative(field: &str, x: f64) -> Result<(), FieldError> {
    finite(field, x)?;
    if x >= 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(field, format!("must be non-negative, got {x}")))
    }
}

fn interval(field: &str, b: [f64; 2], what: &str) -> Result<(), FieldError> {
    finite(&format!("{field}[0]"), b[0])?;
    finite(&format!("{field}[1]"), b[1])?;
    if b[0] > b[1] {
        return Err(FieldError::new(field, format!("{what} bound {} exceeds upper bound {}", b[0], b[1])));
    }
    Ok(())
}

impl RobotParams {
    /// Refuses non-finite or non-positive `H`, `T`, `g`, and pendulums whose `cosh(beta T)`
    /// would overflow.
    pub fn validate(&self) -> Result<(), FieldError> {
        positive("robot.com_height", self.com_height)?;
        positive("robot.step_duration", self.step_duration)?;
        positive("robot.gravity", self.gravity)?;
        let bt = (self.gravity / self.com_height).sqrt() * self.step_duration;
        // cosh(50) ~ 2.6e21: far beyond any walking robot, and still well-conditioned floats.
        if !(bt <= 50.0) {
            return Err(FieldError::new(
                "robot.step_duration",
                format!("step_duration * sqrt(gravity / com_height) = {bt} is not a walking pendulum (must be <= 50)"),
            ));
        }
        Ok(())
    }

    /// The fields [`RobotParams::from_json`] reads.
    pub const FIELDS: &'static [Field] = &[Field::leaf("com_height"), Field::leaf("step_duration"), Field::leaf("gravity")];

    /// Reads `robot` from JSON; missing fields take their defaults.
    pub fn from_json(v: &Value, path: &str) -> Result<Self, FieldError> {
        let obj = input::object(v, path)?;
        let mut p = RobotParams::default();
        for (key, slot) in [
            ("com_height", &mut p.com_height),
            ("step_duration", &mut p.step_duration),
            ("gravity", &mut p.gravity),
        ] {
            if let Some(x) = obj.get(key) {
                *slot = input::number(x, &input::join(path, key))?;
            }
        }
        p.validate()?;
        Ok(p)
    }
}

impl MpcParams {
    /// Refuses what makes the problem meaningless: non-finite numbers, `horizon` 0 or above
    /// [`MAX_HORIZON`], reversed bounds, negative weights, margins, reach or turn rate,
    /// `gamma` outside (0, 1] (outside it the DCBF no longer keeps `h >= 0`).
    pub fn validate(&self) -> Result<(), FieldError> {
        if self.horizon == 0 {
            return Err(FieldError::new("mpc.horizon", "must be at least 1"));
        }
        if self.horizon > MAX_HORIZON {
            return Err(FieldError::new("mpc.horizon", format!("{} exceeds the limit {MAX_HORIZON}", self.horizon)));
        }
        non_negative("mpc.q", self.q)?;
        non_negative("mpc.r", self.r)?;
        interval("mpc.vx", self.vx, "lower")?;
        interval("mpc.vy", self.vy, "lower")?;
        positive("mpc.leg_reach", self.leg_reach)?;
        non_negative("mpc.turn_rate_max", self.turn_rate_max)?;
        non_negative("mpc.alpha", self.alpha)?;
        finite("mpc.gamma", self.gamma)?;
        if !(self.gamma > 0.0 && self.gamma <= 1.0) {
            return Err(FieldError::new("mpc.gamma", format!("must lie in (0, 1], got {}", self.gamma)));
        }
        non_negative("mpc.safety_margin", self.safety_margin)?;
        non_negative("mpc.speed_margin", self.speed_margin)?;
        if self.vx_max_planned() < self.vx[0] {
            return Err(FieldError::new(
                "mpc.speed_margin",
                format!(
                    "{} leaves no forward speed within vx = [{}, {}] (the planned states' limit vx_max - speed_margin falls below vx_min)",
                    self.speed_margin, self.vx[0], self.vx[1]
                ),
            ));
        }
        non_negative("mpc.soft_dcbf", self.soft_dcbf)?;
        if self.in_step_samples > MAX_IN_STEP_SAMPLES {
            return Err(FieldError::new(
                "mpc.in_step_samples",
                format!("{} exceeds the limit {MAX_IN_STEP_SAMPLES}", self.in_step_samples),
            ));
        }
        Ok(())
    }

    /// The fields [`MpcParams::from_json`] reads.
    pub const FIELDS: &'static [Field] = &[
        Field::leaf("horizon"),
        Field::leaf("q"),
        Field::leaf("r"),
        Field::leaf("vx"),
        Field::leaf("vy"),
        Field::leaf("leg_reach"),
        Field::leaf("turn_rate_max"),
        Field::leaf("alpha"),
        Field::leaf("gamma"),
        Field::leaf("safety_margin"),
        Field::leaf("speed_margin"),
        Field::leaf("heading_cost"),
        Field::leaf("maneuverability"),
        Field::leaf("soft_dcbf"),
        Field::leaf("in_step_samples"),
        Field::leaf("prune_far_obstacles"),
        Field::leaf("continuous_bearing"),
    ];

    /// Reads `mpc` from JSON; missing fields take their defaults.
    pub fn from_json(v: &Value, path: &str) -> Result<Self, FieldError> {
        let obj = input::object(v, path)?;
        let mut p = MpcParams::default();
        let f = |k: &str| input::join(path, k);
        if let Some(x) = obj.get("horizon") {
            p.horizon = input::count(x, &f("horizon"))?;
        }
        for (key, slot) in [
            ("q", &mut p.q),
            ("r", &mut p.r),
            ("leg_reach", &mut p.leg_reach),
            ("turn_rate_max", &mut p.turn_rate_max),
            ("alpha", &mut p.alpha),
            ("gamma", &mut p.gamma),
            ("safety_margin", &mut p.safety_margin),
            ("speed_margin", &mut p.speed_margin),
            ("soft_dcbf", &mut p.soft_dcbf),
        ] {
            if let Some(x) = obj.get(key) {
                *slot = input::number(x, &f(key))?;
            }
        }
        if let Some(x) = obj.get("vx") {
            p.vx = input::vec2(x, &f("vx"))?;
        }
        if let Some(x) = obj.get("vy") {
            p.vy = input::vec2(x, &f("vy"))?;
        }
        if let Some(x) = obj.get("in_step_samples") {
            p.in_step_samples = input::count(x, &f("in_step_samples"))?;
        }
        if let Some(x) = obj.get("heading_cost") {
            p.heading_cost = input::boolean(x, &f("heading_cost"))?;
        }
        if let Some(x) = obj.get("maneuverability") {
            p.maneuverability = input::boolean(x, &f("maneuverability"))?;
        }
        if let Some(x) = obj.get("prune_far_obstacles") {
            p.prune_far_obstacles = input::boolean(x, &f("prune_far_obstacles"))?;
        }
        if let Some(x) = obj.get("continuous_bearing") {
            p.continuous_bearing = input::boolean(x, &f("continuous_bearing"))?;
        }
        p.validate()?;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn defaults_are_table_ii() {
        let m = MpcParams::default();
        assert_eq!(m.horizon, 3);
        assert_eq!((m.q, m.r), (1.0, 50.0));
        assert_eq!(m.vx, [0.4, 0.8]);
        assert_eq!(m.vy, [0.15, 0.35]);
        assert_eq!(m.turn_rate_max, PI / 16.0);
        assert_eq!((m.alpha, m.gamma, m.safety_margin, m.leg_reach), (3.6, 0.3, 0.4, 0.3));
        // the options beyond the spec are off by default
        assert_eq!((m.soft_dcbf, m.in_step_samples, m.speed_margin), (0.0, 0, 0.0));
        assert_eq!(m.vx_max_planned(), m.vx[1]);
        let r = RobotParams::default();
        assert_eq!((r.com_height, r.step_duration, r.gravity), (1.0, 0.4, 9.81));
        assert!(m.validate().is_ok() && r.validate().is_ok());
    }

    #[test]
    fn partial_json_keeps_defaults() {
        let m = MpcParams::from_json(&json!({"horizon": 5, "heading_cost": false}), "mpc").unwrap();
        assert_eq!(m.horizon, 5);
        let o = MpcParams::from_json(&json!({"soft_dcbf": 1e4, "in_step_samples": 3}), "mpc").unwrap();
        assert_eq!((o.soft_dcbf, o.in_step_samples, o.horizon), (1e4, 3, 3));
        assert!(!m.heading_cost);
        assert_eq!(m.heading_weight(), 0.0);
        assert_eq!(m.vx, [0.4, 0.8]);
        let serde: MpcParams = serde_json::from_value(json!({"horizon": 5, "heading_cost": false})).unwrap();
        assert_eq!(serde, m);
    }

    #[test]
    fn refusals_name_the_field() {
        let e = MpcParams::from_json(&json!({"vx": [0.9, 0.8]}), "mpc").unwrap_err();
        assert_eq!(e.to_string(), "mpc.vx: lower bound 0.9 exceeds upper bound 0.8");
        let e = MpcParams::from_json(&json!({"horizon": 0}), "mpc").unwrap_err();
        assert_eq!(e.field, "mpc.horizon");
        let e = MpcParams::from_json(&json!({"horizon": 1001}), "mpc").unwrap_err();
        assert_eq!(e.field, "mpc.horizon");
        let e = MpcParams::from_json(&json!({"horizon": -2}), "mpc").unwrap_err();
        assert_eq!(e.field, "mpc.horizon");
        let e = MpcParams::from_json(&json!({"gamma": 1.5}), "mpc").unwrap_err();
        assert_eq!(e.field, "mpc.gamma");
        let e = MpcParams::from_json(&json!({"safety_margin": -0.1}), "mpc").unwrap_err();
        assert_eq!(e.field, "mpc.safety_margin");
        let e = MpcParams::from_json(&json!({"vy": [0.1, "a"]}), "mpc").unwrap_err();
        assert_eq!(e.field, "mpc.vy[1]");
        let e = MpcParams::from_json(&json!({"speed_margin": -0.01}), "mpc").unwrap_err();
        assert_eq!(e.field, "mpc.speed_margin");
        // a margin that empties the forward-speed band [vx_min, vx_max - margin]
        let e = MpcParams::from_json(&json!({"speed_margin": 0.5}), "mpc").unwrap_err();
        assert_eq!(
            e.to_string(),
            "mpc.speed_margin: 0.5 leaves no forward speed within vx = [0.4, 0.8] (the planned states' limit vx_max - speed_margin falls below vx_min)"
        );
        let m = MpcParams::from_json(&json!({"speed_margin": 0.05}), "mpc").unwrap();
        assert_eq!((m.speed_margin, m.vx_max_planned()), (0.05, 0.8 - 0.05));
        let e = MpcParams::from_json(&json!({"soft_dcbf": -1.0}), "mpc").unwrap_err();
        assert_eq!(e.field, "mpc.soft_dcbf");
        let e = MpcParams::from_json(&json!({"in_step_samples": 51}), "mpc").unwrap_err();
        assert_eq!(e.field, "mpc.in_step_samples");
        let e = MpcParams::from_json(&json!({"in_step_samples": 1.5}), "mpc").unwrap_err();
        assert_eq!(e.field, "mpc.in_step_samples");
        let e = MpcParams::from_json(&json!({"maneuverability": 1}), "mpc").unwrap_err();
        assert_eq!(e.field, "mpc.maneuverability");
        let e = RobotParams::from_json(&json!({"com_height": -1.0}), "robot").unwrap_err();
        assert_eq!(e.field, "robot.com_height");
        let e = RobotParams::from_json(&json!({"step_duration": 100.0}), "robot").unwrap_err();
        assert_eq!(e.field, "robot.step_duration");
        let e = RobotParams::from_json(&json!([1, 2]), "robot").unwrap_err();
        assert_eq!(e.field, "robot");
        let nan = MpcParams { q: f64::NAN, ..MpcParams::default() };
        assert_eq!(nan.validate().unwrap_err().field, "mpc.q");
    }
}
