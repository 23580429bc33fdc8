//! Warm starts from the previous primal-dual solution, shifted one stage for a receding
//! horizon, must reach the same optimum as a cold start in fewer iterations.

#![allow(clippy::needless_range_loop)]

mod common;

use common::check::Trajectory;
use common::{DiskProblem, LqProblem};
use stageipm::{LineSearch, Settings, Solver, StageProblem, Status};

/// Cold solve of `p` with a fresh solver: (iterations, trajectory).
fn cold<P: StageProblem>(p: &P, settings: &Settings) -> (usize, Trajectory) {
    let mut s = Solver::new(p, settings.clone()).unwrap();
    let info = s.solve(p);
    assert_eq!(info.status, Status::Optimal, "cold: {info:?}");
    (info.iterations, Trajectory::of(&s))
}

/// Receding horizon: apply the first control, shift, warm-solve the problem from the new
/// state; compare with cold solves of the same problems. Returns total (warm, cold).
fn receding<P: StageProblem>(
    p: &mut P,
    steps: usize,
    settings: &Settings,
    set_x0: impl Fn(&mut P, &[f64]),
) -> (usize, usize) {
    let mut s = Solver::new(&*p, settings.clone()).unwrap();
    let info = s.solve(&*p);
    assert_eq!(info.status, Status::Optimal);
    let (mut warm_total, mut cold_total) = (0, 0);
    for step in 0..steps {
        let x1 = s.x(1).to_vec();
        set_x0(p, &x1);
        s.shift();
        let info = s.solve_warm(&*p);
        assert_eq!(info.status, Status::Optimal, "step {step}: {info:?}");
        let (ci, ct) = cold(&*p, settings);
        let d = Trajectory::of(&s).distance(&ct);
        assert!(d < 1e-4, "step {step}: warm and cold optima {d} apart");
        eprintln!("step {step}: warm {} vs cold {ci} iterations", info.iterations);
        warm_total += info.iterations;
        cold_total += ci;
    }
    (warm_total, cold_total)
}

#[test]
fn receding_horizon_disk_problem_warm_start_saves_iterations() {
    for line_search in [LineSearch::Merit, LineSearch::Filter] {
        let mut p = DiskProblem::new(16);
        let settings = Settings { line_search, ..Settings::default() };
        let (warm, cold) = receding(&mut p, 8, &settings, |p, x| p.x0 = [x[0], x[1]]);
        eprintln!("disk ({line_search:?}): warm {warm} vs cold {cold} iterations over 8 steps");
        assert!(warm * 10 <= cold * 7, "{line_search:?}: warm {warm} vs cold {cold}: less than 30% saved");
    }
}

#[test]
fn lq_tracking_with_rows_warm_start_saves_iterations() {
    let mut p = LqProblem::double_integrator(25);
    p.x0 = vec![2.0, 0.0];
    // velocity floor -v <= 0.4 and |u| <= 1 as rows, tracking the origin
    p.ng = 2;
    p.c = vec![0.0, 0.0, -1.0, 0.0, 0.0, 1.0];
    p.d = vec![0.4, 1.0];
    p.ulb = vec![-1.0];
    p.uub = vec![1.0];
    for line_search in [LineSearch::Merit, LineSearch::Filter] {
        let mut p = p.clone();
        let settings = Settings { line_search, ..Settings::default() };
        let (warm, cold) = receding(&mut p, 10, &settings, |p, x| p.x0 = x.to_vec());
        eprintln!("lq ({line_search:?}): warm {warm} vs cold {cold} iterations over 10 steps");
        assert!(warm * 10 <= cold * 7, "{line_search:?}: warm {warm} vs cold {cold}: less than 30% saved");
    }
}

#[test]
fn warm_start_at_the_solution_converges_at_once() {
    let p = DiskProblem::new(16);
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    let cold = s.solve(&p);
    let before = Trajectory::of(&s);
    let info = s.solve_warm(&p);
    assert_eq!(info.status, Status::Optimal);
    assert!(info.iterations * 3 <= cold.iterations, "warm {} vs cold {}", info.iterations, cold.iterations);
    assert!(Trajectory::of(&s).distance(&before) < 1e-5);
}

