//! `lipmpc navigate --sim`: the worlds it knows and the errors for the ones it cannot run.
use std::process::Command;

fn navigate(extra: &[&str]) -> (bool, String) {
    let map = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-01.json");
    let out = std::env::temp_dir().join(format!("lipmpc-sim-flag-{}", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_lipmpc"))
        .args(["navigate", map, "-q", "--out"])
        .arg(&out)
        .args(extra)
        .output()
        .expect("lipmpc runs");
    (o.status.success(), String::from_utf8_lossy(&o.stderr).into_owned())
}

#[test]
fn unknown_world_is_refused_by_name() {
    let (ok, err) = navigate(&["--sim", "gazebo"]);
    assert!(!ok);
    assert!(err.contains("--sim") && err.contains("gazebo") && err.contains("mujoco"), "{err}");
}

#[cfg(not(feature = "mujoco"))]
#[test]
fn mujoco_without_the_feature_says_how_to_build_it() {
    let (ok, err) = navigate(&["--sim", "mujoco"]);
    assert!(!ok);
    assert!(err.contains("--features mujoco"), "{err}");
}

#[cfg(feature = "mujoco")]
#[test]
fn lip_disturbances_are_refused_on_the_robot() {
    let (ok, err) = navigate(&["--sim", "mujoco", "--disturb"]);
    assert!(!ok);
    assert!(err.contains("--sim lip only"), "{err}");
}
