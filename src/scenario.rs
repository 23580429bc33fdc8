//! Navigation scenarios (spec §5): start pose, goal and obstacles at their true sizes.

use crate::input::{self, Field, FieldError, UnknownField};
use crate::mpc::request::MAX_COORDINATE;
use crate::obstacle::Obstacle;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// Where a run starts: CoM position and heading, at rest.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Start {
    /// CoM start position `[x, y]` (m).
    pub position: [f64; 2],
    /// Start heading `theta` (rad, from the global x axis).
    pub heading: f64,
}

/// One map: `{"name", "start": {"position", "heading"}, "goal", "obstacles"}`, and optionally
/// `"appear"`: obstacles that appear during the run (a fault of issue 9, not in the spec's
/// format, which files without it keep).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Name of the map (e.g. `env-01`), carried into run results and reports.
    pub name: String,
    /// Start pose of a run.
    pub start: Start,
    /// Goal position `[gx, gy]` (m).
    pub goal: [f64; 2],
    /// Obstacles present from the start, at their true sizes (without the safety margin).
    pub obstacles: Vec<Obstacle>,
    /// In time order. The world and the planner have each from its time on; in collision
    /// reports they are numbered after `obstacles`, in this order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub appear: Vec<Appearing>,
}

/// An obstacle that appears at `time` (s). JSON: `{"time": 5.0, "circle": {...}}` (or
/// `"ellipse"`), the obstacle object of `obstacles` with a time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Appearing {
    /// Simulated time (s, `>= 0`) from which the obstacle is present.
    pub time: f64,
    #[serde(flatten)]
    /// The obstacle, at its true size.
    pub obstacle: Obstacle,
}

impl Appearing {
    fn list_from_json(v: &Value, path: &str) -> Result<Vec<Appearing>, FieldError> {
        let arr = v.as_array().ok_or_else(|| FieldError::new(path, format!("expected an array, found {}", input::kind(v))))?;
        let mut out: Vec<Appearing> = Vec::with_capacity(arr.len());
        for (i, a) in arr.iter().enumerate() {
            let here = format!("{path}[{i}]");
            let mut obj = input::object(a, &here)?.clone();
            let t = obj.remove("time").ok_or_else(|| FieldError::new(input::join(&here, "time"), "missing"))?;
            let time = input::number(&t, &input::join(&here, "time"))?;
            if time < 0.0 {
                return Err(FieldError::new(input::join(&here, "time"), format!("must be >= 0, got {time}")));
            }
            if out.last().is_some_and(|p| p.time > time) {
                return Err(FieldError::new(input::join(&here, "time"), "times must not decrease along the list"));
            }
            let obstacle = Obstacle::from_json(&Value::Object(obj), &here)?;
            out.push(Appearing { time, obstacle });
        }
        Ok(out)
    }
}