/// Re-solving the problem whose solution is stored (a planner's cycle from the state its last
/// plan started at) returns that solution as it is, with no iteration: the convergence test
/// holds there before the warm start pushes the slacks off the boundary. With
/// `accept_converged_start` off, the push moves the point and the solve takes its iterations
/// back to it.
#[test]
fn a_warm_start_at_its_own_solution_returns_it_without_an_iteration() {
    use common::random::{RandomOptions, RandomProblem};
    let disk = DiskProblem::new(16);
    let random: Vec<RandomProblem> = (0..6u64)
        .map(|seed| RandomProblem::new(seed, RandomOptions { horizon: 6, max_nx: 4, max_nu: 3, max_ng: 3, ..RandomOptions::default() }))
        .collect();
    let mut problems: Vec<(String, &dyn StageProblem)> = vec![("disk".into(), &disk)];
    problems.extend(random.iter().enumerate().map(|(i, p)| (format!("random {i}"), p as &dyn StageProblem)));
    let mut checked = 0;
    for (name, p) in problems {
        for polish in [false, true] {
            let settings = Settings { polish, ..Settings::default() };
            let mut s = Solver::new(p, settings.clone()).unwrap();
            if s.solve(p).status != Status::Optimal {
                continue;
            }
            checked += 1;
            let before = Trajectory::of(&s);
            let mut off = s.clone();
            off.settings_mut().accept_converged_start = false;
            let (on, pushed) = (s.solve_warm(p), off.solve_warm(p));
            assert_eq!((on.status, on.iterations), (Status::Optimal, 0), "{name}, polish {polish}: {on:?}");
            assert!(pushed.iterations > 0, "{name}, polish {polish}: the pushed start converged at once: no test");
            // (the same optimum, to the default `tol` of 1e-6)
            assert!(Trajectory::of(&off).distance(&before) < 1e-4, "{name}: {pushed:?} {}", Trajectory::of(&off).distance(&before));
            // nothing moved, polished or not (the last solve's polish was tried here): the
            // stored point itself
            assert_eq!(Trajectory::of(&s).distance(&before), 0.0, "{name}, polish {polish}");
            assert_eq!(on.work.back_substitutions, 0, "{name}, polish {polish}: {on:?}");
        }
    }
    assert!(checked >= 8, "{checked} optimal solves");
}

/// A random problem made infeasible, and a solver at its least-violation point (the elastic
/// fallback's, status `infeasible`).
fn solved_infeasible(seed: u64) -> (common::random::RandomProblem, Solver) {
    use common::random::{RandomOptions, RandomProblem};
    let mut p = RandomProblem::new(seed, RandomOptions { horizon: 6, max_nx: 4, max_nu: 3, max_ng: 3, ..RandomOptions::default() });
    p.make_infeasible(3, 11 + seed);
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    let first = s.solve(&p);
    assert_eq!(first.status, Status::Infeasible, "seed {seed}: {first:?}");
    (p, s)
}

/// A stored least-violation point (an elastic solve's: its rows' elastic parts absorb the
/// violation) is no solution of the hard problem: the re-solve is not cut short to `optimal`.
#[test]
fn a_stored_least_violation_point_is_not_taken_for_an_optimum() {
    for seed in [7u64, 8, 9] {
        let (p, mut s) = solved_infeasible(seed);
        let again = s.solve_warm(&p);
        assert_eq!(again.status, Status::Infeasible, "seed {seed}: {again:?}");
        assert!(again.iterations > 0 && again.primal_infeasibility > 1e-6, "seed {seed}: {again:?}");
    }
}

