//! Our own MJCF description of a Digit-class humanoid, written from the figures in
//! `../shared/robots/digit-facts.md`. Primitive geoms only.
//!
//! Simplifications, as the facts sheet allows: the knee and the passively driven tarsus form one
//! serial "reverse knee" (hip pitch → knee point 0.566 m, knee point → ankle 0.41 m, the knee
//! point 0.23 m behind the hip–ankle line at stand, so hip pitch → ankle is 0.857 m); the arms
//! are held still, welded to the torso; shin and heel springs are rigid.
use std::fmt::Write;

/// The two legs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Side {
    /// The left leg, on the +y side of the torso.
    Left,
    /// The right leg, on the −y side of the torso.
    Right,
}

impl Side {
    /// The other leg.
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
    /// +1 for the left leg, −1 for the right.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
    /// `left` or `right`, the prefix of the leg's names in the MJCF.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// Leg joints from the pelvis down, with range and joint-side torque limit. Ranges and limits
/// are the facts sheet's, except the serial "knee" (knee and tarsus in one): its zero is the
/// stand (hip pitch → ankle 0.857 m) and −1.0..0.7 spans about 0.54..0.96 m of hip–ankle
/// length (the sheet: 0.58–0.96 m); positive extends. Each ankle axis gets the full 42 Nm of
/// one toe motor (on Digit the two motors share pitch and roll).
pub const LEG_JOINTS: [(&str, [f64; 2], f64); 6] = [
    ("hip_roll", [-1.047, 1.047], 126.7),
    ("hip_yaw", [-0.698, 0.698], 79.2),
    ("hip_pitch", [-1.047, 1.571], 216.9),
    ("knee", [-1.0, 0.7], 231.3),
    ("ankle_pitch", [-0.768, 0.593], 42.0),
    ("ankle_roll", [-0.646, 0.576], 42.0),
];

/// Ankle to sole (m).
pub const ANKLE_TO_SOLE: f64 = 0.064;
/// Foot box half sizes (m): 0.235 x 0.080 x 0.023.
pub const FOOT_HALF: [f64; 3] = [0.1175, 0.040, 0.0115];
/// Hip-roll axes sit ±0.091 m from the centre line, at the pelvis origin.
pub const HIP_ROLL_Y: f64 = 0.091;
/// Hip pitch relative to hip roll: 0.045 m behind, 0.118 m below, 0.0095 m further out.
pub const HIP_PITCH_OFFSET: [f64; 3] = [-0.045, 0.0095, -0.118];
/// Knee point relative to hip pitch at stand, and ankle relative to the knee point.
pub const THIGH: [f64; 2] = [-0.23, -0.5176];
/// Ankle relative to the knee point, `[x, z]` in the tarsus body frame (m).
pub const SHIN: [f64; 2] = [0.23, -0.3394];
/// Total mass (kg) of the model below, used by tests.
pub const TOTAL_MASS: f64 = 47.9;

/// Joint name for a side, e.g. `left_knee`.
pub fn joint_name(side: Side, joint: &str) -> String {
    format!("{}_{joint}", side.name())
}

/// Name of the sole site of a foot (centre of the sole's bottom face).
pub fn sole_site(side: Side) -> String {
    format!("{}_sole", side.name())
}

/// Name of a foot body.
pub fn foot_body(side: Side) -> String {
    format!("{}_foot", side.name())
}

/// The root body.
pub const TORSO: &str = "torso";

fn leg(out: &mut String, side: Side) {
    let s = side.sign();
    let n = side.name();
    let r = |j: usize| LEG_JOINTS[j].1;
    let [hx, hy, hz] = HIP_PITCH_OFFSET;
    // Frame offsets chain hip roll -> hip yaw -> hip pitch so that hip pitch lands at HIP_PITCH_OFFSET.
    let _ = write!(
        out,
        r#"
    <body name="{n}_hip_roll" pos="0 {y0} 0">
      <joint name="{n}_hip_roll" axis="1 0 0" range="{r0a} {r0b}"/>
      <inertial pos="-0.02 0 -0.02" mass="0.80" diaginertia="0.0015 0.0015 0.0012"/>
      <geom name="{n}_hip_roll_g" type="cylinder" size="0.05 0.04" euler="0 1.5708 0" pos="-0.01 0 0"/>
      <body name="{n}_hip_yaw" pos="-0.015 0 -0.05">
        <joint name="{n}_hip_yaw" axis="0 0 1" range="{r1a} {r1b}"/>
        <inertial pos="-0.02 {yy} -0.04" mass="0.93" diaginertia="0.002 0.002 0.0015"/>
        <geom name="{n}_hip_yaw_g" type="cylinder" size="0.045 0.03" pos="-0.02 0 -0.02"/>
        <body name="{n}_thigh" pos="{tx} {ty} {tz}">
          <joint name="{n}_hip_pitch" axis="0 1 0" range="{r2a} {r2b}"/>
          <inertial pos="-0.013 {yt} -0.117" mass="8.54" diaginertia="0.161 0.223 0.076"/>
          <geom name="{n}_hip_pitch_g" type="cylinder" size="0.07 0.05" euler="1.5708 0 0"/>
          <geom name="{n}_thigh_g" type="capsule" size="0.045" fromto="0 0 -0.05 {kx} 0 {kz}"/>
          <body name="{n}_tarsus" pos="{kx} 0 {kz}">
            <joint name="{n}_knee" axis="0 1 0" range="{r3a} {r3b}"/>
            <inertial pos="0.092 0 -0.136" mass="2.00" diaginertia="0.021 0.030 0.010"/>
            <geom name="{n}_tarsus_g" type="capsule" size="0.03" fromto="0 0 0 {ax} 0 {az}"/>
            <body name="{n}_ankle" pos="{ax} 0 {az}">
              <joint name="{n}_ankle_pitch" axis="0 1 0" range="{r4a} {r4b}"/>
              <inertial pos="0 0 0" mass="0.08" diaginertia="0.0001 0.0001 0.0001"/>
              <geom name="{n}_ankle_g" type="sphere" size="0.02"/>
              <body name="{n}_foot">
                <joint name="{n}_ankle_roll" axis="1 0 0" range="{r5a} {r5b}"/>
                <inertial pos="-0.006 0 -0.033" mass="0.50" diaginertia="0.0005 0.0025 0.0028"/>
                <geom name="{n}_foot_g" type="box" size="{fx} {fy} {fz}" pos="0 0 {fcz}" friction="1.0 0.02 0.001"/>
                <site name="{n}_sole" pos="0 0 {sole}" size="0.01"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>"#,
        y0 = s * HIP_ROLL_Y,
        yy = s * 0.001,
        r0a = r(0)[0],
        r0b = r(0)[1],
        r1a = r(1)[0],
        r1b = r(1)[1],
        r2a = r(2)[0],
        r2b = r(2)[1],
        r3a = r(3)[0],
        r3b = r(3)[1],
        r4a = r(4)[0],
        r4b = r(4)[1],
        r5a = r(5)[0],
        r5b = r(5)[1],
        tx = hx + 0.015,
        ty = s * hy,
        tz = hz + 0.05,
        yt = s * 0.03,
        kx = THIGH[0],
        kz = THIGH[1],
        ax = SHIN[0],
        az = SHIN[1],
        fx = FOOT_HALF[0],
        fy = FOOT_HALF[1],
        fz = FOOT_HALF[2],
        fcz = -ANKLE_TO_SOLE + FOOT_HALF[2],
        sole = -ANKLE_TO_SOLE,
    );
}

fn arm(out: &mut String, side: Side) {
    let s = side.sign();
    let n = side.name();
    // Arms hang slightly behind the torso so that torso + arms has its CoM 0.03 m back (22.2 kg).
    let _ = write!(
        out,
        r#"
    <body name="{n}_upper_arm" pos="-0.06 {ys} 0.44">
      <inertial pos="-0.03 0 -0.08" mass="2.00" diaginertia="0.012 0.012 0.003"/>
      <geom name="{n}_upper_arm_g" type="capsule" size="0.04" fromto="0 0 0 -0.05 0 -0.24"/>
      <body name="{n}_forearm" pos="-0.05 0 -0.24">
        <inertial pos="-0.02 0 -0.08" mass="1.59" diaginertia="0.008 0.008 0.002"/>
        <geom name="{n}_forearm_g" type="capsule" size="0.035" fromto="0 0 0 -0.03 0 -0.2"/>
      </body>
    </body>"#,
        ys = s * 0.2,
    );
}

/// The robot's `<body>` tree (to put inside `<worldbody>`), placed with its pelvis origin at
/// the world origin; the initial pose is set through `qpos` at start-up.
pub fn robot_bodies() -> String {
    let mut out = String::new();
    let _ = write!(
        out,
        r#"
  <body name="{TORSO}" pos="0 0 1.04">
    <freejoint name="root"/>
    <inertial pos="0 0 0.26" mass="15.03" diaginertia="0.376 0.344 0.099"/>
    <geom name="pelvis_g" type="box" size="0.08 0.12 0.05" pos="-0.02 0 0.02"/>
    <geom name="torso_g" type="box" size="0.09 0.14 0.2" pos="-0.01 0 0.32"/>
    <site name="imu" pos="0 0 0.26" size="0.01"/>"#
    );
    for side in [Side::Left, Side::Right] {
        arm(&mut out, side);
    }
    for side in [Side::Left, Side::Right] {
        leg(&mut out, side);
    }
    out.push_str("\n  </body>");
    out
}

/// Joint-torque actuators with the facts sheet's limits.
pub fn robot_actuators() -> String {
    let mut out = String::from("\n<actuator>");
    for side in [Side::Left, Side::Right] {
        for (j, _, limit) in LEG_JOINTS {
            let name = joint_name(side, j);
            let _ = write!(
                out,
                "\n  <motor name=\"{name}\" joint=\"{name}\" gear=\"1\" ctrlrange=\"{lo} {limit}\"/>",
                lo = -limit
            );
        }
    }
    out.push_str("\n</actuator>");
    out
}

/// Names of the torso IMU sensors.
pub const IMU_QUAT: &str = "imu_quat";
/// Name of the torso IMU's gyro: angular velocity in the `imu` site frame (rad/s).
pub const IMU_GYRO: &str = "imu_gyro";
/// Name of the torso IMU's accelerometer: specific force in the `imu` site frame (m/s^2).
pub const IMU_ACC: &str = "imu_acc";

/// The sensors a Digit-class robot carries: a torso IMU (orientation, angular rate, specific
/// force) and joint encoders.
pub fn robot_sensors() -> String {
    let mut out = format!(
        "\n<sensor>\n  <framequat name=\"{IMU_QUAT}\" objtype=\"site\" objname=\"imu\"/>\n  <gyro name=\"{IMU_GYRO}\" site=\"imu\"/>\n  <accelerometer name=\"{IMU_ACC}\" site=\"imu\"/>"
    );
    for side in [Side::Left, Side::Right] {
        for (j, _, _) in LEG_JOINTS {
            let name = joint_name(side, j);
            let _ = write!(out, "\n  <jointpos name=\"{name}_enc\" joint=\"{name}\"/>");
        }
    }
    out.push_str("\n</sensor>");
    out
}

/// Joint defaults: damping and reflected rotor inertia of the actuated joints.
pub fn robot_defaults() -> String {
    r#"
<default>
  <joint damping="1.0" armature="0.1"/>
  <geom contype="1" conaffinity="0" condim="3" friction="1.0 0.02 0.001" rgba="0.6 0.6 0.65 1"/>
  <site rgba="1 0 0 1"/>
</default>"#
        .to_string()
}
