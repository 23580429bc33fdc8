//! Quick end-to-end checks: an LQ double integrator and the disk problem solve to `Optimal`;
//! `Info::work` counts, the report of the returned point, and the fused evaluations (each test
//! says what it checks).

mod common;
use common::*;
use stageipm::{Settings, Solver, Status};

#[test]
fn smoke() {
    let p = LqProblem::double_integrator(10);
    let mut s = Solver::new(&p, Settings { verbose: true, ..Settings::default() }).unwrap();
    let info = s.solve(&p);
    eprintln!("{info:?}");
    assert_eq!(info.status, Status::Optimal);
    let p = DiskProblem::new(16);
    let mut s = Solver::new(&p, Settings { verbose: true, ..Settings::default() }).unwrap();
    let info = s.solve(&p);
    eprintln!("{info:?}");
    for k in 0..=16 { eprintln!("{:?}", s.x(k)); }
    assert_eq!(info.status, Status::Optimal);
}

/// `Info::work` counts what each rule does per iteration: the monotone rule one
/// back-substitution per iteration and one per second-order correction (polishing off), the
/// predictor-corrector two or three per iteration. With `newton_at_floor` the last iterations,
/// at the barrier's floor, take one: on these problems the same iterations, and 9 of the ten
/// solves save one back-substitution. Every iteration evaluates at least one trial point.
#[test]
fn work_counts_follow_the_barrier_rule() {
    use stageipm::MuStrategy;
    let (mut saved, mut total) = (0, 0);
    for seed in 300..310u64 {
        let p = common::random::RandomProblem::new(seed, common::random::RandomOptions { horizon: 3 + seed as usize % 5, ..Default::default() });
        let base = Settings { polish: false, elastic_fallback: false, ..Settings::default() };
        let solve = |rule, at_floor| {
            let mut s = Solver::new(&p, Settings { mu_strategy: rule, newton_at_floor: at_floor, ..base.clone() }).unwrap();
            let info = s.solve(&p);
            assert_eq!(info.status, Status::Optimal, "seed {seed} {rule:?}: {info:?}");
            assert!(info.work.trial_points >= info.iterations, "seed {seed} {rule:?}: {info:?}");
            assert!(info.work.second_order_corrections <= info.iterations, "seed {seed} {rule:?}: {info:?}");
            (info, info.work.back_substitutions - info.work.second_order_corrections)
        };
        let (monotone, solves) = solve(MuStrategy::Monotone, false);
        assert_eq!(solves, monotone.iterations, "seed {seed}: {monotone:?}");
        let (pc, solves) = solve(MuStrategy::PredictorCorrector, false);
        assert!(solves >= 2 * pc.iterations && solves <= 3 * pc.iterations, "seed {seed}: {pc:?}");
        let (newton, solves_at_floor) = solve(MuStrategy::PredictorCorrector, true);
        assert_eq!(newton.iterations, pc.iterations, "seed {seed}: {pc:?} {newton:?}");
        assert!(solves_at_floor <= solves, "seed {seed}: {pc:?} {newton:?}");
        (saved, total) = (saved + solves - solves_at_floor, total + solves);
        assert!((newton.objective - pc.objective).abs() <= 1e-8 * (1.0 + pc.objective.abs()), "seed {seed}: {pc:?} {newton:?}");
    }
    // (a solve that converges before a full step at the floor saves nothing)
    assert!(saved >= 5, "{saved} of {total} back-substitutions saved");
}

/// The report is of the returned point: its objective, violation and complementarity agree with
/// an independent evaluation there, whether the solve polished (and evaluated again) or reused the
/// convergence test's numbers.
#[test]
fn the_report_is_of_the_returned_point() {
    use common::check::{hard_violation, kkt, objective, rows, Trajectory};
    for seed in 300..306u64 {
        let p = common::random::RandomProblem::new(seed, common::random::RandomOptions { horizon: 3 + seed as usize % 5, ..Default::default() });
        for polish in [false, true] {
            let mut s = Solver::new(&p, Settings { polish, ..Settings::default() }).unwrap();
            let info = s.solve(&p);
            assert_eq!(info.status, Status::Optimal, "seed {seed}: {info:?}");
            let t = Trajectory::of(&s);
            let f = objective(&p, &t);
            assert!((info.objective - f).abs() <= 1e-12 * (1.0 + f.abs()), "seed {seed}, polish {polish}: {} vs {f}", info.objective);
            // (the report counts the elastic rows' violation too)
            let soft = rows(&p, &t).iter().flatten().fold(0.0_f64, |v, g| v.max(*g));
            let v = hard_violation(&p, &t).max(soft);
            assert!((info.primal_infeasibility - v).abs() <= 1e-12, "seed {seed}, polish {polish}: {} vs {v}", info.primal_infeasibility);
            // (the independent stationarity leaves the bound multipliers out, the solver's has them)
            let e = kkt(&p, &s);
            assert!(info.dual_infeasibility <= 1e-6 && e.stationarity <= 1e-6, "seed {seed}, polish {polish}: {info:?} {e:?}");
            assert!((info.complementarity - e.complementarity).abs() <= 1e-9, "seed {seed}, polish {polish}: {info:?} {e:?}");
        }
    }
}

/// The solver's paths for a problem that offers the fused evaluations (its rows' Jacobian by
/// rows, alone and with the rows at the line search's first point; its cost with the gradient
/// there) and for one that offers only the plain ones are the same computation: on random
/// problems with elastic rows, bounds and either barrier rule, cold and then warm, bitwise the
/// same iterates, multipliers and counts.
#[test]
fn fused_evaluations_give_the_solves_of_the_plain_ones() {
    use stageipm::MuStrategy;
    for seed in 300..312u64 {
        let mut p = common::random::RandomProblem::new(seed, common::random::RandomOptions { horizon: 3 + seed as usize % 5, equal_dims: seed % 2 == 0, ..Default::default() });
        for rule in [MuStrategy::Monotone, MuStrategy::PredictorCorrector] {
            let settings = Settings { mu_strategy: rule, ..Settings::default() };
            let mut run = |fused: bool| {
                p.fused = fused;
                let mut s = Solver::new(&p, settings.clone()).unwrap();
                let cold = s.solve(&p);
                let warm = s.solve_warm(&p);
                let n = p.stages.len() - 1;
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                let point: Vec<_> = (0..=n).map(|k| (bits(s.x(k)), bits(s.u(k)), bits(s.lambda(k)), bits(s.pi(k)))).collect();
                (cold.status, cold.iterations, cold.work, cold.objective.to_bits(), warm.status, warm.iterations, warm.work, point)
            };
            let (plain, fused) = (run(false), run(true));
            assert!(plain == fused, "seed {seed} {rule:?}: plain {:?} {} {:?}, fused {:?} {} {:?}", plain.0, plain.1, plain.2, fused.0, fused.1, fused.2);
        }
    }
}
