//! Our solver against IPOPT (exact Hessian from our derivatives, `tol = 1e-9`) on problems
//! taken from states along closed-loop LIP runs through the `paper20` maps: both variants,
//! both stances, near and far from obstacles, near the goal. Generated deterministically.
//!
//! For each problem our answer is the command line's (a cold solve). IPOPT is started from its
//! default point and from our cold-start guess; the better of its successful runs is the
//! reference. The test fails when the statuses disagree or when IPOPT's objective is lower
//! than ours by more than 1e-6 relative.

use lipmpc::lip::{Lip, Stance, NU, NX};
use lipmpc::mpc::planner::cold_guess;
use lipmpc::mpc::{PlanRequest, Planner};
use lipmpc::obstacle::Obstacle;
use lipmpc::params::{MpcParams, RobotParams};
use lipmpc::scenario::Scenario;
use stageipm::Status;
use stageipm_ipopt::{AllElastic, IpoptOptions, IpoptStatus};
use std::path::Path;

/// A tiny deterministic generator (64-bit LCG), so the problem set never changes.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

#[derive(Clone, Debug)]
struct Case {
    mpc: MpcParams,
    request: PlanRequest,
    label: String,
}

fn min_barrier(mpc: &MpcParams, obstacles: &[Obstacle], x: &[f64; NX]) -> f64 {
    obstacles
        .iter()
        .map(|o| o.barrier(mpc.safety_margin).value([x[0], x[2]]))
        .fold(f64::INFINITY, f64::min)
}

/// Closed loop, step to step: plan, apply `u_0`, switch feet. Every `stride`-th step is kept,
/// with a mid-step variant (the state perturbed as a prediction from a measured state would
/// be) and, at the end, states close to the goal.
fn generate() -> Vec<Case> {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20"));
    let maps = Scenario::load_dir(dir).expect("paper20 maps");
    let robot = RobotParams::default();
    let lip = Lip::new(&robot);
    let mut rng = Lcg(20240611);
    let mut cases = Vec::new();
    for (mi, map) in maps.iter().enumerate() {
        for mpc in [MpcParams::default(), MpcParams::original()] {
            let variant = if mpc.heading_cost { "modified" } else { "original" };
            let mut planner = Planner::new(robot, mpc).unwrap();
            let mut x = [map.start.position[0], 0.0, map.start.position[1], 0.0, map.start.heading];
            let mut stance = Stance::Right;
            let stride = 14 + mi % 3;
            for step in 0..120 {
                let req = PlanRequest { state: x, stance, goal: map.goal, obstacles: map.obstacles.clone() };
                if step % stride == (mi % stride) {
                    let mut pert = req.clone();
                    for i in 0..4 {
                        pert.state[i] += rng.range(-0.03, 0.03);
                    }
                    pert.state[4] += rng.range(-0.05, 0.05);
                    let h = min_barrier(&mpc, &map.obstacles, &x);
                    cases.push(Case { mpc, request: req.clone(), label: format!("{} {variant} step {step} h {h:.2}", map.name) });
                    cases.push(Case { mpc, request: pert, label: format!("{} {variant} step {step} perturbed", map.name) });
                }
                let plan = planner.plan(&req).unwrap();
                x = lip.step(&x, &plan.controls[0]);
                stance = stance.other();
                let d = ((x[0] - map.goal[0]).powi(2) + (x[2] - map.goal[1]).powi(2)).sqrt();
                if d < 0.5 {
                    break;
                }
            }
            // Near the goal: the last state with the goal moved to 0.05 .. 0.5 m from the CoM.
            for j in 0..2 {
                let dist = rng.range(0.05, 0.5);
                // (a range that the reference set was drawn with, not pi: the set stays the same)
                #[allow(clippy::approx_constant)]
                let ang = rng.range(-3.14, 3.14);
                let goal = [x[0] + dist * ang.cos(), x[2] + dist * ang.sin()];
                let req = PlanRequest { state: x, stance, goal, obstacles: map.obstacles.clone() };
                cases.push(Case { mpc, request: req, label: format!("{} {variant} near goal {j} ({dist:.2} m)", map.name) });
            }
        }
    }
    cases
}

