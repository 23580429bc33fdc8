//! Far obstacles' rows left out (`MpcParams::prune_far_obstacles`): every row left out holds at
//! every plan within the speed limits, a row that can bind far away is kept, and the planner's
//! optimum is the one of the problem with every row.

use lipmpc::lip::{Lip, Stance, NU, NX};
use lipmpc::mpc::planner::cold_guess;
use lipmpc::mpc::problem::Row;
use lipmpc::mpc::{evaluate, MpcProblem, Planner};
use lipmpc::obstacle::Obstacle;
use lipmpc::params::{MpcParams, RobotParams};
use lipmpc::scenario::Scenario;
use proptest::prelude::*;
use stageipm::{Solver, StageProblem, Status};
use std::path::Path;

fn problem(mpc: &MpcParams, x: &[f64; NX], stance: Stance, goal: [f64; 2], obstacles: &[Obstacle], prune: bool) -> MpcProblem {
    let mpc = MpcParams { prune_far_obstacles: prune, ..*mpc };
    let mut p = MpcProblem::new(&RobotParams::default(), &mpc).unwrap();
    p.set(x, stance, goal, obstacles);
    p
}

/// Rows of the unpruned `full` problem at stage `k` that `pruned` leaves out, with their values
/// at `(x, u)`; `in_step` includes the in-step rows.
fn left_out(full: &MpcProblem, pruned: &MpcProblem, k: usize, x: &[f64], u: &[f64], in_step: bool) -> Vec<(Row, f64)> {
    let mut g = vec![0.0; full.dims(k).ng];
    full.constraints(k, x, u, &mut g);
    let kept = pruned.kept(k);
    (0..g.len())
        .map(|i| (full.row(k, i), g[i]))
        .filter(|(row, _)| match *row {
            Row::Dcbf(j) => !kept.contains(&j),
            Row::InStep { obstacle, .. } => in_step && !kept.contains(&obstacle),
            _ => false,
        })
        .collect()
}

fn obstacle() -> impl Strategy<Value = Obstacle> {
    prop_oneof![
        ((0.0..8.0f64, -3.2..3.2f64), 0.1..1.5f64)
            .prop_map(|((d, a), r)| Obstacle::Circle { center: [d * a.cos(), d * a.sin()], radius: r }),
        ((0.0..8.0f64, -3.2..3.2f64), (0.1..1.5f64, 0.1..1.5f64), -4.0..4.0f64).prop_map(|((d, a), (sa, sb), phi)| {
            Obstacle::Ellipse { center: [d * a.cos(), d * a.sin()], semi_axes: [sa, sb], angle: phi }
        }),
    ]
}

