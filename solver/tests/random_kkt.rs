//! Property tests on random stage-wise NLPs: well-posed ones are solved to KKT points that
//! satisfy every row (checked independently from `x`, `u` and the reported multipliers);
//! infeasible ones are reported `Infeasible`, quickly, at the least-violation point (the
//! same point IPOPT finds for the all-elastic formulation).

#![allow(clippy::needless_range_loop)]

mod common;

use common::check::{penalised_objective, hard_violation, CostScaled, ipopt_solve, kkt, l1_row_violation, rows, Trajectory};
use stageipm_ipopt::AllElastic;
use common::random::{RandomOptions, RandomProblem};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use stageipm::{LineSearch, MuStrategy, RowKind, Settings, Solver, StageProblem, Status};
use stageipm_ipopt::IpoptStatus;

fn config(cases: u32) -> ProptestConfig {
    // fixed seed: the same cases on every run (reproducible, no regression files)
    ProptestConfig { cases, failure_persistence: None, rng_seed: RngSeed::Fixed(0x5eed), ..ProptestConfig::default() }
}

proptest! {
    #![proptest_config(config(96))]

    #[test]
    fn well_posed_problems_reach_a_kkt_point(
        seed in any::<u64>(),
        horizon in 1usize..10,
        max_nx in 1usize..5,
        max_nu in 1usize..4,
        max_ng in 0usize..4,
        soft in 0.0f64..0.6,
        bounds in 0.0f64..0.6,
        nonlinearity in 0.0f64..0.5,
        filter in any::<bool>(),
        predictor_corrector in any::<bool>(),
    ) {
        let o = RandomOptions { horizon, max_nx, max_nu, max_ng, soft, bounds, nonlinearity, pull: 3.0, equal_dims: false };
        let p = RandomProblem::new(seed, o);
        let line_search = if filter { LineSearch::Filter } else { LineSearch::Merit };
        let mu_strategy = if predictor_corrector { MuStrategy::PredictorCorrector } else { MuStrategy::Monotone };
        let mut s = Solver::new(&p, Settings { line_search, mu_strategy, ..Settings::default() }).unwrap();
        let info = s.solve(&p);
        prop_assert_eq!(info.status, Status::Optimal, "{:?}", info);
        prop_assert!(!info.elastic);
        let e = kkt(&p, &s);
        prop_assert!(e.primal <= 1e-7, "rows/dynamics/bounds violated: {:?}", e);
        prop_assert!(e.stationarity <= 1e-5, "{:?}", e);
        prop_assert!(e.dual <= 1e-8, "{:?}", e);
        prop_assert!(e.complementarity <= 1e-5, "{:?}", e);
        // the reported statistics agree with the independent evaluation
        let t = Trajectory::of(&s);
        let obj = common::check::objective(&p, &t);
        prop_assert!((info.objective - obj).abs() <= 1e-9 * (1.0 + obj.abs()));
        // Info counts the soft rows' violation `max(0, g)` too
        let g = rows(&p, &t);
        let soft_violation = (0..=p.horizon())
            .flat_map(|k| g[k].iter().enumerate().map(move |(i, v)| (k, i, *v)))
            .filter(|&(k, i, _)| p.row_kind(k, i) != RowKind::Hard)
            .map(|(_, _, v)| v.max(0.0))
            .fold(0.0, f64::max);
        let expected = hard_violation(&p, &t).max(soft_violation);
        prop_assert!((info.primal_infeasibility - expected).abs() <= 1e-9, "{} vs {}", info.primal_infeasibility, expected);
        prop_assert!(info.iterations < 60, "{} iterations", info.iterations);
    }

    /// The adaptive barrier strategy reaches the same kind of point.
    #[test]
    fn adaptive_barrier_reaches_a_kkt_point(
        seed in any::<u64>(),
        horizon in 1usize..10,
        soft in 0.0f64..0.6,
        bounds in 0.0f64..0.6,
        nonlinearity in 0.0f64..0.5,
    ) {
        let o = RandomOptions { horizon, soft, bounds, nonlinearity, ..RandomOptions::default() };
        let p = RandomProblem::new(seed, o);
        let mut s = Solver::new(&p, Settings { mu_strategy: MuStrategy::Adaptive, ..Settings::default() }).unwrap();
        let info = s.solve(&p);
        prop_assert_eq!(info.status, Status::Optimal, "{:?}", info);
        let e = kkt(&p, &s);
        prop_assert!(e.primal <= 1e-7 && e.stationarity <= 1e-5 && e.dual <= 1e-8 && e.complementarity <= 1e-5, "{:?}", e);
        prop_assert!(info.iterations < 60, "{} iterations", info.iterations);
    }

    /// Warm start after a small change of `x_0`: the same optimum as a cold start.
    #[test]
    fn warm_start_after_a_perturbed_initial_state_is_correct(
        seed in any::<u64>(),
        horizon in 1usize..10,
        soft in 0.0f64..0.6,
        bounds in 0.0f64..0.6,
        nonlinearity in 0.0f64..0.3,
        shift in any::<bool>(),
    ) {
        let o = RandomOptions { horizon, soft, bounds, nonlinearity, ..RandomOptions::default() };
        let mut p = RandomProblem::new(seed, o);
        let mut s = Solver::new(&p, Settings::default()).unwrap();
        prop_assert_eq!(s.solve(&p).status, Status::Optimal);
        for v in p.x0.iter_mut() {
            *v += 0.05;
        }
        if shift {
            s.shift();
        }
        let info = s.solve_warm(&p);
        prop_assert_eq!(info.status, Status::Optimal, "{:?}", info);
        let e = kkt(&p, &s);
        prop_assert!(e.primal <= 1e-7 && e.stationarity <= 1e-5 && e.dual <= 1e-8 && e.complementarity <= 1e-5, "{:?}", e);
        let mut c = Solver::new(&p, Settings::default()).unwrap();
        prop_assert_eq!(c.solve(&p).status, Status::Optimal);
        let (tw, tc) = (Trajectory::of(&s), Trajectory::of(&c));
        let (fw, fc) = (penalised_objective(&p, &tw), penalised_objective(&p, &tc));
        prop_assert!((fw - fc).abs() <= 1e-6 * (1.0 + fc.abs()), "objective warm {} vs cold {}", fw, fc);
        // both stop at tol 1e-6; soft-row kinks leave flat directions (seen 1.4e-4 apart)
        let d = tw.distance(&tc);
        prop_assert!(d < 1e-3, "warm and cold solutions {} apart", d);
    }

    #[test]
    fn infeasible_problems_are_reported_at_the_least_violation_point(
        seed in any::<u64>(),
        horizon in 1usize..8,
        max_nx in 1usize..4,
        max_ng in 0usize..3,
        nonlinearity in 0.0f64..0.3,
        stage_pick in 0usize..100,
        filter in any::<bool>(),
    ) {
        let line_search = if filter { LineSearch::Filter } else { LineSearch::Merit };
        infeasible_case(seed, horizon, max_nx, max_ng, nonlinearity, stage_pick, Settings { line_search, ..Settings::default() }, 1e-2, 1e-4)?;
    }

    /// At a tight tolerance the least-violation point is IPOPT's to 1e-4.
    #[test]
    fn infeasible_problems_tight_tolerance(
        seed in any::<u64>(),
        horizon in 1usize..8,
        max_nx in 1usize..4,
        max_ng in 0usize..3,
        nonlinearity in 0.0f64..0.3,
        stage_pick in 0usize..100,
    ) {
        infeasible_case(seed, horizon, max_nx, max_ng, nonlinearity, stage_pick, Settings { tol: 1e-9, ..Settings::default() }, 1e-4, 1e-7)?;
    }
}