/// The case as a problem file (spec §3), to reproduce it with `lipmpc solve`.
fn problem_json(c: &Case) -> String {
    serde_json::json!({
        "mpc": c.mpc,
        "state": c.request.state,
        "stance": c.request.stance,
        "goal": c.request.goal,
        "obstacles": c.request.obstacles,
    })
    .to_string()
}

fn ipopt_ok(s: IpoptStatus) -> bool {
    s == IpoptStatus::SolveSucceeded
}

#[test]
fn agrees_with_ipopt_on_paper20_states() {
    let t0 = std::time::Instant::now();
    let cases = generate();
    let t_generate = t0.elapsed().as_secs_f64();
    let mut t_ipopt = 0.0;
    assert!(cases.len() >= 300, "only {} problems", cases.len());
    let robot = RobotParams::default();
    let opts = IpoptOptions {
        tol: 1e-9,
        max_iter: 500,
        extra: vec![("bound_relax_factor".into(), 0.0.into())],
        ..IpoptOptions::default()
    };
    let (mut n_confirm, mut n_neither, mut n_inf_x0) = (0, 0, 0);
    let (mut n_opt, mut n_inf, mut n_right, mut n_near_obstacle, mut n_heading) = (0, 0, 0, 0, 0);
    let mut worst_rel: f64 = f64::NEG_INFINITY;
    let mut failures = Vec::new();
    let mut our_time = 0.0;
    for case in &cases {
        let mut planner = Planner::new(robot, case.mpc).unwrap();
        let ours = planner.plan(&case.request).unwrap();
        our_time += ours.solve_time_s;
        let problem = planner.problem();
        let mut guess: Vec<[f64; NU]> = Vec::new();
        cold_guess(problem.lip(), &case.request.state, case.request.stance, case.request.goal, &case.mpc, &mut guess);
        let guess: Vec<Vec<f64>> = guess.iter().map(|u| u.to_vec()).collect();
        let t1 = std::time::Instant::now();
        let mut runs = vec![
            stageipm_ipopt::solve(problem, None, None, &opts).unwrap(),
            stageipm_ipopt::solve(problem, Some(&guess), None, &opts).unwrap(),
        ];
        if !runs.iter().any(|r| ipopt_ok(r.status)) && ours.status == Status::Optimal {
            // IPOPT failed from both starts: ask it to confirm (or improve on) our point.
            let ours_u: Vec<Vec<f64>> = ours.controls.iter().map(|u| u.to_vec()).collect();
            let r = stageipm_ipopt::solve(problem, Some(&ours_u), None, &opts).unwrap();
            n_confirm += ipopt_ok(r.status) as usize;
            runs.push(r);
        }
        let dt = t1.elapsed().as_secs_f64();
        t_ipopt += dt;
        if dt > 5.0 {
            eprintln!("slow IPOPT {dt:.2} s on {}: {:?}", case.label, runs.iter().map(|r| (r.status, r.iterations)).collect::<Vec<_>>());
        }
        // IPOPT's verdicts: converged to tol (the reference optimum), infeasible, or neither
        // (SolvedToAcceptableLevel, restoration failure, iteration limit).
        let best = runs
            .iter()
            .filter(|r| r.status == IpoptStatus::SolveSucceeded)
            .min_by(|a, b| a.objective.total_cmp(&b.objective));
        let x0_infeasible = problem.x0_violation() > 1e-6;
        let ipopt_infeasible = runs.iter().any(|r| r.status == IpoptStatus::InfeasibleProblemDetected);
        n_right += (case.request.stance == Stance::Right) as usize;
        n_heading += case.mpc.heading_cost as usize;
        let near = case
            .request
            .obstacles
            .iter()
            .any(|o| o.barrier(case.mpc.safety_margin).value([case.request.state[0], case.request.state[2]]) < 1.5);
        n_near_obstacle += near as usize;
        match (ours.status, best) {
            (Status::Optimal, Some(r)) => {
                n_opt += 1;
                let rel = (ours.objective - r.objective) / r.objective.abs().max(1e-12);
                worst_rel = worst_rel.max(rel);
                if rel > 1e-6 {
                    failures.push(format!("{}: {} ours {} > ipopt {} (rel {rel:.2e})", case.label, problem_json(case), ours.objective, r.objective));
                }
            }
            (Status::Infeasible, None) if ipopt_infeasible => n_inf += 1,
            // x_0 alone violates the stage-0 maneuverability row (folded into the omega_0 bound,
            // which is then pinned to [-1e-9, 1e-9]): the spec's problem is infeasible, IPOPT
            // solves what remains, and our least-violating plan must be as good.
            (Status::Infeasible, Some(r)) if x0_infeasible => {
                n_inf_x0 += 1;
                let rel = (ours.objective - r.objective) / r.objective.abs().max(1e-12);
                worst_rel = worst_rel.max(rel);
                if rel > 1e-6 || ours.max_violation > problem.x0_violation() + 1e-8 {
                    failures.push(format!("{}: x_0 infeasible; ours {} (viol {:.2e}) vs ipopt {}", case.label, ours.objective, ours.max_violation, r.objective));
                }
            }
            // IPOPT neither converged nor proved infeasibility: ask it for the least violation
            // (every row elastic, exact L1 penalty). If even its best attempt there (converged
            // or at its iteration limit, which happens only next to the goal, where the bearing
            // is singular) leaves a violation, it has no feasible point to set against ours.
            (Status::Infeasible, None) if !ipopt_infeasible => {
                let elastic = AllElastic { inner: problem, l1: 1e4 };
                let r = stageipm_ipopt::solve(&elastic, None, None, &opts).unwrap();
                let t: f64 = r.slack.iter().flatten().sum();
                if t > 1e-6 {
                    n_inf += 1;
                } else {
                    failures.push(format!(
                        "{}: ours infeasible (viol {:.1e}) but IPOPT's elastic problem leaves {t:.1e} ({:?})",
                        case.label, ours.max_violation, r.status
                    ));
                }
            }
            (Status::MaxIterations, None) if !ipopt_infeasible => {
                // Neither converges (the heading term's bearing is singular at the goal and the
                // infimum is approached, not attained): fine, as long as our point is feasible.
                n_neither += 1;
                if ours.max_violation > 1e-6 {
                    failures.push(format!("{}: neither converges and ours violates {:.1e}", case.label, ours.max_violation));
                }
            }
            (s, b) => failures.push(format!(
                "{}: {} ours {} (viol {:.1e}, obj {}), ipopt {:?} best {:?}",
                case.label,
                problem_json(case),
                s.as_str(),
                ours.max_violation,
                ours.objective,
                runs.iter().map(|r| (r.status, r.objective)).collect::<Vec<_>>(),
                b.map(|r| r.objective)
            )),
        }
    }
    eprintln!(
"{} problems: {} optimal, {} infeasible ({} more where x_0 alone violates a row), {} neither converges (both agree; IPOPT needed our point as start for {} of the optimal ones); {} right stance, {} modified variant, {} near an obstacle; \
         worst relative objective excess over IPOPT {:.2e}; our total solve time {:.3} s; generation {:.1} s, IPOPT {:.1} s; {} failures",
        cases.len(),
        n_opt,
        n_inf,
        n_inf_x0,
        n_neither,
        n_confirm,
        n_right,
        n_heading,
        n_near_obstacle,
        worst_rel,
        our_time,
        t_generate,
        t_ipopt,
        failures.len()
    );
    for f in failures.iter().take(60) {
        eprintln!("  {f}");
    }
    assert!(failures.is_empty(), "{} of {} problems disagree with IPOPT", failures.len(), cases.len());
    // The set covers what it claims to.
    assert!(n_right > 0 && n_right < cases.len());
    assert!(n_heading > 0 && n_heading < cases.len());
    assert!(n_near_obstacle >= 30, "only {n_near_obstacle} problems near an obstacle");
}
