//! `lipmpc solve` end to end: good problems give spec §4's object, whose `objective` and
//! `max_violation` we recompute here from `controls` and `x_0` alone (a second, literal reading
//! of the spec, independent of the library); bad input gives a message naming the field, a
//! non-zero exit, and nothing on stdout.

use serde_json::{json, Value};
use std::f64::consts::PI;
use std::io::Write;
use std::process::{Command, Stdio};

fn run(args: &[&str], stdin: Option<&str>) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_lipmpc"));
    cmd.args(args).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = cmd.spawn().unwrap();
    {
        let mut si = child.stdin.take().unwrap();
        if let Some(s) = stdin {
            si.write_all(s.as_bytes()).unwrap();
        }
    }
    let out = child.wait_with_output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8(out.stdout).unwrap(), String::from_utf8(out.stderr).unwrap())
}

fn spec_example() -> Value {
    json!({
      "robot": {"com_height": 1.0, "step_duration": 0.4, "gravity": 9.81},
      "mpc": {"horizon": 3, "q": 1.0, "r": 50.0,
              "vx": [0.4, 0.8], "vy": [0.15, 0.35], "leg_reach": 0.3,
              "turn_rate_max": 0.19634954084936207, "alpha": 3.6, "gamma": 0.3,
              "safety_margin": 0.4, "heading_cost": true, "maneuverability": true},
      "state": [0.0, 0.45, 0.0, 0.2, std::f64::consts::FRAC_PI_4],
      "stance": "right",
      "goal": [10.0, 10.0],
      "obstacles": [
        {"circle":  {"center": [3.0, 2.5], "radius": 0.5}},
        {"ellipse": {"center": [6.0, 6.5], "semi_axes": [0.9, 0.4], "angle": 0.6}}
      ]
    })
}

fn f(v: &Value, key: &str, default: f64) -> f64 {
    v.get(key).and_then(Value::as_f64).unwrap_or(default)
}

