//! Scenes built from a scenario: a floor, the obstacles as 1.5 m tall prisms (circles as
//! cylinders, ellipses as elliptic prisms from inline convex meshes) and the robot.
use super::digit;
use std::fmt::Write;

/// Height of every obstacle prism (m).
pub const OBSTACLE_HEIGHT: f64 = 1.5;
/// Vertices on each ellipse outline.
const ELLIPSE_VERTICES: usize = 32;

/// Where the robot starts, at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Start {
    /// Horizontal position of the centre of mass, world frame (m).
    pub position: [f64; 2],
    /// Yaw of the robot from the world x axis (rad).
    pub heading: f64,
}

/// An obstacle of the scene, at its true size: the navigation's own type (one obstacle
/// format for the planner, the judge and the physics).
pub use crate::obstacle::Obstacle;

/// What a scene is built from: the start pose, the goal and the obstacles of a scenario file.
/// Files are read by [`crate::scenario::Scenario`] (one reader, one set of refusals for
/// `walk`, `navigate` and the library); this is its conversion for the simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Scenario name; also put in the MJCF model name.
    pub name: String,
    /// Start pose of the robot.
    pub start: Start,
    /// Goal position of the centre of mass, world frame (m).
    pub goal: [f64; 2],
    /// Obstacles at their true size.
    pub obstacles: Vec<Obstacle>,
}

impl From<&crate::scenario::Scenario> for Scenario {
    /// The scene of a navigation scenario (its appearing obstacles are not part of the scene).
    fn from(s: &crate::scenario::Scenario) -> Scenario {
        Scenario {
            name: s.name.clone(),
            start: Start { position: s.start.position, heading: s.start.heading },
            goal: s.goal,
            obstacles: s.obstacles.clone(),
        }
    }
}

impl Scenario {
    /// Parses and checks scenario text (as [`crate::scenario::Scenario::parse`]: errors name the
    /// offending field).
    pub fn from_json(text: &str) -> Result<Scenario, String> {
        crate::scenario::Scenario::parse(text).map(|s| Scenario::from(&s)).map_err(|e| e.to_string())
    }

    /// Loads a scenario file; the error names the file.
    pub fn from_file(path: &std::path::Path) -> Result<Scenario, String> {
        crate::scenario::Scenario::load(path).map(|s| Scenario::from(&s))
    }

    /// An empty floor with the robot at the origin facing +x.
    pub fn open_floor() -> Scenario {
        Scenario {
            name: "open-floor".into(),
            start: Start { position: [0.0, 0.0], heading: 0.0 },
            goal: [10.0, 0.0],
            obstacles: vec![],
        }
    }
}

/// Everything needed to build a simulation scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSpec {
    /// The scenario whose name and obstacles go into the scene (the start pose is set later,
    /// through `qpos`).
    pub scenario: Scenario,
    /// Physics time step (s); the controller runs once per step.
    pub timestep: f64,
    /// Floor sliding friction coefficient.
    pub floor_friction: f64,
}

impl SceneSpec {
    /// The scene of a scenario, with a 1 ms time step and floor friction 1.0.
    pub fn new(scenario: Scenario) -> SceneSpec {
        SceneSpec { scenario, timestep: 0.001, floor_friction: 1.0 }
    }

    /// The full MJCF document of the scene.
    pub fn to_mjcf(&self) -> String {
        let mut assets = String::new();
        let mut geoms = String::new();
        for (i, o) in self.scenario.obstacles.iter().enumerate() {
            match o {
                Obstacle::Circle { center, radius } => {
                    let _ = write!(
                        geoms,
                        "\n  <geom name=\"obstacle_{i}\" type=\"cylinder\" size=\"{radius} {hh}\" pos=\"{} {} {hh}\" class=\"obstacle\"/>",
                        center[0],
                        center[1],
                        hh = OBSTACLE_HEIGHT / 2.0
                    );
                }
                Obstacle::Ellipse { center, semi_axes, angle } => {
                    let mut verts = String::new();
                    for z in [0.0, OBSTACLE_HEIGHT] {
                        for k in 0..ELLIPSE_VERTICES {
                            let t = 2.0 * std::f64::consts::PI * k as f64 / ELLIPSE_VERTICES as f64;
                            let _ = write!(verts, "{:.5} {:.5} {z} ", semi_axes[0] * t.cos(), semi_axes[1] * t.sin());
                        }
                    }
                    let _ = write!(assets, "\n  <mesh name=\"ellipse_{i}\" vertex=\"{}\"/>", verts.trim_end());
                    let _ = write!(
                        geoms,
                        "\n  <geom name=\"obstacle_{i}\" type=\"mesh\" mesh=\"ellipse_{i}\" pos=\"{} {} 0\" euler=\"0 0 {angle}\" class=\"obstacle\"/>",
                        center[0], center[1]
                    );
                }
            }
        }
        format!(
            r#"<mujoco model="digit-class {name}">
<compiler angle="radian" autolimits="true"/>
<option timestep="{dt}" solver="Newton" iterations="50" cone="pyramidal" impratio="10" integrator="Euler">
  <flag multiccd="enable"/>
</option>
<size nconmax="400" njmax="2000"/>
{defaults}
<default>
  <default class="obstacle">
    <geom contype="0" conaffinity="1" rgba="0.8 0.4 0.3 1"/>
  </default>
</default>
<asset>{assets}
</asset>
<worldbody>
  <geom name="floor" type="plane" size="0 0 1" contype="0" conaffinity="1" friction="{mu} 0.02 0.001"/>{geoms}
{robot}
</worldbody>
{actuators}
{sensors}
</mujoco>
"#,
            name = xml_escape(&self.scenario.name),
            dt = self.timestep,
            defaults = digit::robot_defaults(),
            mu = self.floor_friction,
            robot = digit::robot_bodies(),
            actuators = digit::robot_actuators(),
            sensors = digit::robot_sensors(),
        )
    }
}

fn xml_escape(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '<' => "&lt;".to_string(),
            '>' => "&gt;".to_string(),
            '&' => "&amp;".to_string(),
            '"' => "&quot;".to_string(),
            c => c.to_string(),
        })
        .collect()
}