impl Scenario {
    /// The fields [`Scenario::from_json`] reads.
    pub const FIELDS: &'static [Field] = &[
        Field::leaf("name"),
        Field { key: "start", inner: &[Field::leaf("position"), Field::leaf("heading")] },
        Field::leaf("goal"),
        Field { key: "obstacles", inner: &Obstacle::KINDS },
        Field { key: "appear", inner: &[Field::leaf("time"), Obstacle::KINDS[0], Obstacle::KINDS[1]] },
    ];

    /// Reads and validates a scenario from JSON; errors name the field.
    pub fn from_json(v: &Value) -> Result<Scenario, FieldError> {
        let obj = input::object(v, "")?;
        let name = input::string(input::required(obj, "", "name")?, "name")?.to_string();
        let start_v = input::required(obj, "", "start")?;
        let start_o = input::object(start_v, "start")?;
        let position = input::vec2(input::required(start_o, "start", "position")?, "start.position")?;
        let heading = input::number(input::required(start_o, "start", "heading")?, "start.heading")?;
        let goal = input::vec2(input::required(obj, "", "goal")?, "goal")?;
        let obstacles = match obj.get("obstacles") {
            Some(o) => Obstacle::list_from_json(o, "obstacles")?,
            None => Vec::new(),
        };
        let appear = match obj.get("appear") {
            Some(a) => Appearing::list_from_json(a, "appear")?,
            None => Vec::new(),
        };
        let scenario = Scenario { name, start: Start { position, heading }, goal, obstacles, appear };
        scenario.check_extent()?;
        Ok(scenario)
    }

    /// Refuses coordinates no map of a walking robot has: beyond the planner's
    /// [`MAX_COORDINATE`] (m or rad) squares lose all precision.
    fn check_extent(&self) -> Result<(), FieldError> {
        let mut numbers = vec![
            ("start.position[0]".to_string(), self.start.position[0]),
            ("start.position[1]".to_string(), self.start.position[1]),
            ("start.heading".to_string(), self.start.heading),
            ("goal[0]".to_string(), self.goal[0]),
            ("goal[1]".to_string(), self.goal[1]),
        ];
        let appearing: Vec<&Obstacle> = self.appear.iter().map(|a| &a.obstacle).collect();
        for (list, shapes) in [("obstacles", self.obstacles.iter().collect()), ("appear", appearing)] {
            for (i, o) in shapes.into_iter().enumerate() {
                let kind = match o {
                    Obstacle::Circle { .. } => "circle",
                    Obstacle::Ellipse { .. } => "ellipse",
                };
                for (j, c) in o.center().into_iter().enumerate() {
                    numbers.push((format!("{list}[{i}].{kind}.center[{j}]"), c));
                }
            }
        }
        match numbers.into_iter().find(|(_, x)| x.abs() > MAX_COORDINATE) {
            Some((field, x)) => Err(FieldError::new(field, format!("|{x:e}| exceeds {MAX_COORDINATE}"))),
            None => Ok(()),
        }
    }

    /// Parses scenario text.
    pub fn parse(text: &str) -> Result<Scenario, FieldError> {
        Scenario::from_json(&input::parse_text(text)?)
    }

    /// Loads a scenario file; the error names the file.
    pub fn load(path: &Path) -> Result<Scenario, String> {
        Scenario::read(path).map(|(s, _)| s)
    }

    /// Loads a scenario file, with the fields it has that were not read (warn about these: a
    /// misspelt `obstacles` is a map without obstacles). Errors name the file.
    pub fn read(path: &Path) -> Result<(Scenario, Vec<UnknownField>), String> {
        let named = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
        let text = std::fs::read_to_string(path).map_err(|e| named(&e))?;
        let v = input::parse_text(&text).map_err(|e| named(&e))?;
        let s = Scenario::from_json(&v).map_err(|e| named(&e))?;
        Ok((s, input::unknown_fields(&v, Scenario::FIELDS)))
    }

    /// The map turned by `angle` (rad, counter-clockwise) about the midpoint of its start and
    /// goal: start, heading, goal and every obstacle (an ellipse's axes too). The LIP-MPC is the
    /// same problem in every direction but for spec §2's `atan2`, whose jump lies on one
    /// half-line (see `MpcParams::continuous_bearing`): this is how to look for it.
    pub fn turned(&self, angle: f64) -> Scenario {
        let about = [0.5 * (self.start.position[0] + self.goal[0]), 0.5 * (self.start.position[1] + self.goal[1])];
        let (sin, cos) = angle.sin_cos();
        let turn = |p: [f64; 2]| {
            let (dx, dy) = (p[0] - about[0], p[1] - about[1]);
            [about[0] + cos * dx - sin * dy, about[1] + sin * dx + cos * dy]
        };
        let obstacle = |o: &Obstacle| match *o {
            Obstacle::Circle { center, radius } => Obstacle::Circle { center: turn(center), radius },
            Obstacle::Ellipse { center, semi_axes, angle: a } => Obstacle::Ellipse { center: turn(center), semi_axes, angle: a + angle },
        };
        Scenario {
            name: self.name.clone(),
            start: Start { position: turn(self.start.position), heading: self.start.heading + angle },
            goal: turn(self.goal),
            obstacles: self.obstacles.iter().map(obstacle).collect(),
            appear: self.appear.iter().map(|a| Appearing { obstacle: obstacle(&a.obstacle), ..*a }).collect(),
        }
    }

    /// A map in any direction, drawn from `seed` (a xorshift of it: the same map for the same
    /// seed), for trying a planner beyond the suites' walk from (0, 0) to (10, 10) (`lipmpc
    /// navigate --random N`). The start is anywhere in `[-8, 8]^2`, the goal 6-14 m away at any
    /// bearing, 0-12 circles and ellipses scattered within 2.5 m of the line between (none
    /// within 0.9 m of the start or the goal, so they may touch and form pockets), the start
    /// heading within 1 rad of the goal's bearing.
    pub fn random(seed: u64) -> Scenario {
        let mut bits = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = move |lo: f64, hi: f64| {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            lo + (hi - lo) * ((bits >> 11) as f64 / (1u64 << 53) as f64)
        };
        loop {
            let start = [next(-8.0, 8.0), next(-8.0, 8.0)];
            let (bearing, length) = (next(-std::f64::consts::PI, std::f64::consts::PI), next(6.0, 14.0));
            let (sin, cos) = bearing.sin_cos();
            let goal = [start[0] + length * cos, start[1] + length * sin];
            let count = [0, 4, 8, 12][(next(0.0, 4.0) as usize).min(3)];
            let obstacles: Vec<Obstacle> = (0..count)
                .map(|_| {
                    let (t, off) = (next(0.15, 0.85), next(-2.5, 2.5));
                    let center = [start[0] + t * (goal[0] - start[0]) - off * sin, start[1] + t * (goal[1] - start[1]) + off * cos];
                    if next(0.0, 1.0) < 0.5 {
                        Obstacle::Circle { center, radius: next(0.3, 1.0) }
                    } else {
                        Obstacle::Ellipse { center, semi_axes: [next(0.3, 1.0), next(0.3, 0.8)], angle: next(-3.0, 3.0) }
                    }
                })
                .collect();
            let clear = |p: [f64; 2]| obstacles.iter().all(|o| o.barrier(0.9).value(p) > 0.0);
            if clear(start) && clear(goal) {
                let heading = bearing + next(-1.0, 1.0);
                return Scenario { name: format!("random-{seed}"), start: Start { position: start, heading }, goal, obstacles, appear: vec![] };
            }
        }
    }

    /// Loads every `*.json` in a directory, sorted by file name.
    pub fn load_dir(dir: &Path) -> Result<Vec<Scenario>, String> {
        Ok(Scenario::read_dir(dir)?.into_iter().map(|(s, _)| s).collect())
    }

    /// [`Scenario::read`] on every `*.json` in a directory, sorted by file name.
    pub fn read_dir(dir: &Path) -> Result<Vec<(Scenario, Vec<UnknownField>)>, String> {
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .map_err(|e| format!("{}: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        files.sort();
        files.iter().map(|p| Scenario::read(p)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper20_maps_load() {
        let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20"));
        let maps = Scenario::load_dir(dir).unwrap();
        assert_eq!(maps.len(), 20);
        assert_eq!(maps[0].name, "env-01");
        assert_eq!(maps[0].goal, [10.0, 10.0]);
        assert_eq!(maps[0].obstacles.len(), 8);
        assert!(matches!(maps[0].obstacles[1], Obstacle::Ellipse { .. }));
    }

    #[test]
    fn shipped_maps_have_no_unknown_fields_and_misspellings_are_named() {
        for set in ["paper20", "cluttered20"] {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenarios").join(set);
            for (s, unknown) in Scenario::read_dir(&dir).unwrap() {
                assert!(unknown.is_empty(), "{set}/{}: {unknown:?}", s.name);
            }
        }
        let v = input::parse_text(
            r#"{"name": "x", "start": {"position": [0, 0], "heading": 0, "headng": 1}, "goal": [1, 1],
                "obstacels": [], "appear": [{"time": 1, "tme": 2, "circle": {"center": [0, 0], "radius": 1}}]}"#,
        )
        .unwrap();
        let got: Vec<String> = input::unknown_fields(&v, Scenario::FIELDS).iter().map(|u| u.to_string()).collect();
        assert_eq!(
            got,
            [
                "unknown field `appear[0].tme` ignored (did you mean `time`?)",
                "unknown field `obstacels` ignored (did you mean `obstacles`?)",
                "unknown field `start.headng` ignored (did you mean `heading`?)",
            ]
        );
    }

    #[test]
    fn refusals_name_the_field() {
        let e = Scenario::parse(r#"{"name": "x", "start": {"position": [0, 0]}, "goal": [1, 1]}"#).unwrap_err();
        assert_eq!(e.field, "start.heading");
        let e = Scenario::parse(r#"{"name": "x", "start": {"position": [0, 0], "heading": 0}, "goal": [1]}"#).unwrap_err();
        assert_eq!(e.field, "goal");
        // found by the `scenario_cycle` fuzz target (the guide's grid overflowed)
        let e = Scenario::parse(r#"{"name": "x", "start": {"position": [0, 0], "heading": 0}, "goal": [1e117, 1]}"#).unwrap_err();
        assert_eq!(e.to_string(), "goal[0]: |1e117| exceeds 1000000");
        let far = r#"{"name": "x", "start": {"position": [0, 0], "heading": 0}, "goal": [1, 1],
            "obstacles": [{"circle": {"center": [0, -2e6], "radius": 1}}]}"#;
        assert_eq!(Scenario::parse(far).unwrap_err().field, "obstacles[0].circle.center[1]");
        let e = Scenario::parse("{").unwrap_err();
        assert!(e.message.contains("not valid JSON"));
    }

    #[test]
    fn appearing_obstacles_parse_and_refusals_name_the_field() {
        let head = r#"{"name": "x", "start": {"position": [0, 0], "heading": 0}, "goal": [5, 0], "appear": "#;
        let s = Scenario::parse(&format!(r#"{head}[{{"time": 2.5, "circle": {{"center": [2, 0], "radius": 0.3}}}}]}}"#)).unwrap();
        assert_eq!(s.appear, [Appearing { time: 2.5, obstacle: Obstacle::Circle { center: [2.0, 0.0], radius: 0.3 } }]);
        // the JSON written back reads the same
        let back: Scenario = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
        assert!(!serde_json::to_string(&Scenario { appear: vec![], ..s.clone() }).unwrap().contains("appear"));
        let bad = |body: &str| Scenario::parse(&format!("{head}{body}}}")).unwrap_err();
        assert_eq!(bad(r#"[{"circle": {"center": [2, 0], "radius": 0.3}}]"#).field, "appear[0].time");
        assert_eq!(bad(r#"[{"time": 1, "circle": {"center": [2, 0], "radius": -1}}]"#).field, "appear[0].circle.radius");
        assert_eq!(bad(r#"[{"time": -1, "circle": {"center": [2, 0], "radius": 1}}]"#).field, "appear[0].time");
        let e = bad(r#"[{"time": 2, "circle": {"center": [2, 0], "radius": 1}}, {"time": 1, "circle": {"center": [2, 0], "radius": 1}}]"#);
        assert_eq!(e.field, "appear[1].time");
        assert_eq!(bad(r#"{"time": 1}"#).field, "appear");
    }
}