/// The same on the all-elastic problem (`elastic_start`, the warm start after an infeasible
/// solve): a stored least-violation point that solves it is classified again as `infeasible`,
/// with no iteration; the setting off, the elastic phase takes its iterations back to it.
#[test]
fn an_elastic_warm_start_at_its_least_violation_point_returns_it() {
    for seed in [7u64, 8, 9] {
        let (p, mut s) = solved_infeasible(seed);
        s.settings_mut().elastic_start = true;
        // the first elastic warm start ends at the elastic problem's own optimum
        let first = s.solve_warm(&p);
        assert_eq!(first.status, Status::Infeasible, "seed {seed}: {first:?}");
        let before = Trajectory::of(&s);
        let mut off = s.clone();
        off.settings_mut().accept_converged_start = false;
        let (on, pushed) = (s.solve_warm(&p), off.solve_warm(&p));
        assert_eq!((on.status, on.iterations, on.elastic), (Status::Infeasible, 0, true), "seed {seed}: {on:?}");
        assert_eq!(Trajectory::of(&s).distance(&before), 0.0, "seed {seed}");
        assert_eq!(on.primal_infeasibility.to_bits(), first.primal_infeasibility.to_bits(), "seed {seed}");
        assert_eq!(pushed.status, Status::Infeasible, "seed {seed}: {pushed:?}");
        assert!(pushed.iterations > 0, "seed {seed}: the pushed start converged at once: no test");
        assert!(Trajectory::of(&off).distance(&before) < 1e-4, "seed {seed}");
    }
}

/// With a moved `x_0` the stored point is not tested (a dynamics defect is above
/// `tol_primal`); with a moved goal it is, and fails. Either way the solve is bit for bit the
/// one without the test (the derivatives the test evaluated are the first iteration's).
#[test]
fn a_warm_start_on_a_changed_problem_is_solved_as_without_the_test() {
    let moves: [fn(&mut DiskProblem); 2] = [|p| p.x0 = [p.x0[0] + 1e-3, p.x0[1] - 2e-3], |p| p.goal[1] += 1e-2];
    for (i, change) in moves.into_iter().enumerate() {
        let mut p = DiskProblem::new(16);
        let mut s = Solver::new(&p, Settings::default()).unwrap();
        assert_eq!(s.solve(&p).status, Status::Optimal);
        let mut off = s.clone();
        off.settings_mut().accept_converged_start = false;
        change(&mut p);
        let (a, b) = (s.solve_warm(&p), off.solve_warm(&p));
        assert_eq!(a.status, Status::Optimal, "change {i}");
        assert!(a.iterations > 0, "change {i}");
        assert_eq!((a.iterations, a.objective.to_bits()), (b.iterations, b.objective.to_bits()), "change {i}: {a:?} vs {b:?}");
        assert_eq!(Trajectory::of(&s).distance(&Trajectory::of(&off)), 0.0, "change {i}");
    }
}

#[test]
fn solve_warm_without_a_previous_solve_is_a_cold_start() {
    let p = DiskProblem::new(16);
    let mut a = Solver::new(&p, Settings::default()).unwrap();
    let mut b = Solver::new(&p, Settings::default()).unwrap();
    let (ia, ib) = (a.solve_warm(&p), b.solve(&p));
    assert_eq!(ia.status, Status::Optimal);
    assert_eq!(ia.iterations, ib.iterations);
    assert_eq!(Trajectory::of(&a).distance(&Trajectory::of(&b)), 0.0);
}

#[test]
fn shift_moves_every_stage_one_earlier() {
    let p = DiskProblem::new(6);
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    s.solve(&p);
    let before = Trajectory::of(&s);
    let pi: Vec<Vec<f64>> = (0..=6).map(|k| s.pi(k).to_vec()).collect();
    let lam: Vec<Vec<f64>> = (0..=6).map(|k| s.lambda(k).to_vec()).collect();
    s.shift();
    for k in 0..6 {
        assert_eq!(s.x(k), &before.x[k + 1][..]);
        assert_eq!(s.lambda(k), &lam[k + 1][..]);
        if k >= 1 {
            assert_eq!(s.pi(k), &pi[k + 1][..]);
        }
        if k < 5 {
            assert_eq!(s.u(k), &before.u[k + 1][..]);
        }
    }
    // the last control is repeated, the last stage kept
    assert_eq!(s.u(5), &before.u[5][..]);
    assert_eq!(s.x(6), &before.x[6][..]);
}

