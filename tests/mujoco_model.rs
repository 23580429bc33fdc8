//! FFI and model checks: loading, error text, named access, masses, Jacobians, contacts.
#![cfg(feature = "mujoco")]
use lipmpc::sim::mujoco::digit::{self, Side};
use lipmpc::sim::mujoco::model::{Model, ObjKind, Simulation};
use lipmpc::sim::mujoco::scene::{Scenario, SceneSpec};

fn scene_model() -> Model {
    Model::from_xml_str(&SceneSpec::new(Scenario::open_floor()).to_mjcf()).expect("scene loads")
}

#[test]
fn bad_mjcf_reports_mujoco_error_text() {
    let err = Model::from_xml_str("<mujoco><worldbody><geom type=\"sphere\"/></worldbody>").err().unwrap();
    assert!(err.0.contains("MuJoCo could not load"), "{err}");
    assert!(err.0.len() > "MuJoCo could not load the model: ".len(), "{err}");
    let missing = Model::from_xml_file(std::path::Path::new("/nonexistent/model.xml")).err().unwrap();
    assert!(missing.0.contains("could not load"), "{missing}");
}

#[test]
fn robot_masses_and_sizes_match_the_facts_sheet() {
    let m = scene_model();
    assert_eq!(m.nv(), 18, "free joint + 12 leg joints");
    assert_eq!(m.nu(), 12);
    let torso = m.id(ObjKind::Body, digit::TORSO).unwrap();
    let total: f64 = (1..m.nbody()).filter(|&b| m.body_root(b) == torso).map(|b| m.body_mass(b)).sum();
    assert!((total - digit::TOTAL_MASS).abs() < 0.1, "total mass {total}");
    let knee = m.id(ObjKind::Actuator, "left_knee").unwrap();
    assert_eq!(m.actuator_ctrlrange(knee), [-231.3, 231.3]);
    assert!(m.id(ObjKind::Joint, "no_such_joint").is_err());
}

