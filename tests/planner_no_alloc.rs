//! The LIP-MPC planner's cycle (the realtime preset of the navigation loop) does not touch the
//! heap after the first cycle: a counting global allocator, armed on this thread around the
//! calls, sees no allocation over many closed-loop cycles (warm starts, shifted warm starts at
//! each new step, cold fallbacks, starved cycles that fall back on the last plan, rescues). It also
//! measures the cycle's time outside the solver (printed, not asserted).

use lipmpc::lip::Stance;
use lipmpc::mpc::planner::{Plan, Planner, PlannerOptions};
use lipmpc::mpc::request::PlanRequest;
use lipmpc::obstacle::Obstacle;
use lipmpc::params::{MpcParams, RobotParams};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    /// Per thread: the tests run in parallel.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn counted() {
    if ARMED.with(|a| a.get()) {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        counted();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        counted();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations made by `f` on this thread.
fn count<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = ALLOCATIONS.with(|n| n.get());
    ARMED.with(|a| a.set(true));
    let r = f();
    ARMED.with(|a| a.set(false));
    (ALLOCATIONS.with(|n| n.get()) - before, r)
}

/// Walks the planner's own plan: every step lands where planned, 8 cycles per step, `x_0`
/// moving along the plan within a step as the loop's prediction would.
struct Walk {
    planner: Planner,
    req: PlanRequest,
    plan: Plan,
}

impl Walk {
    fn new() -> Walk {
        let mut planner = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
        planner.set_options(PlannerOptions::realtime());
        let obstacles = vec![
            Obstacle::Circle { center: [2.0, 0.4], radius: 0.4 },
            Obstacle::Ellipse { center: [4.0, -0.6], semi_axes: [0.6, 0.3], angle: 0.4 },
        ];
        let req = PlanRequest { state: [0.0, 0.3, 0.0, 0.1, 0.0], stance: Stance::Left, goal: [7.0, 0.0], obstacles };
        let plan = planner.plan(&req).unwrap();
        Walk { planner, req, plan }
    }

    /// Cycle `i`: at the first cycle of a step the state moves to the plan's `x_1` and the
    /// stance switches; within a step `x_0` is nudged (a refined prediction).
    fn prepare(&mut self, i: usize) {
        if i.is_multiple_of(8) {
            self.req.state = self.plan.states[1];
            self.req.stance = self.req.stance.other();
        } else {
            self.req.state[1] += 1e-4;
        }
    }

    /// Prepares and plans cycle `i`: the heap allocations the planner call made.
    fn cycle(&mut self, i: usize) -> usize {
        self.prepare(i);
        let Walk { planner, req, plan } = self;
        let (n, r) = count(|| planner.plan_into(req, plan));
        r.unwrap();
        n
    }
}

#[test]
fn planner_cycles_do_not_allocate_after_the_first() {
    // the counter works
    let (n, v) = count(|| vec![1.0f64; 8]);
    assert!(n >= 1 && v.len() == 8);

    let mut w = Walk::new();
    let mut total = 0;
    let (mut fallbacks, mut cold) = (0, 0);
    let mut overhead = Vec::new();
    for i in 1..=120 {
        w.prepare(i);
        // a starved solver every other new step and every 11th cycle: the fallback path too
        let budget = if i % 16 == 0 || i % 11 == 0 { 1 } else { PlannerOptions::realtime().iteration_budget };
        w.planner.set_options(PlannerOptions { iteration_budget: budget, ..PlannerOptions::realtime() });
        let Walk { planner, req, plan } = &mut w;
        let t = std::time::Instant::now();
        let (n, r) = count(|| planner.plan_into(req, plan));
        let wall = t.elapsed().as_secs_f64();
        r.unwrap();
        assert_eq!(n, 0, "cycle {i} allocated {n} times ({:?})", plan.status);
        total += n;
        fallbacks += plan.fallback as usize;
        cold += (plan.iterations > 60) as usize;
        overhead.push(wall - plan.solve_time_s);
        assert!(plan.max_violation.is_finite() && plan.controls.iter().flatten().all(|v| v.is_finite()));
    }
    assert_eq!(total, 0);
    assert!(fallbacks >= 5, "the fallback path ran: {fallbacks}");
    overhead.sort_by(f64::total_cmp);
    println!(
        "cycle time outside the solver: median {:.1} us, max {:.1} us over 120 cycles ({fallbacks} fallbacks, {cold} long solves)",
        overhead[60] * 1e6,
        overhead[119] * 1e6
    );
}

#[test]
fn a_new_obstacle_count_allocates_once_then_not_again() {
    let mut w = Walk::new();
    w.req.obstacles.push(Obstacle::Circle { center: [3.0, 2.0], radius: 0.3 });
    assert!(w.cycle(8) > 0, "the solver is re-sized for one more obstacle");
    for i in 9..40 {
        assert_eq!(w.cycle(i), 0, "cycle {i}");
    }
}

/// Which obstacles have rows moves with `x_0` (`MpcParams::prune_far_obstacles`): a first cycle
/// far from both obstacles (their rows left out everywhere), then cycles beside them, with their
/// rows back, allocate nothing: the problem and the solver have room for every row from the start.
#[test]
fn obstacles_coming_into_reach_do_not_allocate() {
    let mut planner = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
    planner.set_options(PlannerOptions::realtime());
    let near = Walk::new().req;
    let far = PlanRequest { state: [-30.0, 0.3, 0.0, 0.1, 0.0], ..near.clone() };
    let plan = planner.plan(&far).unwrap();
    assert!((0..3).all(|k| planner.problem().kept(k).is_empty()), "far away, every obstacle row is left out");
    let mut w = Walk { planner, req: near, plan };
    for i in 1..20 {
        assert_eq!(w.cycle(i), 0, "cycle {i}");
    }
    assert!(!w.planner.problem().kept(2).is_empty(), "beside the obstacles, their rows are back");
    assert!(w.plan.max_violation <= 1e-6);
}

/// A rescue cycle (an obstacle moved in front: the warm start infeasible, the cold starts tried,
/// the best attempt's point saved and restored) and the cycle after it allocate nothing.
#[test]
fn a_rescue_cycle_and_the_next_do_not_allocate() {
    use lipmpc::mpc::planner::RESCUE_ITER;
    let state = [0.0, 0.6, 0.0, 0.2, 0.0];
    let blocked = PlanRequest { state, stance: Stance::Left, goal: [10.0, 0.0], obstacles: vec![Obstacle::Circle { center: [1.2, 0.0], radius: 0.3 }] };
    let clear = PlanRequest { obstacles: vec![Obstacle::Circle { center: [1.2, -6.0], radius: 0.3 }], ..blocked.clone() };
    let mut planner = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
    planner.set_options(PlannerOptions::realtime());
    let mut plan = planner.plan(&clear).unwrap();
    for cycle in 0..2 {
        let (n, r) = count(|| planner.plan_into(&blocked, &mut plan));
        r.unwrap();
        assert_eq!(n, 0, "blocked cycle {cycle} allocated {n} times ({:?})", plan.status);
        if cycle == 0 {
            assert!(plan.iterations > 2 * RESCUE_ITER, "{} iterations: no rescue ran", plan.iterations);
        }
    }
}