/// Spec §1–2 read literally: roll out `controls` from `x_0`, then the cost and every row.
fn recompute(problem: &Value, controls: &[Vec<f64>]) -> (f64, f64, Vec<[f64; 5]>) {
    let robot = problem.get("robot").cloned().unwrap_or(json!({}));
    let mpc = problem.get("mpc").cloned().unwrap_or(json!({}));
    let (h, t, g) = (f(&robot, "com_height", 1.0), f(&robot, "step_duration", 0.4), f(&robot, "gravity", 9.81));
    let q = f(&mpc, "q", 1.0);
    let heading = mpc.get("heading_cost").and_then(Value::as_bool).unwrap_or(true);
    let manoeuvre = mpc.get("maneuverability").and_then(Value::as_bool).unwrap_or(true);
    let r = if heading { f(&mpc, "r", 50.0) } else { 0.0 };
    let pair = |k: &str, d: [f64; 2]| mpc.get(k).map(|v| [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]).unwrap_or(d);
    let vx = pair("vx", [0.4, 0.8]);
    let vy = pair("vy", [0.15, 0.35]);
    let lmax = f(&mpc, "leg_reach", 0.3);
    let om_max = f(&mpc, "turn_rate_max", PI / 16.0);
    let alpha = f(&mpc, "alpha", 3.6);
    let gamma = f(&mpc, "gamma", 0.3);
    let d = f(&mpc, "safety_margin", 0.4);
    let goal = [problem["goal"][0].as_f64().unwrap(), problem["goal"][1].as_f64().unwrap()];
    let x0: Vec<f64> = problem["state"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let right_first = problem["stance"] == "right";

    let beta = (g / h).sqrt();
    let (c, s) = ((beta * t).cosh(), (beta * t).sinh());
    let mut xs = vec![[x0[0], x0[1], x0[2], x0[3], x0[4]]];
    for u in controls {
        let x = *xs.last().unwrap();
        xs.push([
            c * x[0] + s / beta * x[1] + (1.0 - c) * u[0],
            beta * s * x[0] + c * x[1] - beta * s * u[0],
            c * x[2] + s / beta * x[3] + (1.0 - c) * u[1],
            beta * s * x[2] + c * x[3] - beta * s * u[1],
            x[4] + u[2],
        ]);
    }
    let atan = |x: &[f64; 5]| (goal[1] - x[2]).atan2(goal[0] - x[0]);
    let m = ((xs[0][4] - atan(&xs[0])) / (2.0 * PI)).round();
    let mut j = 0.0;
    for x in &xs[1..] {
        let e = x[4] - atan(x) - 2.0 * PI * m;
        j += q * ((x[0] - goal[0]).powi(2) + (x[2] - goal[1]).powi(2)) + r * e * e;
    }
    let barrier = |o: &Value, p: [f64; 2]| -> f64 {
        if let Some(ci) = o.get("circle") {
            let (cx, cy, rr) = (ci["center"][0].as_f64().unwrap(), ci["center"][1].as_f64().unwrap(), ci["radius"].as_f64().unwrap());
            (p[0] - cx).powi(2) + (p[1] - cy).powi(2) - (rr + d).powi(2)
        } else {
            let e = &o["ellipse"];
            let (cx, cy) = (e["center"][0].as_f64().unwrap(), e["center"][1].as_f64().unwrap());
            let (a, b) = (e["semi_axes"][0].as_f64().unwrap() + d, e["semi_axes"][1].as_f64().unwrap() + d);
            let phi = e["angle"].as_f64().unwrap();
            let ex = phi.cos() * (p[0] - cx) + phi.sin() * (p[1] - cy);
            let ey = -phi.sin() * (p[0] - cx) + phi.cos() * (p[1] - cy);
            a * b * (ex * ex / (a * a) + ey * ey / (b * b) - 1.0)
        }
    };
    let empty = vec![];
    let obstacles = problem.get("obstacles").and_then(Value::as_array).unwrap_or(&empty);
    let mut viol: f64 = 0.0;
    for (k, u) in controls.iter().enumerate() {
        let (x, nx) = (&xs[k], &xs[k + 1]);
        let lon_next = nx[4].cos() * nx[1] + nx[4].sin() * nx[3];
        let lat_next = -nx[4].sin() * nx[1] + nx[4].cos() * nx[3];
        viol = viol.max(vx[0] - lon_next).max(lon_next - vx[1]);
        let right = (k % 2 == 0) == right_first;
        let (lo, hi) = if right { (vy[0], vy[1]) } else { (-vy[1], -vy[0]) };
        viol = viol.max(lo - lat_next).max(lat_next - hi);
        viol = viol.max((x[0] - u[0]).powi(2) + (x[2] - u[1]).powi(2) - lmax * lmax);
        viol = viol.max(u[2].abs() - om_max);
        if manoeuvre {
            let lon = x[4].cos() * x[1] + x[4].sin() * x[3];
            viol = viol.max(alpha / PI * u[2].abs() + lon - vx[1]);
        }
        for o in obstacles {
            viol = viol.max(-(barrier(o, [nx[0], nx[2]]) + (gamma - 1.0) * barrier(o, [x[0], x[2]])));
        }
    }
    (j, viol, xs)
}

fn check_solution(problem: &Value, out: &str) -> Value {
    let sol: Value = serde_json::from_str(out.trim()).expect("stdout is one JSON object");
    let n = problem.get("mpc").and_then(|m| m.get("horizon")).and_then(Value::as_u64).unwrap_or(3) as usize;
    let controls: Vec<Vec<f64>> = sol["controls"]
        .as_array()
        .unwrap()
        .iter()
        .map(|u| u.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect())
        .collect();
    assert_eq!(controls.len(), n);
    assert!(controls.iter().all(|u| u.len() == 3));
    let states = sol["states"].as_array().unwrap();
    assert_eq!(states.len(), n + 1);
    let (j, viol, xs) = recompute(problem, &controls);
    for (k, x) in xs.iter().enumerate() {
        for i in 0..5 {
            let got = states[k][i].as_f64().unwrap();
            assert!((got - x[i]).abs() <= 1e-9 * (1.0 + x[i].abs()), "state {k}[{i}]: {got} vs {}", x[i]);
        }
    }
    let obj = sol["objective"].as_f64().unwrap();
    assert!((obj - j).abs() <= 1e-9 * (1.0 + j.abs()), "objective {obj} vs recomputed {j}");
    let mv = sol["max_violation"].as_f64().unwrap();
    assert!((mv - viol).abs() <= 1e-9 * (1.0 + viol.abs()), "max_violation {mv} vs recomputed {viol}");
    let status = sol["status"].as_str().unwrap();
    assert!(["optimal", "infeasible", "max_iterations", "numerical_error"].contains(&status));
    if status == "optimal" {
        assert!(viol <= 1e-6, "optimal but violates by {viol}");
    }
    assert!(sol["iterations"].as_u64().is_some());
    assert!(sol["solve_time_s"].as_f64().unwrap() >= 0.0);
    sol
}

#[test]
fn spec_example_from_file_and_stdin() {
    let p = spec_example();
    let path = std::env::temp_dir().join(format!("lipmpc-solve-cli-{}.json", std::process::id()));
    std::fs::write(&path, p.to_string()).unwrap();
    let (code, out, err) = run(&["solve", path.to_str().unwrap()], None);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "the spec's example warns: {err}");
    let sol = check_solution(&p, &out);
    assert_eq!(sol["status"], "optimal");
    let (code, out2, _) = run(&["solve", "-"], Some(&p.to_string()));
    assert_eq!(code, 0);
    let sol2 = check_solution(&p, &out2);
    assert_eq!(sol["controls"], sol2["controls"]);
    std::fs::remove_file(path).ok();
}