#[allow(clippy::too_many_arguments)]
fn infeasible_case(
    seed: u64,
    horizon: usize,
    max_nx: usize,
    max_ng: usize,
    nonlinearity: f64,
    stage_pick: usize,
    settings: Settings,
    max_distance: f64,
    cost_rel: f64,
) -> Result<(), TestCaseError> {
    let o = RandomOptions { horizon, max_nx, max_nu: 2, max_ng, soft: 0.0, bounds: 0.0, nonlinearity, pull: 1.0, equal_dims: false };
    let mut p = RandomProblem::new(seed, o);
    let k = stage_pick % (horizon + 1);
    p.make_infeasible(k, seed ^ 0xabcdef);
    let w = settings.elastic_penalty;
    let mut s = Solver::new(&p, settings).unwrap();
    let info = s.solve(&p);
    prop_assert_eq!(info.status, Status::Infeasible, "{:?}", info);
    prop_assert!(info.elastic);
    prop_assert!(info.iterations < 60, "{} iterations", info.iterations);
    let ours = Trajectory::of(&s);
    // dynamics hold; the contradictory pair is violated by at least 2 in total
    prop_assert!(hard_violation(&p, &ours) >= 1.0 - 1e-9);
    let g = rows(&p, &ours);
    let ng = p.dims(k).ng;
    prop_assert!(g[k][ng - 2].max(0.0) + g[k][ng - 1].max(0.0) >= 2.0 - 1e-9);
    prop_assert!((info.primal_infeasibility - hard_violation(&p, &ours)).abs() <= 1e-8);
    // the same point as IPOPT on the all-elastic problem, and no more violation
    let q = AllElastic { inner: &p, l1: w };
    let r = ipopt_solve(&q);
    prop_assert_eq!(r.status, IpoptStatus::SolveSucceeded);
    let theirs = Trajectory::of_ipopt(&r);
    let (vo, vi) = (l1_row_violation(&p, &ours), l1_row_violation(&p, &theirs));
    prop_assert!(vo <= vi + 1e-6, "violation ours {} vs IPOPT {}", vo, vi);
    let d = ours.distance(&theirs);
    let (fo, fi) = (common::check::objective(&p, &ours), common::check::objective(&p, &theirs));
    // the elastic multipliers are ~1e4, so at the default tolerance the scaled dual
    // tolerance leaves the point less exact than IPOPT's at tol 1e-10 (seen: 1.5e-3 apart, cost 2e-5 higher)
    prop_assert!(fo <= fi + cost_rel * (1.0 + fi.abs()), "cost at the least-violation point: ours {} vs IPOPT {}", fo, fi);
    prop_assert!(d < max_distance, "least-violation points {} apart (violation {} vs {})", d, vo, vi);
    Ok(())
}

