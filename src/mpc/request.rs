//! The problem file of spec §3 and the per-cycle request of the planner.

use crate::input::{self, Field, FieldError, UnknownField};
use crate::lip::{Stance, NX};
use crate::obstacle::Obstacle;
use crate::params::{MpcParams, RobotParams};
use serde_json::Value;

/// What changes every planning cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanRequest {
    /// `x_0 = [px, vx, py, vy, theta]`, the predicted state at the start of the planned step.
    pub state: [f64; NX],
    /// Foot of `u_0` (the foot that lands next).
    pub stance: Stance,
    /// Goal position `[gx, gy]` (m).
    pub goal: [f64; 2],
    /// Obstacles at their true sizes (the planner inflates them by the safety margin).
    pub obstacles: Vec<Obstacle>,
}

impl PlanRequest {
    /// Refuses non-finite numbers, magnitudes no walking robot has (positions beyond
    /// [`MAX_COORDINATE`], speeds beyond [`MAX_SPEED`], headings beyond [`MAX_COORDINATE`] rad),
    /// and invalid obstacles.
    pub fn validate(&self) -> Result<(), FieldError> {
        let limits = [MAX_COORDINATE, MAX_SPEED, MAX_COORDINATE, MAX_SPEED, MAX_COORDINATE];
        for (i, (x, lim)) in self.state.iter().zip(limits).enumerate() {
            if !x.is_finite() {
                return Err(FieldError::new(format!("state[{i}]"), "must be finite"));
            }
            if x.abs() > lim {
                return Err(FieldError::new(format!("state[{i}]"), format!("|{x:e}| exceeds {lim}")));
            }
        }
        for (i, x) in self.goal.iter().enumerate() {
            if !x.is_finite() {
                return Err(FieldError::new(format!("goal[{i}]"), "must be finite"));
            }
            if x.abs() > MAX_COORDINATE {
                return Err(FieldError::new(format!("goal[{i}]"), format!("|{x:e}| exceeds {MAX_COORDINATE}")));
            }
        }
        // the path is formatted only on refusal: a cycle validates without allocating
        for (i, o) in self.obstacles.iter().enumerate() {
            let path = || format!("obstacles[{i}]");
            if o.validate("").is_err() {
                o.validate(&path())?;
            }
            let c = o.center();
            if c[0].abs().max(c[1].abs()) > MAX_COORDINATE {
                return Err(FieldError::new(path(), format!("centre beyond {MAX_COORDINATE} m")));
            }
        }
        Ok(())
    }
}

/// Largest accepted coordinate (m) or heading (rad) magnitude: beyond it squares lose all
/// precision and no map of a walking robot reaches.
pub const MAX_COORDINATE: f64 = 1e6;
/// Largest accepted CoM speed component (m/s).
pub const MAX_SPEED: f64 = 100.0;

/// A whole problem file: parameters plus one request.
#[derive(Clone, Debug, PartialEq)]
pub struct ProblemFile {
    /// Robot parameters (`robot`; missing fields take the defaults).
    pub robot: RobotParams,
    /// MPC parameters (`mpc`; missing fields take the defaults).
    pub mpc: MpcParams,
    /// The cycle data: `state`, `stance`, `goal` and `obstacles`.
    pub request: PlanRequest,
    /// Fields of the file outside spec §3, which were not read (a misspelt optional field
    /// takes its default: warn about these).
    pub unknown: Vec<UnknownField>,
}