#[test]
fn variants_stances_and_defaults() {
    let mut cases = vec![];
    for (heading, man) in [(true, true), (false, false), (true, false)] {
        for stance in ["left", "right"] {
            let mut p = spec_example();
            p["mpc"] = json!({"heading_cost": heading, "maneuverability": man, "horizon": 4});
            p["stance"] = json!(stance);
            p["state"] = json!([1.0, 0.5, 0.0, 0.4, 0.6]);
            cases.push(p);
        }
    }
    // robot and mpc omitted entirely.
    cases.push(json!({"state": [0.0, 0.0, 0.0, 0.0, 0.785], "stance": "right", "goal": [10.0, 10.0]}));
    for p in cases {
        let (code, out, err) = run(&["solve", "-"], Some(&p.to_string()));
        assert_eq!(code, 0, "{err}");
        let sol = check_solution(&p, &out);
        assert_eq!(sol["status"], "optimal", "{p}");
    }
}

/// Extra fields are allowed, but each gets a warning line naming it (and the field it most
/// resembles): a misspelt `obstacles` would otherwise plan through the obstacles unnoticed.
#[test]
fn misspelt_fields_are_warned_about() {
    let mut p = spec_example();
    let obstacles = p["obstacles"].take();
    let map = p.as_object_mut().unwrap();
    map.remove("obstacles");
    map.insert("obstacle".into(), obstacles);
    p["mpc"]["horizn"] = json!(5);
    p["comment"] = json!("from the spec");
    let (code, out, err) = run(&["solve", "-"], Some(&p.to_string()));
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(
        lines,
        [
            "lipmpc: warning: -: unknown field `comment` ignored",
            "lipmpc: warning: -: unknown field `mpc.horizn` ignored (did you mean `horizon`?)",
            "lipmpc: warning: -: unknown field `obstacle` ignored (did you mean `obstacles`?)",
        ]
    );
    // the plan is the one of the file as read: horizon 3 (the default), no obstacles
    let sol: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(sol["controls"].as_array().unwrap().len(), 3);
}

/// A long horizon (N = 20, no obstacles, facing 110 degrees away from the goal): nine steps of
/// full-rate turning, and a speed row active on every step (forward speed at `vx_min`, then at
/// the maneuverability bound, then at `vx_max`; the lateral one at a bound). The solver's own
/// controls, rolled out, exceed `vx_max` at the last step by 1.3e-6 (round-off times 3.5 per
/// step), and until session 22 the plan was reported `numerical_error` so; the plan that tracks
/// the solver's states meets every row. Found by a random check of the spec's formats.
#[test]
fn a_long_horizon_plan_meets_its_rows_after_the_rollout() {
    let p = json!({"robot": {"com_height": 0.9824673648770591, "step_duration": 0.39946746870848376},
        "mpc": {"horizon": 20},
        "state": [0.7825077907826499, -0.6294165029188517, 0.911828011433665, 0.5041266413526976, 2.705223217168621],
        "stance": "right", "goal": [7.657031323247298, 7.655390676439093], "obstacles": []});
    let (code, out, err) = run(&["solve", "-"], Some(&p.to_string()));
    assert_eq!(code, 0, "{err}");
    let sol = check_solution(&p, &out);
    assert_eq!(sol["status"], "optimal", "max_violation {}", sol["max_violation"]);
}