#[test]
fn site_jacobian_matches_finite_difference() {
    let m = scene_model();
    let site = m.id(ObjKind::Site, &digit::sole_site(Side::Left)).unwrap();
    let knee = m.id(ObjKind::Joint, "left_knee").unwrap();
    let (qa, da) = (m.jnt_qposadr(knee), m.jnt_dofadr(knee));
    let nv = m.nv();
    let mut sim = Simulation::new(m).unwrap();
    let (mut jp, mut jr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    sim.jac_site(site, &mut jp, &mut jr);
    let p0 = sim.site_xpos(site);
    let h = 1e-6;
    sim.qpos_mut()[qa] += h;
    sim.forward();
    let p1 = sim.site_xpos(site);
    for r in 0..3 {
        let fd = (p1[r] - p0[r]) / h;
        assert!((fd - jp[r * nv + da]).abs() < 1e-4, "row {r}: fd {fd} vs {}", jp[r * nv + da]);
    }
    let mut mm = vec![0.0; nv * nv];
    sim.mass_matrix(&mut mm);
    assert!((mm[0] - digit::TOTAL_MASS).abs() < 0.1, "M[0,0] is the total mass: {}", mm[0]);
}

#[test]
fn released_robot_rests_on_both_flat_feet() {
    let m = scene_model();
    let floor = m.id(ObjKind::Geom, "floor").unwrap();
    let mut sim = Simulation::new(m).unwrap();
    for _ in 0..40 {
        sim.step();
    }
    let feet: Vec<usize> = [Side::Left, Side::Right]
        .iter()
        .map(|&s| sim.model().id(ObjKind::Geom, &format!("{}_foot_g", s.name())).unwrap())
        .collect();
    let mut touching = 0;
    let mut normal_force = 0.0;
    for i in 0..sim.ncon() {
        let c = sim.contact(i);
        if (c.geom1 == floor && feet.contains(&c.geom2)) || (c.geom2 == floor && feet.contains(&c.geom1)) {
            touching += 1;
            normal_force += sim.contact_force(i)[0];
        }
    }
    assert!(touching >= 8, "four contacts per box foot: {touching}");
    assert!(normal_force > 0.0);
}

#[test]
fn imu_sensor_reads_the_torso_orientation() {
    let m = scene_model();
    let quat = m.id(ObjKind::Sensor, digit::IMU_QUAT).unwrap();
    let torso = m.id(ObjKind::Body, digit::TORSO).unwrap();
    assert_eq!(m.sensor_span(quat).1, 4);
    let mut sim = Simulation::new(m).unwrap();
    sim.qpos_mut()[3] = (0.3f64).cos();
    sim.qpos_mut()[6] = (0.3f64).sin();
    sim.forward();
    let q = sim.sensor(quat).to_vec();
    let x = sim.body_xquat(torso);
    for k in 0..4 {
        assert!((q[k] - x[k]).abs() < 1e-9, "{q:?} vs {x:?}");
    }
    assert!((lipmpc::sim::mujoco::estimator::yaw_of_quat(&q) - 0.6).abs() < 1e-9);
}

#[test]
fn model_loads_from_a_file_too() {
    let xml = SceneSpec::new(Scenario::open_floor()).to_mjcf();
    let path = std::env::temp_dir().join(format!("lipmpc-digit-{}.xml", std::process::id()));
    std::fs::write(&path, xml).unwrap();
    let m = Model::from_xml_file(&path);
    std::fs::remove_file(&path).ok();
    let m = m.expect("file loads");
    assert_eq!(m.nu(), 12);
    assert!((m.timestep() - 0.001).abs() < 1e-12);
    assert!((m.gravity()[2] + 9.81).abs() < 1e-9);
}

#[test]
fn nominal_stand_geometry_matches_the_facts_sheet() {
    let m = scene_model();
    let body = |n: &str| m.id(ObjKind::Body, n).unwrap();
    let (torso, lthigh, rthigh, lhip, rhip) =
        (body("torso"), body("left_thigh"), body("right_thigh"), body("left_hip_roll"), body("right_hip_roll"));
    let (lank, lfoot) = (body("left_ankle"), body("left_foot"));
    let arms: Vec<usize> = ["left_upper_arm", "left_forearm", "right_upper_arm", "right_forearm"].iter().map(|n| body(n)).collect();
    let sole = m.id(ObjKind::Site, &digit::sole_site(Side::Left)).unwrap();
    let upper_mass: f64 = m.body_mass(torso) + arms.iter().map(|&b| m.body_mass(b)).sum::<f64>();
    let leg_mass: f64 = (1..m.nbody()).filter(|&b| m.body_root(b) == torso).map(|b| m.body_mass(b)).sum::<f64>() - upper_mass;
    let sim = Simulation::new(m).unwrap();
    // All joints at zero: the nominal stand, pelvis origin 1.04 m up.
    let com = sim.subtree_com(torso);
    assert!(com[2] > 0.97 && com[2] < 0.99, "standing CoM height {}", com[2]);
    assert!(sim.site_xpos(sole)[2].abs() < 0.002, "sole on the floor: {}", sim.site_xpos(sole)[2]);
    let (lt, rt) = (sim.body_xpos(lthigh), sim.body_xpos(rthigh));
    assert!((lt[2] - 0.92).abs() < 0.005, "hip pitch height {}", lt[2]);
    assert!((lt[1] - rt[1] - 0.201).abs() < 1e-6);
    assert!((sim.body_xpos(lhip)[1] - sim.body_xpos(rhip)[1] - 0.182).abs() < 1e-6);
    let ank = sim.body_xpos(lank);
    let hip_to_ankle = ((ank[0] - lt[0]).powi(2) + (ank[1] - lt[1]).powi(2) + (ank[2] - lt[2]).powi(2)).sqrt();
    assert!((hip_to_ankle - 0.857).abs() < 0.002, "hip pitch to ankle {hip_to_ankle}");
    assert!((sim.body_xpos(lfoot)[2] - digit::ANKLE_TO_SOLE).abs() < 0.002);
    assert!((upper_mass - 22.2).abs() < 0.05, "torso with arms {upper_mass}");
    assert!((leg_mass / 2.0 - 12.86).abs() < 0.05, "leg mass {}", leg_mass / 2.0);
    // Torso with arms: CoM 0.26 m up and about 0.03 m back from the pelvis origin.
    let p = sim.body_xpos(torso);
    let mut c = [0.0; 3];
    for b in std::iter::once(torso).chain(arms.iter().copied()) {
        let x = sim.body_xipos(b);
        let mb = sim.model().body_mass(b);
        for k in 0..3 {
            c[k] += mb * (x[k] - p[k]) / upper_mass;
        }
    }
    assert!((c[2] - 0.26).abs() < 0.01 && (c[0] + 0.03).abs() < 0.01, "upper-body CoM offset {c:?}");
}

#[test]
fn joint_encoders_read_the_joint_angles_by_name() {
    let m = scene_model();
    let knee = m.id(ObjKind::Joint, "right_knee").unwrap();
    let enc = m.id(ObjKind::Sensor, "right_knee_enc").unwrap();
    let act = m.id(ObjKind::Actuator, "right_knee").unwrap();
    assert_eq!(m.actuator_joint(act), knee);
    assert_eq!(m.actuator_gear(act), 1.0);
    let adr = m.jnt_qposadr(knee);
    let mut sim = Simulation::new(m).unwrap();
    sim.qpos_mut()[adr] = 0.3;
    sim.forward();
    assert_eq!(sim.joint_pos(knee), 0.3);
    assert!((sim.sensor(enc)[0] - 0.3).abs() < 1e-12);
    assert_eq!(sim.joint_vel(knee), 0.0);
    let range = sim.model().jnt_range(knee);
    assert_eq!(range, digit::LEG_JOINTS[3].1);
}