/// A speed at a limit half of the time, else inside.
fn speed(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![Just(lo), Just(hi), lo..hi]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Plans built to meet the velocity rows exactly (the local-frame speeds drawn within
    /// their limits, the feet placed to produce them), headed anywhere: every DCBF row the
    /// planner leaves out holds with room, and so does every in-step row when the plan also
    /// meets the reach rows.
    #[test]
    fn rows_left_out_hold_at_every_plan_within_the_speed_limits(
        (n, gamma, margin, samples) in (1usize..7, 0.02..1.0f64, 0.0..0.8f64, 0usize..3),
        v0 in (-1.0..1.0f64, -1.0..1.0f64),
        theta0 in -3.2..3.2f64,
        right in any::<bool>(),
        obstacles in prop::collection::vec(obstacle(), 1..6),
        plan in prop::collection::vec((-3.2..3.2f64, speed(0.4, 0.8), speed(0.15, 0.35)), 7),
    ) {
        let mpc = MpcParams { horizon: n, gamma, safety_margin: margin, in_step_samples: samples, ..MpcParams::default() };
        let x0 = [0.0, v0.0, 0.0, v0.1, theta0];
        let stance = if right { Stance::Right } else { Stance::Left };
        let goal = [20.0, 3.0];
        let full = problem(&mpc, &x0, stance, goal, &obstacles, false);
        let pruned = problem(&mpc, &x0, stance, goal, &obstacles, true);
        let lip = *full.lip();
        // velocity v_k of stage k = 1..n in the world frame, lateral sign by the foot of u_{k-1}
        let v: Vec<[f64; 2]> = (1..=n).map(|k| {
            let (theta, lon, lat) = plan[k - 1];
            let lat = if stance.at_step(k - 1) == Stance::Right { lat } else { -lat };
            [theta.cos() * lon - theta.sin() * lat, theta.sin() * lon + theta.cos() * lat]
        }).collect();
        let mut x = x0;
        for k in 0..n {
            // the foot that turns v_k into v_{k+1}: v+ = beta s (p - f) + c v
            let next = v[k];
            let theta_next = plan[k].0;
            let f = |p: f64, vk: f64, vn: f64| p + (lip.c * vk - vn) / (lip.beta * lip.s);
            let u: [f64; NU] = [f(x[0], x[1], next[0]), f(x[2], x[3], next[1]), theta_next - x[4]];
            let reach_ok = (x[0] - u[0]).hypot(x[2] - u[1]) <= mpc.leg_reach;
            for (row, g) in left_out(&full, &pruned, k, &x, &u, reach_ok) {
                prop_assert!(g < 0.0, "stage {k}: {row:?} left out but {g} at this plan");
            }
            x = lip.step(&x, &u);
            prop_assert!((x[1] - next[0]).abs() < 1e-9 && (x[3] - next[1]).abs() < 1e-9);
        }
    }
}

/// A DCBF row limits how fast `h` may fall per step, so with a small `gamma` it binds far from
/// its obstacle: here 4 m away, walking straight at it at full speed. The row is kept.
#[test]
fn a_far_row_that_can_bind_is_kept() {
    let mpc = MpcParams { gamma: 0.05, ..MpcParams::default() };
    let obstacles = [Obstacle::Circle { center: [4.8, 0.0], radius: 0.4 }];
    let x0 = [0.0, 0.8, 0.0, 0.0, 0.0];
    let p = problem(&mpc, &x0, Stance::Right, [10.0, 0.0], &obstacles, true);
    assert_eq!(p.kept(0), &[0]);
    // the step that keeps walking at 0.8 m/s violates it
    let lip = *p.lip();
    let f = x0[0] + (lip.c - 1.0) * 0.8 / (lip.beta * lip.s);
    let u = [f, 0.0, 0.0];
    let mut g = vec![0.0; p.dims(0).ng];
    p.constraints(0, &x0, &u, &mut g);
    let i = (0..g.len()).find(|&i| p.row(0, i) == Row::Dcbf(0)).unwrap();
    assert!(g[i] > 0.0, "the row binds: {}", g[i]);
    // with the paper's gamma = 0.3 the same obstacle is far enough to leave out on stage 0
    let p = problem(&MpcParams::default(), &x0, Stance::Right, [10.0, 0.0], &obstacles, true);
    assert!(p.kept(0).is_empty());
}

fn maps(suite: &str) -> Vec<Scenario> {
    Scenario::load_dir(&Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios")).join(suite)).unwrap()
}

/// Every map of both suites, at its start and at the states of a walk by the planner. Each
/// optimum of the planner's problem is one of the problem with every row: the rows left out
/// are slack there, and the full problem warm-started from it stays at it. Solved cold from the
/// same guess, the two problems mostly end at the same optimum too (their interior paths
/// differ, and on a nonconvex problem that can lead to another local optimum, as between two
/// solvers).
#[test]
fn leaving_rows_out_keeps_the_optimum() {
    let robot = RobotParams::default();
    let lip = Lip::new(&robot);
    let mpc = MpcParams::default();
    let (mut rows_full, mut rows_pruned, mut cases, mut both, mut same) = (0, 0, 0, 0, 0);
    let mut guess = Vec::new();
    for map in maps("paper20").into_iter().chain(maps("cluttered20")) {
        let mut planner = Planner::new(robot, mpc).unwrap();
        let mut x = [map.start.position[0], 0.0, map.start.position[1], 0.0, map.start.heading];
        let mut stance = Stance::Right;
        for step in 0..12 {
            let at = format!("{} step {step}", map.name);
            let full = problem(&mpc, &x, stance, map.goal, &map.obstacles, false);
            let pruned = problem(&mpc, &x, stance, map.goal, &map.obstacles, true);
            cold_guess(&lip, &x, stance, map.goal, &mpc, &mut guess);
            let plan_of = |s: &Solver| -> Vec<[f64; NU]> { (0..mpc.horizon).map(|k| s.u(k).try_into().unwrap()).collect() };
            let judge = |controls: &[[f64; NU]]| evaluate(&robot, &mpc, &x, stance, map.goal, &map.obstacles, controls);
            let cold = |p: &MpcProblem| {
                let mut s = Solver::new(p, Planner::default_settings()).unwrap();
                for (k, u) in guess.iter().enumerate() {
                    s.set_u(k, u);
                }
                let status = s.solve(p).status;
                (status, s)
            };
            let ((sf, solver_full), (sp, mut solver)) = (cold(&full), cold(&pruned));
            if sp == Status::Optimal {
                let e = judge(&plan_of(&solver));
                assert!(e.max_violation <= 1e-6, "{at}: {}", e.max_violation);
                for k in 0..mpc.horizon {
                    for (row, g) in left_out(&full, &pruned, k, solver.x(k), solver.u(k), true) {
                        assert!(g < 0.0, "{at}, stage {k}: {row:?} left out but {g}");
                    }
                }
                // the same solver, sized for every row, takes the full problem from here
                let info = solver.solve_warm(&full);
                assert_eq!(info.status, Status::Optimal, "{at}");
                let ef = judge(&plan_of(&solver));
                assert!((ef.objective - e.objective).abs() <= 1e-8 * (1.0 + e.objective.abs()), "{at}: {} vs {}", ef.objective, e.objective);
                if sf == Status::Optimal {
                    both += 1;
                    let cold_full = judge(&plan_of(&solver_full)).objective;
                    same += usize::from((cold_full - e.objective).abs() <= 1e-7 * (1.0 + e.objective.abs()));
                }
            }
            for k in 0..=mpc.horizon {
                rows_full += full.dims(k).ng;
                rows_pruned += pruned.dims(k).ng;
            }
            cases += 1;
            let plan = planner
                .plan(&lipmpc::mpc::PlanRequest { state: x, stance, goal: map.goal, obstacles: map.obstacles.clone() })
                .unwrap();
            x = lip.step(&x, &plan.controls[0]);
            stance = stance.other();
        }
    }
    eprintln!("{cases} problems: {rows_pruned} rows of {rows_full}; both optimal {both}, at the same optimum {same}");
    // not a vacuous check: the maps' far obstacles are left out
    assert!(rows_pruned * 10 < rows_full * 9, "{rows_pruned} of {rows_full} rows kept");
    assert!(both * 10 >= cases * 9 && same * 100 >= both * 98, "{both} of {cases} both optimal, {same} at the same optimum");
}