#[test]
fn infeasible_problem_reports_least_violation_plan() {
    // Already inside an inflated obstacle and pushed towards it: the DCBF rows cannot all hold.
    let p = json!({
        "state": [0.0, 0.8, 0.0, 0.0, 0.0], "stance": "right", "goal": [10.0, 0.0],
        "obstacles": [{"circle": {"center": [0.35, 0.0], "radius": 0.3}}]
    });
    let (code, out, err) = run(&["solve", "-"], Some(&p.to_string()));
    assert_eq!(code, 0, "{err}");
    let sol = check_solution(&p, &out);
    assert_eq!(sol["status"], "infeasible");
    let v = sol["max_violation"].as_f64().unwrap();
    assert!(v > 1e-6);
    // the exit code is 0 (the answer is the plan and its status), and stderr says what was printed
    assert_eq!(
        err.lines().collect::<Vec<_>>(),
        [format!(
            "lipmpc: warning: -: no plan meets every constraint; printed the least-violating plan found, \
             and it breaks a constraint by {v:.2e}"
        )]
    );
}

/// A plan stopped by the iteration limit is printed with its status, and stderr says so, with
/// whether it meets every row (a script reading the exit code alone would otherwise take it for
/// an optimum).
#[test]
fn a_plan_short_of_optimal_says_so_on_stderr() {
    let p = json!({"mpc": {"horizon": 20}, "state": [0.0, 0.6, 0.0, 0.2, 0.0], "stance": "right", "goal": [3.0, 0.0]});
    let (code, out, err) = run(&["solve", "-", "--max-iter", "5"], Some(&p.to_string()));
    assert_eq!(code, 0, "{err}");
    let sol = check_solution(&p, &out);
    assert_eq!(sol["status"], "max_iterations");
    let meets = sol["max_violation"].as_f64().unwrap() <= 1e-6;
    let rows = if meets { "it meets every constraint".to_string() } else { format!("it breaks a constraint by {:.2e}", sol["max_violation"].as_f64().unwrap()) };
    assert_eq!(
        err.lines().collect::<Vec<_>>(),
        [format!("lipmpc: warning: -: the solver stopped before optimality (max_iterations); printed its best plan, and {rows}")]
    );
}

