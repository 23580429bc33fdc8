//! What the navigation loop needs from a walking robot (the "plant"): a measured state, a way to
//! command the next landing, and time advance with events. The exact LIP world
//! ([`crate::sim::lip::LipPlant`]) implements it; a physics simulation can too.

pub use crate::lip::Stance as Foot;
use crate::nav::faults::Push;
use crate::obstacle::Obstacle;

/// What the robot's estimator reports (possibly noisy).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// CoM `[px, vx, py, vy]` in the global frame.
    pub com: [f64; 4],
    /// Current heading.
    pub heading: f64,
    /// Heading change per second commanded for the current step (the heading is linear in time
    /// over a step, so the end-of-step heading is `heading + heading_rate * time_left`).
    pub heading_rate: f64,
    /// Foot on the ground in the current step and where it is.
    pub stance: Foot,
    /// Position of the stance foot in the global frame (m).
    pub stance_position: [f64; 2],
    /// Time since the current step began, in `[0, step_duration)`.
    pub time_in_step: f64,
}

/// Ground truth used only for metrics and pictures, never by a planner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Truth {
    /// True CoM `[px, vx, py, vy]` in the global frame (m, m/s).
    pub com: [f64; 4],
    /// True heading (rad).
    pub heading: f64,
}

/// Something that happened while the plant advanced.
#[derive(Clone, Debug, PartialEq)]
pub enum PlantEvent {
    /// The swing foot touched down: the stance switched to `foot` at `position`.
    /// `com` and `heading` are the true state at touchdown (the end-of-step state).
    Landed {
        /// Simulated time of the touchdown (s).
        time: f64,
        /// The new stance foot.
        foot: Foot,
        /// Where it landed (m, global frame).
        position: [f64; 2],
        /// True CoM `[px, vx, py, vy]` at touchdown (m, m/s).
        com: [f64; 4],
        /// True heading at touchdown (rad).
        heading: f64,
        /// Heading change commanded for the step on this foot (rad).
        heading_change: f64,
    },
    /// The robot touched a true obstacle (index into the scenario's obstacles).
    Collision {
        /// Simulated time of the contact (s).
        time: f64,
        /// Index of the obstacle touched (the scenario's obstacles, then those that appeared).
        obstacle: usize,
    },
    /// The robot fell; the reason says how it was detected.
    Fell {
        /// Simulated time of the fall (s).
        time: f64,
        /// How the fall was detected.
        reason: String,
    },
}

/// A walking robot the navigation loop can drive.
pub trait Plant {
    /// Simulated time since the start of the run.
    fn time(&self) -> f64;
    /// The estimator's view of the robot now.
    fn measure(&mut self) -> Measurement;
    /// The true state (for metrics).
    fn truth(&self) -> Truth;
    /// Where the swing foot should land at the end of the current step, and the heading change
    /// over the step that follows. The latest command before touchdown is used.
    fn command(&mut self, landing: [f64; 2], heading_change: f64);
    /// Advance simulated time by `dt`, appending what happened to `events`.
    fn advance(&mut self, dt: f64, events: &mut Vec<PlantEvent>);
    /// An obstacle appears now (a fault, [`crate::nav::faults`]): from now on the world has it
    /// (collisions with it count). Worlds that cannot add one say so.
    fn obstacle_appears(&mut self, _obstacle: &Obstacle) -> Result<(), String> {
        Err("this world cannot add obstacles during a run".into())
    }
    /// Starts a push on the robot (a fault applied on purpose, [`crate::nav::faults::Push`]);
    /// it lasts `push.duration` from now. Worlds without a body to push say so.
    fn push(&mut self, _push: &Push) -> Result<(), String> {
        Err("this world has no pushes (the LIP world has velocity kicks: `kick_rate`)".into())
    }
}
