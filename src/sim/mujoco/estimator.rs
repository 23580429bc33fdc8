//! State estimation from simulation data the way a robot would have it: CoM position and
//! velocity (from joint encoders and the floating-base state an IMU-based filter supplies),
//! torso yaw, which foot is loaded and where it is.
use super::digit::Side;

/// What the planner sees of the robot.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct EstimatedState {
    /// Simulation time (s).
    pub time: f64,
    /// Whole-body centre of mass (m).
    pub com: [f64; 3],
    /// Whole-body CoM velocity (m/s), from the CoM Jacobian at the last control tick.
    pub com_vel: [f64; 3],
    /// Torso yaw (rad).
    pub yaw: f64,
    /// The foot carrying the robot in the current step.
    pub stance: Side,
    /// Sole centre of the stance foot.
    pub stance_foot_pos: [f64; 3],
    /// Time since the current step began (s); 0 while standing.
    pub time_in_step: f64,
    /// Whether each foot (left, right) carries load, from the contact forces.
    pub foot_contact: [bool; 2],
    /// Whether the robot is in single support (walking) rather than standing.
    pub stepping: bool,
}

/// Yaw of a row-major rotation matrix.
pub fn yaw_of(r: &[f64; 9]) -> f64 {
    r[3].atan2(r[0])
}

/// Yaw of a unit quaternion (w, x, y, z), as read from the IMU.
pub fn yaw_of_quat(q: &[f64]) -> f64 {
    (2.0 * (q[0] * q[3] + q[1] * q[2])).atan2(1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]))
}

/// Tilt from vertical (rad) of a row-major rotation matrix's z axis.
pub fn tilt_of(r: &[f64; 9]) -> f64 {
    r[8].clamp(-1.0, 1.0).acos()
}