#[test]
fn bad_input_names_the_field() {
    let good = spec_example();
    let mut cases: Vec<(String, &str)> = Vec::new();
    let mut with = |f: &dyn Fn(&mut Value), field: &'static str| {
        let mut p = good.clone();
        f(&mut p);
        cases.push((p.to_string(), field));
    };
    with(&|p| p["mpc"]["vx"] = json!([0.9, 0.8]), "mpc.vx");
    with(&|p| p["mpc"]["horizon"] = json!(0), "mpc.horizon");
    with(&|p| p["mpc"]["horizon"] = json!(1.5), "mpc.horizon");
    with(&|p| p["stance"] = json!("both"), "stance");
    with(&|p| p["obstacles"][0]["circle"]["radius"] = json!(-0.5), "obstacles[0].circle.radius");
    with(&|p| p["obstacles"][1]["ellipse"]["semi_axes"] = json!([0.9]), "obstacles[1].ellipse.semi_axes");
    with(&|p| p["robot"]["com_height"] = json!(0.0), "robot.com_height");
    with(&|p| p["robot"]["gravity"] = json!("g"), "robot.gravity");
    with(&|p| p["state"] = json!([0.0, 0.45, 0.0, 0.2]), "state");
    with(&|p| p["state"][2] = json!(null), "state[2]");
    with(&|p| p["goal"] = json!("home"), "goal");
    with(&|p| p["state"][0] = json!(1e150), "state[0]");
    with(&|p| p["state"][1] = json!(1e8), "state[1]");
    with(&|p| p["obstacles"][0]["circle"]["center"] = json!([1e9, 0.0]), "obstacles[0]");
    with(&|p| { p.as_object_mut().unwrap().remove("goal"); }, "goal");
    with(&|p| p["mpc"]["gamma"] = json!(0.0), "mpc.gamma");
    with(&|p| p["mpc"]["safety_margin"] = json!(-1.0), "mpc.safety_margin");
    with(&|p| p["mpc"]["heading_cost"] = json!("yes"), "mpc.heading_cost");
    // a finite weight whose cost overflows at every point (the `solve_json` fuzz target)
    with(&|p| p["mpc"]["q"] = json!(1.01e308), "not finite at any point");
    cases.push(("{\"state\": [0, 0, 0, 0, NaN]}".to_string(), "JSON"));
    cases.push(("not json".to_string(), "JSON"));
    cases.push(("[1, 2]".to_string(), "object"));
    cases.push((r#"{"state": [0,0,0,0,1e999], "stance": "left", "goal": [1, 2]}"#.to_string(), "JSON"));
    for (text, field) in cases {
        let (code, out, err) = run(&["solve", "-"], Some(&text));
        assert_eq!(code, 2, "{text}: {err}");
        assert!(out.is_empty(), "stdout not empty for {text}");
        assert!(err.contains(field), "{text}: message {err:?} does not name {field}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let (code, out, err) = run(&["solve", "/nonexistent/problem.json"], None);
    assert_eq!(code, 2);
    assert!(out.is_empty() && err.contains("/nonexistent/problem.json"));
}

/// The in-step option of a problem file (beyond the spec, `mpc.in_step_samples`): from a state
/// of a closed-loop `lip-mpc` run past one obstacle, the spec's problem plans a step whose CoM arc
/// dips about 1 cm into the inflated circle between touchdowns; with two in-step rows the plan
/// stays out at 40 instants of every step, and still meets every row.
#[test]
fn in_step_rows_keep_the_planned_com_arc_out_of_the_margin() {
    let problem = |mpc: Value| {
        json!({
            "mpc": mpc,
            "state": [3.428606706649979, 0.3200222894678756, 2.064005483583735, 0.4520813827850678, 0.6805596318872178],
            "stance": "left",
            "goal": [6.0, 6.0],
            "obstacles": [{"circle": {"center": [3.0, 3.0], "radius": 0.6}}]
        })
    };
    let beta = 9.81f64.sqrt();
    let deepest = |sol: &Value| -> f64 {
        let (xs, us) = (sol["states"].as_array().unwrap(), sol["controls"].as_array().unwrap());
        let mut worst = f64::INFINITY;
        for (x, u) in xs.iter().zip(us) {
            let x: Vec<f64> = x.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
            let u: Vec<f64> = u.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
            for i in 1..40 {
                let t = 0.4 * i as f64 / 40.0;
                let (ch, sh) = ((beta * t).cosh(), (beta * t).sinh());
                let px = u[0] + (x[0] - u[0]) * ch + x[1] * sh / beta;
                let py = u[1] + (x[2] - u[1]) * ch + x[3] * sh / beta;
                worst = worst.min((px - 3.0).hypot(py - 3.0) - 1.0);
            }
        }
        worst
    };
    let solve = |mpc: Value| -> Value {
        let (code, out, err) = run(&["solve", "-"], Some(&problem(mpc).to_string()));
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let spec = solve(json!({}));
    assert_eq!(spec["status"], "optimal");
    assert!(deepest(&spec) < -0.005, "the spec's plan dips in: {}", deepest(&spec));
    for mpc in [json!({"in_step_samples": 2}), json!({"in_step_samples": 2, "soft_dcbf": 1e4})] {
        let s = solve(mpc.clone());
        assert_eq!(s["status"], "optimal", "{mpc}");
        assert!(s["max_violation"].as_f64().unwrap() <= 1e-6);
        assert!(deepest(&s) >= 0.0, "{mpc}: {} m into the margin", deepest(&s));
    }
}

/// `--solver ipopt` (a build with the `ipopt` feature): IPOPT's plan of the spec's example, read
/// and judged as ours is (the fields recomputed here from its controls), is the same optimum.
#[cfg(feature = "ipopt")]
#[test]
fn ipopt_reaches_our_optimum_of_the_spec_example() {
    let p = spec_example();
    let (code, out, err) = run(&["solve", "-", "--solver", "ipopt"], Some(&p.to_string()));
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
    let reference = check_solution(&p, &out);
    assert_eq!(reference["status"], "optimal");
    assert!(reference["iterations"].as_u64().unwrap() > 0);
    let (_, out, _) = run(&["solve", "-"], Some(&p.to_string()));
    let ours = check_solution(&p, &out);
    let (a, b) = (ours["objective"].as_f64().unwrap(), reference["objective"].as_f64().unwrap());
    assert!((a - b).abs() <= 1e-6 * b.abs(), "ours {a}, IPOPT {b}");
    let dist = ours["controls"]
        .as_array()
        .unwrap()
        .iter()
        .zip(reference["controls"].as_array().unwrap())
        .flat_map(|(u, v)| (0..3).map(move |i| (u[i].as_f64().unwrap() - v[i].as_f64().unwrap()).abs()))
        .fold(0.0, f64::max);
    assert!(dist < 1e-4, "controls differ by {dist}");
}

/// `--solver ipopt` in a build without IPOPT is an option value the build cannot use: exit 2,
/// nothing on stdout, and the feature to build with named.
#[cfg(not(feature = "ipopt"))]
#[test]
fn without_the_ipopt_feature_the_ipopt_solver_is_refused() {
    let (code, out, err) = run(&["solve", "-", "--solver", "ipopt"], Some(&spec_example().to_string()));
    assert_eq!(code, 2);
    assert!(out.is_empty());
    assert!(err.contains("--features ipopt"), "{err}");
}

/// An unknown solver name is clap's usage error (exit 2) and lists the two.
#[test]
fn an_unknown_solver_is_a_usage_error() {
    let (code, out, err) = run(&["solve", "-", "--solver", "osqp"], Some(&spec_example().to_string()));
    assert_eq!(code, 2);
    assert!(out.is_empty());
    assert!(err.contains("stageipm") && err.contains("ipopt"), "{err}");
}

/// An infeasible problem (`x_0` inside the inflated ellipse, walking out of it too slowly for
/// the DCBF): IPOPT detects infeasibility, and the point its restoration phase ends at (the
/// least L1 violation) is our elastic mode's least-violating plan.
#[cfg(feature = "ipopt")]
#[test]
fn ipopt_and_our_elastic_mode_find_the_same_least_violating_plan() {
    let p = json!({"robot": {"com_height": 1.1}, "mpc": {"horizon": 1, "gamma": 0.5},
        "state": [-0.77, 0.72, 0.38, 0.155, 0.047], "stance": "right", "goal": [9.4, 1.9],
        "obstacles": [{"ellipse": {"center": [-0.93, 0.05], "semi_axes": [0.9, 0.97], "angle": 2.38}}]});
    let solve = |args: &[&str]| {
        let (code, out, err) = run(args, Some(&p.to_string()));
        assert_eq!(code, 0, "{err}");
        check_solution(&p, &out)
    };
    let (ours, reference) = (solve(&["solve", "-"]), solve(&["solve", "-", "--solver", "ipopt"]));
    assert_eq!(ours["status"], "infeasible");
    assert_eq!(reference["status"], "infeasible");
    let v = |s: &Value| s["max_violation"].as_f64().unwrap();
    assert!(v(&ours) > 0.5);
    assert!((v(&ours) - v(&reference)).abs() < 1e-6, "ours {}, IPOPT {}", v(&ours), v(&reference));
    for i in 0..3 {
        let (a, b) = (ours["controls"][0][i].as_f64().unwrap(), reference["controls"][0][i].as_f64().unwrap());
        assert!((a - b).abs() < 1e-6, "u_0[{i}]: ours {a}, IPOPT {b}");
    }
}
