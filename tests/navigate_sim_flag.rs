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

/// A scenario or parameter file's fields that are not read get a warning each; the run goes on.
#[test]
fn unknown_fields_of_scenario_and_parameter_files_are_warned_about() {
    let dir = std::env::temp_dir().join(format!("lipmpc-unknown-fields-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let map = dir.join("map.json");
    std::fs::write(&map, r#"{"name": "m", "start": {"position": [0, 0], "heading": 0}, "goal": [1, 0], "obstacels": []}"#).unwrap();
    let params = dir.join("params.json");
    std::fs::write(&params, r#"{"mpc": {"horizon": 3, "gama": 0.2}, "robt": {}}"#).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_lipmpc"))
        .args(["navigate", "-q", "--planner", "lip-mpc", "--params"])
        .arg(&params)
        .arg(&map)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .expect("lipmpc runs");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("unknown field `mpc.gama` ignored (did you mean `gamma`?)"), "{err}");
    assert!(err.contains("unknown field `robt` ignored (did you mean `robot`?)"), "{err}");
    assert!(err.contains("scenario m: unknown field `obstacels` ignored (did you mean `obstacles`?)"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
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