/// Found by the property above: the elastic phase started from a stalled hard-phase
/// iterate made tiny steps, its own local-infeasibility test fired after 8 of them, and the
/// solve returned `Infeasible` at a point with violation 2.074 (least: 2) and dual error 267.
#[test]
fn elastic_phase_from_a_stalled_iterate_reaches_the_least_violation_point() {
    infeasible_case(14982963155655459275, 6, 2, 2, 0.21591471636447535, 6, Settings::default(), 1e-2, 1e-4).unwrap();
}

/// The filter line search does not care about the objective's scale (the merit search does:
/// see `open_bugs.rs`): the same optimum with the objective scaled by 1e-4 and 1e4.
#[test]
fn filter_line_search_is_insensitive_to_the_objective_scale() {
    for seed in 0..20 {
        let p = RandomProblem::new(seed, RandomOptions::default());
        let settings = Settings { line_search: LineSearch::Filter, tol: 1e-9, ..Settings::default() };
        let mut s = Solver::new(&p, settings.clone()).unwrap();
        assert_eq!(s.solve(&p).status, Status::Optimal);
        let reference = Trajectory::of(&s);
        for c in [1e-4, 1e4] {
            let q = CostScaled { inner: p.clone(), c };
            let mut s = Solver::new(&q, settings.clone()).unwrap();
            let info = s.solve(&q);
            assert_eq!(info.status, Status::Optimal, "seed {seed}, scale {c}: {info:?}");
            let e = kkt(&q, &s);
            assert!(e.primal <= 1e-7, "seed {seed}, scale {c}: {e:?}");
            let d = Trajectory::of(&s).distance(&reference);
            assert!(d < 1e-4, "seed {seed}, scale {c}: {d} from the unscaled optimum");
        }
    }
}