/// `shift` moves states and controls between stages whose rows differ (as the LIP-MPC's first
/// stage, which has no velocity rows): before, such a stage kept its old control, and the
/// shifted N = 50 LIP-MPC start took more iterations than a cold one.
#[test]
fn shift_moves_the_control_into_a_first_stage_with_other_rows() {
    use common::random::{RandomOptions, RandomProblem};
    let mut checked = 0;
    for seed in 0..200 {
        let p = RandomProblem::new(seed, RandomOptions { horizon: 4, max_ng: 3, ..RandomOptions::default() });
        let (d0, d1, d2) = (p.dims(0), p.dims(1), p.dims(2));
        if d0.nx != d1.nx || d0.nu != d1.nu || d0.ng == d1.ng || d1.nx != d2.nx {
            continue;
        }
        let mut s = Solver::new(&p, Settings::default()).unwrap();
        s.solve(&p);
        let (u1, x2) = (s.u(1).to_vec(), s.x(2).to_vec());
        s.shift();
        assert_eq!(s.u(0), &u1[..], "seed {seed}");
        assert_eq!(s.x(1), &x2[..], "seed {seed}");
        checked += 1;
    }
    assert!(checked >= 3, "only {checked} problems with a first stage of other rows");
}

/// A warm start keeps each stored slack that still describes its row and sets the others from
/// the row (`warm_slack_ratio`): after the primal guess moved (as a caller's new roll-out moves
/// it), a row that holds at the guess but whose value `-g` differs from its stored slack by more
/// than the factor starts at `max(-g, floor)`; every other slack (violated rows' too), and with
/// `INFINITY` every slack, is the stored one (at least `floor`).
#[test]
fn a_warm_start_sets_only_the_stale_slacks_from_their_rows() {
    let p = DiskProblem::new(16);
    let (mut stale, mut kept, mut violated) = (0, 0, 0);
    for ratio in [2.0, f64::INFINITY] {
        let mut s = Solver::new(&p, Settings { warm_slack_ratio: ratio, ..Settings::default() }).unwrap();
        assert_eq!(s.solve(&p).status, Status::Optimal);
        // the path moved sideways, by more on later stages and to alternate sides: some rows
        // now violated, some looser, some about as before
        for k in 1..=16 {
            let x = s.x(k).to_vec();
            let side = if k % 2 == 0 { 0.04 } else { -0.04 };
            s.set_x(k, &[x[0], x[1] + side * k as f64]);
        }
        let stored: Vec<f64> = (0..=16).map(|k| s.slack(k)[0]).collect();
        let set = s.settings().clone();
        let floor = set.bound_push.min(1e-3).max(set.mu_init_warm);
        s.settings_mut().max_iter = 0; // the starting point itself
        assert_eq!(s.solve_warm(&p).status, Status::MaxIterations);
        for k in 1..=16 {
            let mut g = [0.0];
            p.constraints(k, s.x(k), s.u(k), &mut g);
            let v = -g[0];
            let is_stale = v > 0.0 && (stored[k] - v).abs() > 0.5 * stored[k].max(v).max(set.bound_push);
            let expected = if ratio.is_finite() && is_stale { v.max(floor) } else { stored[k].max(floor) };
            assert_eq!(s.slack(k)[0], expected, "ratio {ratio}, stage {k}: g {}, stored {}", g[0], stored[k]);
            if ratio.is_finite() {
                match (is_stale, v > 0.0) {
                    (true, _) => stale += 1,
                    (false, true) => kept += 1,
                    (false, false) => violated += 1,
                }
            }
        }
    }
    assert!(stale >= 2 && kept >= 3 && violated >= 1, "{stale} stale, {kept} kept, {violated} violated rows: the test moves too much or too little");
}

