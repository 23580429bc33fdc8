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
