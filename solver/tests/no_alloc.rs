//! `solve` and `solve_warm` never touch the heap: a counting global allocator, armed only on
//! the solving thread and only around the calls, on problems whose evaluations do not
//! allocate (the random generator's problems and the disk problem).

#![allow(clippy::needless_range_loop)]

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use common::random::{RandomOptions, RandomProblem};
use common::DiskProblem;
use stageipm::{Settings, Solver, StageProblem, Status};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations made by `f` on this thread.
fn count<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    ARMED.with(|a| a.set(true));
    let r = f();
    ARMED.with(|a| a.set(false));
    (ALLOCATIONS.load(Ordering::SeqCst) - before, r)
}

fn check<P: StageProblem>(name: &str, p: &P, settings: Settings, expect: Status) {
    let mut s = Solver::new(p, settings).unwrap();
    let (n, info) = count(|| s.solve(p));
    assert_eq!(info.status, expect, "{name}: {info:?}");
    assert_eq!(n, 0, "{name}: solve allocated {n} times");
    s.shift();
    let (n, info) = count(|| s.solve_warm(p));
    assert_eq!(n, 0, "{name}: solve_warm allocated {n} times ({info:?})");
    let (n, _) = count(|| s.solve(p));
    assert_eq!(n, 0, "{name}: second cold solve allocated {n} times");
    // the re-solve from its own point (`accept_converged_start`'s test, passed or failed)
    let (n, info) = count(|| s.solve_warm(p));
    assert_eq!(n, 0, "{name}: warm re-solve allocated {n} times ({info:?})");
    // saving and restoring a point only copies (the iterate is sized once)
    let mut it = s.new_iterate();
    let (n, r) = count(|| s.save_iterate(&mut it).and_then(|_| s.restore_iterate(&it)));
    assert!(r.is_ok());
    assert_eq!(n, 0, "{name}: saving and restoring the iterate allocated {n} times");
}

#[test]
fn solves_do_not_allocate() {
    // the counter works
    let (n, v) = count(|| vec![1.0f64; 8]);
    assert!(n >= 1 && v.len() == 8);
    // and sees allocations made inside a solve: LqProblem builds a Vec in cost()
    let lq = common::LqProblem::double_integrator(5);
    let mut s = Solver::new(&lq, Settings::default()).unwrap();
    let (n, info) = count(|| s.solve(&lq));
    assert_eq!(info.status, Status::Optimal);
    assert!(n > 0, "allocations inside the problem's cost were not counted");

    check("disk", &DiskProblem::new(16), Settings::default(), Status::Optimal);
    for seed in 0..6 {
        let p = RandomProblem::new(seed, RandomOptions { horizon: 6, max_nx: 4, max_nu: 3, max_ng: 3, ..RandomOptions::default() });
        check(&format!("random {seed}"), &p, Settings::default(), Status::Optimal);
    }
    // the elastic fallback, the adaptive barrier, limits and bad numbers too
    let mut p = RandomProblem::new(77, RandomOptions { horizon: 5, soft: 0.0, bounds: 0.0, ..RandomOptions::default() });
    p.make_infeasible(3, 5);
    check("infeasible", &p, Settings::default(), Status::Infeasible);
    let q = RandomProblem::new(78, RandomOptions::default());
    check(
        "adaptive mu",
        &q,
        Settings { mu_strategy: stageipm::MuStrategy::Adaptive, ..Settings::default() },
        Status::Optimal,
    );
    let pc = Settings { mu_strategy: stageipm::MuStrategy::PredictorCorrector, ..Settings::default() };
    check("predictor-corrector", &q, pc.clone(), Status::Optimal);
    check("predictor-corrector, infeasible", &p, pc.clone(), Status::Infeasible);
    check("acceptable level", &q, Settings { tol: 1e-300, polish: false, ..pc }, Status::Acceptable);
    check("filter", &q, Settings { line_search: stageipm::LineSearch::Filter, ..Settings::default() }, Status::Optimal);
    check("no polish, 3 refinements", &q, Settings { polish: false, refinement_steps: 3, ..Settings::default() }, Status::Optimal);
    check("filter, infeasible", &p, Settings { line_search: stageipm::LineSearch::Filter, ..Settings::default() }, Status::Infeasible);
    check("max_iter", &q, Settings { max_iter: 2, ..Settings::default() }, Status::MaxIterations);
    check("time limit", &q, Settings { time_limit: 0.0, ..Settings::default() }, Status::TimeLimit);
    // a clone's filter is the original's: a fresh solver's clone (its filter an empty `Vec` then)
    // once found it full at no entries (a division by zero), and a solved one's kept a shorter ring
    let filter = Settings { line_search: stageipm::LineSearch::Filter, ..Settings::default() };
    for p in [&q, &RandomProblem::new(79, RandomOptions::default())] {
        let mut original = Solver::new(p, filter.clone()).unwrap();
        for round in 0..2 {
            let mut copy = original.clone();
            let (n, a) = count(|| copy.solve(p));
            let b = original.solve(p);
            assert_eq!(n, 0, "round {round}: the clone's solve allocated {n} times");
            assert_eq!((a.status, a.iterations, a.objective.to_bits()), (b.status, b.iterations, b.objective.to_bits()), "round {round}");
        }
    }
    let mut bad = DiskProblem::new(8);
    bad.x0 = [f64::NAN, 0.0];
    check("nan", &bad, Settings::default(), Status::NumericalError);
}