/// A saved iterate brings back the whole primal-dual point: after a solve from another start
/// (which ends elsewhere, with other multipliers), restoring the saved one makes the next warm
/// start run exactly as it would have right after the saved solve. An iterate saved before any
/// solve holds no point (the warm start is then cold), and one of another shape is refused.
#[test]
fn a_restored_iterate_warm_starts_as_the_saved_solve_would() {
    let mut p = DiskProblem::new(12);
    let settings = Settings::default();
    let mut s = Solver::new(&p, settings.clone()).unwrap();
    let mut saved = s.new_iterate();
    s.save_iterate(&mut saved).unwrap();
    assert!(!saved.is_valid(), "no solve yet: no point");
    assert_eq!(s.solve(&p).status, Status::Optimal);
    s.save_iterate(&mut saved).unwrap();
    assert!(saved.is_valid());
    let mut direct = s.clone();
    // another start: below the disk instead of above it (its own multipliers, another optimum)
    for k in 0..12 {
        s.set_u(k, &[1.0, -1.0]);
    }
    assert_eq!(s.solve(&p).status, Status::Optimal);
    let elsewhere = Trajectory::of(&s);
    s.restore_iterate(&saved).unwrap();
    // the next problem: the same from a moved start
    p.x0 = [0.05, -0.02];
    let (a, b) = (direct.solve_warm(&p), s.solve_warm(&p));
    assert_eq!(a.status, Status::Optimal);
    assert_eq!((a.iterations, a.objective.to_bits()), (b.iterations, b.objective.to_bits()), "{a:?} vs {b:?}");
    assert_eq!(Trajectory::of(&s).distance(&Trajectory::of(&direct)), 0.0);
    assert!(Trajectory::of(&s).distance(&elsewhere) > 1e-3, "the other start reached the same point: no test");
    // restoring an empty iterate makes the next warm start a cold one
    let empty = s.new_iterate();
    s.restore_iterate(&empty).unwrap();
    let mut fresh = Solver::new(&p, settings.clone()).unwrap();
    let (c, d) = (s.solve_warm(&p), fresh.solve(&p));
    assert_eq!((c.iterations, c.objective.to_bits()), (d.iterations, d.objective.to_bits()));
    // another shape is an error, not a panic
    let other = Solver::new(&DiskProblem::new(5), settings).unwrap();
    let mut small = other.new_iterate();
    assert!(s.save_iterate(&mut small).is_err());
    assert!(s.restore_iterate(&small).is_err());
}

/// The same on random problems with bound rows and elastic rows (their layouts and `t, zeta`
/// come back too), one of them infeasible (its least-violation point): after a cold solve from
/// another start, the restored point warm-starts bit for bit as the saved one.
#[test]
fn a_restored_iterate_of_random_problems_warm_starts_as_the_saved_solve_would() {
    use common::random::{RandomOptions, RandomProblem};
    for seed in 0..8u64 {
        let mut p = RandomProblem::new(seed, RandomOptions { horizon: 6, max_nx: 4, max_nu: 3, max_ng: 3, ..RandomOptions::default() });
        if seed == 7 {
            p.make_infeasible(3, 11);
        }
        let mut s = Solver::new(&p, Settings::default()).unwrap();
        let first = s.solve(&p);
        let mut saved = s.new_iterate();
        s.save_iterate(&mut saved).unwrap();
        let mut direct = s.clone();
        for k in 0..p.horizon() {
            let nu = s.u(k).len();
            s.set_u(k, &vec![0.7; nu]);
        }
        s.solve(&p);
        s.restore_iterate(&saved).unwrap();
        let (a, b) = (direct.solve_warm(&p), s.solve_warm(&p));
        assert_eq!((a.status, a.iterations, a.objective.to_bits()), (b.status, b.iterations, b.objective.to_bits()), "seed {seed} (first {first:?}): {a:?} vs {b:?}");
        assert_eq!(Trajectory::of(&s).distance(&Trajectory::of(&direct)), 0.0, "seed {seed}");
    }
}