impl ProblemFile {
    /// The fields of spec §3.
    pub const FIELDS: &'static [Field] = &[
        Field { key: "robot", inner: RobotParams::FIELDS },
        Field { key: "mpc", inner: MpcParams::FIELDS },
        Field::leaf("state"),
        Field::leaf("stance"),
        Field::leaf("goal"),
        Field { key: "obstacles", inner: &Obstacle::KINDS },
    ];

    /// Reads spec §3's object; `robot` and `mpc` may be partial or absent, `obstacles` absent
    /// means none; unknown fields are not read and are listed in `unknown`.
    pub fn from_json(v: &Value) -> Result<ProblemFile, FieldError> {
        let obj = input::object(v, "")?;
        let robot = match obj.get("robot") {
            Some(r) => RobotParams::from_json(r, "robot")?,
            None => RobotParams::default(),
        };
        let mpc = match obj.get("mpc") {
            Some(m) => MpcParams::from_json(m, "mpc")?,
            None => MpcParams::default(),
        };
        let s = input::numbers(input::required(obj, "", "state")?, "state", NX)?;
        let state = [s[0], s[1], s[2], s[3], s[4]];
        let st = input::string(input::required(obj, "", "stance")?, "stance")?;
        let stance = Stance::parse(st)
            .ok_or_else(|| FieldError::new("stance", format!("expected \"left\" or \"right\", found \"{st}\"")))?;
        let goal = input::vec2(input::required(obj, "", "goal")?, "goal")?;
        let obstacles = match obj.get("obstacles") {
            Some(o) => Obstacle::list_from_json(o, "obstacles")?,
            None => Vec::new(),
        };
        let unknown = input::unknown_fields(v, ProblemFile::FIELDS);
        Ok(ProblemFile { robot, mpc, request: PlanRequest { state, stance, goal, obstacles }, unknown })
    }

    /// Parses problem text.
    pub fn parse(text: &str) -> Result<ProblemFile, FieldError> {
        ProblemFile::from_json(&input::parse_text(text)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC_EXAMPLE: &str = r#"{
      "robot": {"com_height": 1.0, "step_duration": 0.4, "gravity": 9.81},
      "mpc": {"horizon": 3, "q": 1.0, "r": 50.0,
              "vx": [0.4, 0.8], "vy": [0.15, 0.35], "leg_reach": 0.3,
              "turn_rate_max": 0.19634954084936207, "alpha": 3.6, "gamma": 0.3,
              "safety_margin": 0.4, "heading_cost": true, "maneuverability": true},
      "state": [0.0, 0.45, 0.0, 0.2, 0.7853981633974483],
      "stance": "right",
      "goal": [10.0, 10.0],
      "obstacles": [
        {"circle":  {"center": [3.0, 2.5], "radius": 0.5}},
        {"ellipse": {"center": [6.0, 6.5], "semi_axes": [0.9, 0.4], "angle": 0.6}}
      ]
    }"#;

    #[test]
    fn spec_example_parses_to_defaults() {
        let p = ProblemFile::parse(SPEC_EXAMPLE).unwrap();
        assert_eq!(p.robot, RobotParams::default());
        assert_eq!(p.mpc, MpcParams::default());
        assert_eq!(p.request.stance, Stance::Right);
        assert_eq!(p.request.obstacles.len(), 2);
        let minimal = ProblemFile::parse(r#"{"state": [0,0,0,0,0], "stance": "left", "goal": [1, 2]}"#).unwrap();
        assert_eq!(minimal.mpc, MpcParams::default());
        assert!(minimal.request.obstacles.is_empty());
        assert!(p.unknown.is_empty() && minimal.unknown.is_empty());
    }

    #[test]
    fn misspelt_fields_are_listed_with_the_intended_one() {
        let p = ProblemFile::parse(
            r#"{"state": [0,0,0,0,0], "stance": "left", "goal": [1, 2], "name": "x",
                "obstacle": [{"circle": {"center": [1, 1], "radius": 0.2}}],
                "mpc": {"horizn": 5}, "robot": {"gravity": 9.8, "com_heigth": 0.9},
                "obstacles": [{"circle": {"center": [1, 1], "radius": 0.2, "color": "red"}}]}"#,
        )
        .unwrap();
        let got: Vec<(&str, Option<&str>)> = p.unknown.iter().map(|u| (u.path.as_str(), u.suggestion)).collect();
        assert_eq!(
            got,
            [
                ("mpc.horizn", Some("horizon")),
                ("name", None),
                ("obstacle", Some("obstacles")),
                ("obstacles[0].circle.color", None),
                ("robot.com_heigth", Some("com_height")),
            ]
        );
        // and nothing else changed: the misspelt fields took their defaults
        assert_eq!(p.mpc, MpcParams::default());
        assert_eq!(p.request.obstacles.len(), 1);
    }

    /// Every listed field is really read: a wrong type in it is refused under its name.
    #[test]
    fn every_listed_field_is_read() {
        let base = r#""state": [0,0,0,0,0], "stance": "left", "goal": [1, 2]"#;
        for (section, fields) in [("robot", RobotParams::FIELDS), ("mpc", MpcParams::FIELDS)] {
            for f in fields {
                let text = format!(r#"{{{base}, "{section}": {{"{}": "?"}}}}"#, f.key);
                assert_eq!(ProblemFile::parse(&text).unwrap_err().field, format!("{section}.{}", f.key));
            }
        }
        for f in ProblemFile::FIELDS.iter().filter(|f| !matches!(f.key, "robot" | "mpc")) {
            let mut v: Value = serde_json::from_str(&format!("{{{base}}}")).unwrap();
            v[f.key] = serde_json::json!(true);
            assert!(ProblemFile::from_json(&v).unwrap_err().field.starts_with(f.key), "{}", f.key);
        }
    }

    #[test]
    fn refusals_name_the_field() {
        let field = |t: &str| ProblemFile::parse(t).unwrap_err().field;
        assert_eq!(field(r#"{"state": [0,0,0,0], "stance": "left", "goal": [1, 2]}"#), "state");
        assert_eq!(field(r#"{"state": [0,0,0,0,0], "stance": "middle", "goal": [1, 2]}"#), "stance");
        assert_eq!(field(r#"{"state": [0,0,0,0,0], "goal": [1, 2]}"#), "stance");
        assert_eq!(field(r#"{"state": [0,0,0,0,0], "stance": "left", "goal": [1, 2], "mpc": {"horizon": 0}}"#), "mpc.horizon");
        assert_eq!(field(r#"{"state": [0,0,0,0,1e999], "stance": "left", "goal": [1, 2]}"#), "");
        assert_eq!(field(r#"[1]"#), "");
    }
}
