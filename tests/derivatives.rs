//! Every row's and the cost's first and second derivatives against central finite differences,
//! over random states, controls, obstacles, stances and both variants; and the stage rows
//! against the independent evaluation of spec §4. The in-step rows (beyond the spec) are
//! drawn in too: some cases have `in_step_samples` > 0.

use lipmpc::lip::{Stance, NU, NX};
use lipmpc::mpc::{evaluate, rollout, MpcProblem};
use lipmpc::obstacle::Obstacle;
use lipmpc::params::{MpcParams, RobotParams};
use proptest::prelude::*;
use stageipm::StageProblem;

#[derive(Clone, Debug)]
struct Case {
    mpc: MpcParams,
    x: [f64; NX],
    u: [f64; NU],
    stance: Stance,
    goal: [f64; 2],
    obstacles: Vec<Obstacle>,
    k: usize,
    lambda_seed: Vec<f64>,
}

fn obstacle() -> impl Strategy<Value = Obstacle> {
    prop_oneof![
        ((-2.0..12.0f64, -2.0..12.0f64), 0.2..1.5f64)
            .prop_map(|((x, y), r)| Obstacle::Circle { center: [x, y], radius: r }),
        ((-2.0..12.0f64, -2.0..12.0f64), (0.2..1.5f64, 0.2..1.5f64), -4.0..4.0f64)
            .prop_map(|((x, y), (a, b), phi)| Obstacle::Ellipse { center: [x, y], semi_axes: [a, b], angle: phi }),
    ]
}

fn case() -> impl Strategy<Value = Case> {
    (
        (1usize..5, any::<bool>(), any::<bool>(), 0.05..1.0f64, 0.0..2.0f64, 0usize..4, any::<bool>()),
        (-2.0..12.0f64, -1.0..1.0f64, -2.0..12.0f64, -1.0..1.0f64, -7.0..7.0f64),
        (-0.6..0.6f64, -0.6..0.6f64, -0.5..0.5f64),
        any::<bool>(),
        (-2.0..12.0f64, -2.0..12.0f64),
        prop::collection::vec(obstacle(), 0..4),
        0usize..6,
        prop::collection::vec(-2.0..2.0f64, 24),
    )
        .prop_filter_map("goal at least 0.05 m away", |(m, x, u, right, goal, obstacles, k, lambda_seed)| {
            let (n, heading_cost, maneuverability, gamma, margin, in_step_samples, continuous_bearing) = m;
            let mpc = MpcParams {
                horizon: n,
                heading_cost,
                maneuverability,
                gamma,
                safety_margin: margin,
                in_step_samples,
                continuous_bearing,
                ..MpcParams::default()
            };
            let x = [x.0, x.1, x.2, x.3, x.4];
            let u = [x[0] + u.0, x[2] + u.1, u.2];
            let far = ((x[0] - goal.0).powi(2) + (x[2] - goal.1).powi(2)).sqrt() >= 0.05;
            far.then_some(Case {
                mpc,
                x,
                u,
                stance: if right { Stance::Right } else { Stance::Left },
                goal: [goal.0, goal.1],
                obstacles,
                k: k.min(n),
                lambda_seed,
            })
        })
}

fn problem(c: &Case) -> MpcProblem {
    let mut p = MpcProblem::new(&RobotParams::default(), &c.mpc).unwrap();
    p.set(&c.x, c.stance, c.goal, &c.obstacles);
    p
}

/// Splits z into (x, u) for stage k (u empty at the terminal stage).
fn split(p: &MpcProblem, k: usize, z: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let nu = p.dims(k).nu;
    (z[..NX].to_vec(), z[NX..NX + nu].to_vec())
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn gradients_and_hessians_match_finite_differences(c in case()) {
        let p = problem(&c);
        let k = c.k;
        let d = p.dims(k);
        let nz = d.nz();
        let ng = d.ng;
        let mut z = c.x.to_vec();
        z.extend_from_slice(&c.u[..d.nu]);
        let (x, u) = split(&p, k, &z);

        let mut grad = vec![0.0; nz];
        p.cost_gradient(k, &x, &u, &mut grad);
        // the cost with its gradient (the line search's first point) is the same, bitwise
        let mut grad_with = vec![f64::NAN; nz];
        let cost_with = p.cost_and_gradient(k, &x, &u, &mut grad_with);
        prop_assert!(cost_with.map(f64::to_bits) == Some(p.cost(k, &x, &u).to_bits()), "cost {cost_with:?} with the gradient, {} alone", p.cost(k, &x, &u));
        for j in 0..nz {
            prop_assert!(grad_with[j].to_bits() == grad[j].to_bits(), "d/dz{j}: {} with the cost, {} alone", grad_with[j], grad[j]);
        }
        let mut jac = vec![0.0; ng * nz];
        p.constraints_jacobian(k, &x, &u, &mut jac);
        // the solver's copies by rows are the same Jacobian, bitwise, and the rows evaluated
        // with it the same rows
        let mut rows = vec![f64::NAN; ng * nz];
        prop_assert!(p.constraints_jacobian_by_rows(k, &x, &u, &mut rows));
        let (mut rows_with, mut g_with, mut g) = (vec![f64::NAN; ng * nz], vec![f64::NAN; ng], vec![f64::NAN; ng]);
        prop_assert!(p.constraints_and_jacobian_by_rows(k, &x, &u, &mut g_with, &mut rows_with));
        p.constraints(k, &x, &u, &mut g);
        for i in 0..ng {
            prop_assert!(g_with[i].to_bits() == g[i].to_bits(), "row {i}: {} with the Jacobian, {} alone", g_with[i], g[i]);
            for j in 0..nz {
                prop_assert!(rows[i * nz + j].to_bits() == jac[j * ng + i].to_bits(), "row {i} d/dz{j}: {} by rows, {} by columns", rows[i * nz + j], jac[j * ng + i]);
                prop_assert!(rows_with[i * nz + j].to_bits() == rows[i * nz + j].to_bits(), "row {i} d/dz{j}: {} with the rows, {} alone", rows_with[i * nz + j], rows[i * nz + j]);
            }
        }
        let lambda: Vec<f64> = c.lambda_seed[..ng].to_vec();
        let sigma = 0.7;
        let mut hess = vec![0.0; nz * nz];
        p.lagrangian_hessian(k, &x, &u, sigma, &[], &lambda, &mut hess);
        for i in 0..nz {
            for j in 0..nz {
                prop_assert!(hess[j * nz + i] == hess[i * nz + j], "Hessian not symmetric");
            }
        }

        let eps = 1e-6;
        for j in 0..nz {
            let (mut zp, mut zm) = (z.clone(), z.clone());
            zp[j] += eps;
            zm[j] -= eps;
            let (xp, up) = split(&p, k, &zp);
            let (xm, um) = split(&p, k, &zm);
            // First derivatives.
            let fd = (p.cost(k, &xp, &up) - p.cost(k, &xm, &um)) / (2.0 * eps);
            prop_assert!(close(fd, grad[j], 1e-5), "cost d/dz{j}: fd {fd} vs {}", grad[j]);
            let (mut gp, mut gm) = (vec![0.0; ng], vec![0.0; ng]);
            p.constraints(k, &xp, &up, &mut gp);
            p.constraints(k, &xm, &um, &mut gm);
            for i in 0..ng {
                let fd = (gp[i] - gm[i]) / (2.0 * eps);
                prop_assert!(close(fd, jac[j * ng + i], 1e-5), "row {i} ({:?}) d/dz{j}: fd {fd} vs {}", p.row(k, i), jac[j * ng + i]);
            }
            // Second derivatives: difference of the Lagrangian gradient.
            let lag_grad = |x: &[f64], u: &[f64]| {
                let mut g = vec![0.0; nz];
                p.cost_gradient(k, x, u, &mut g);
                let mut jc = vec![0.0; ng * nz];
                p.constraints_jacobian(k, x, u, &mut jc);
                for a in 0..nz {
                    g[a] *= sigma;
                    for i in 0..ng {
                        g[a] += lambda[i] * jc[a * ng + i];
                    }
                }
                g
            };
            let (lp, lm) = (lag_grad(&xp, &up), lag_grad(&xm, &um));
            for i in 0..nz {
                let fd = (lp[i] - lm[i]) / (2.0 * eps);
                prop_assert!(close(fd, hess[j * nz + i], 1e-4), "Hessian ({i},{j}): fd {fd} vs {}", hess[j * nz + i]);
            }
        }

        // The dynamics Jacobian is the linear map itself.
        if k < c.mpc.horizon {
            let mut dj = vec![0.0; NX * nz];
            p.dynamics_jacobian(k, &x, &u, &mut dj);
            for j in 0..nz {
                let (mut zp, mut zm) = (z.clone(), z.clone());
                zp[j] += eps;
                zm[j] -= eps;
                let (xp, up) = split(&p, k, &zp);
                let (xm, um) = split(&p, k, &zm);
                let (mut fp, mut fm) = (vec![0.0; NX], vec![0.0; NX]);
                p.dynamics(k, &xp, &up, &mut fp);
                p.dynamics(k, &xm, &um, &mut fm);
                for i in 0..NX {
                    prop_assert!(close((fp[i] - fm[i]) / (2.0 * eps), dj[j * NX + i], 1e-7));
                }
            }
        }
    }

    /// The stage rows, read on a rolled-out plan, give the same largest violation and
    /// objective as the literal evaluation of the spec. Every row: no obstacle is left out (the
    /// plans here break the speed limits, which the proof of a left-out row relies on; see
    /// `tests/pruning.rs`).
    #[test]
    fn stage_rows_agree_with_independent_evaluation(
        c in case(),
        steps in prop::collection::vec((-0.5..0.5f64, -0.5..0.5f64, -0.3..0.3f64), 5),
    ) {
        let c = Case { mpc: MpcParams { prune_far_obstacles: false, ..c.mpc }, ..c };
        let p = problem(&c);
        let n = c.mpc.horizon;
        let robot = RobotParams::default();
        // Controls relative to the rolled-out CoM, so some plans are feasible-ish and some not.
        let mut controls: Vec<[f64; NU]> = Vec::new();
        let mut x = c.x;
        for s in &steps[..n] {
            let u = [x[0] + s.0, x[2] + s.1, s.2];
            x = p.lip().step(&x, &u);
            controls.push(u);
        }
        let xs = rollout(&robot, &c.x, &controls);
        let mut worst: f64 = 0.0;
        let mut objective = 0.0;
        for k in 0..=n {
            let d = p.dims(k);
            let u: &[f64] = if k < n { &controls[k] } else { &[] };
            let mut g = vec![0.0; d.ng];
            p.constraints(k, &xs[k], u, &mut g);
            for v in g {
                worst = worst.max(v);
            }
            let (mut xl, mut xu, mut ul, mut uu) = (vec![0.0; NX], vec![0.0; NX], vec![0.0; d.nu], vec![0.0; d.nu]);
            p.bounds(k, &mut xl, &mut xu, &mut ul, &mut uu);
            // Only omega is bounded: by Omega_max, and on stage 0 also by the folded
            // maneuverability rows, whose violation the spec measures in its own units.
            prop_assert!(ul.iter().chain(&uu).take(2).all(|b| b.is_infinite()));
            prop_assert!(xl.iter().chain(&xu).all(|b| b.is_infinite()));
            if k < n {
                let w = p.omega_bound(k);
                prop_assert_eq!((ul[2], uu[2]), (-w, w));
                let omega_max = c.mpc.turn_rate_max.max(lipmpc::mpc::problem::OMEGA_MIN_HALF_WIDTH);
                worst = worst.max(u[2].abs() - c.mpc.turn_rate_max);
                if k == 0 {
                    let x0 = &xs[0];
                    let lon0 = x0[4].cos() * x0[1] + x0[4].sin() * x0[3];
                    let folded = if c.mpc.maneuverability && c.mpc.alpha > 0.0 {
                        omega_max.min((c.mpc.vx[1] - lon0) * std::f64::consts::PI / c.mpc.alpha)
                    } else {
                        omega_max
                    };
                    prop_assert_eq!(w, folded.max(lipmpc::mpc::problem::OMEGA_MIN_HALF_WIDTH));
                    if c.mpc.maneuverability {
                        worst = worst.max(c.mpc.alpha / std::f64::consts::PI * u[2].abs() + lon0 - c.mpc.vx[1]);
                    }
                } else {
                    prop_assert_eq!(w, omega_max);
                }
            }
            objective += p.cost(k, &xs[k], u);
        }
        let e = evaluate(&robot, &c.mpc, &c.x, c.stance, c.goal, &c.obstacles, &controls);
        prop_assert!(close(e.max_violation, worst, 1e-12), "{} vs {}", e.max_violation, worst);
        prop_assert!(close(e.objective, objective, 1e-12), "{} vs {}", e.objective, objective);
    }

    /// The problem keeps each stage's trigonometry of its last point (`atan2`, `sin_cos`): every
    /// evaluation, at a point met before or after another one, on another stage, or after `set`
    /// moved the goal, gives the bits of a fresh problem's evaluation.
    #[test]
    fn remembered_trigonometry_gives_fresh_evaluations(
        c in case(),
        dz in prop::collection::vec(-1.0..1.0f64, NX + NU),
        goal in (-2.0..12.0f64, -2.0..12.0f64),
    ) {
        let k = c.k;
        let mut p = problem(&c);
        let mut z: Vec<f64> = c.x.iter().chain(&c.u).copied().collect();
        let other: Vec<f64> = z.iter().zip(&dz).map(|(a, d)| a + d).collect();
        let lambda: Vec<f64> = c.lambda_seed.iter().map(|l| l.abs()).collect();
        // everything an evaluation returns, as bits
        let bits = |p: &MpcProblem, k: usize, z: &[f64]| -> Vec<u64> {
            let (x, u) = split(p, k, z);
            let d = p.dims(k);
            let nz = NX + d.nu;
            let (mut grad, mut g, mut rows, mut hess) = (vec![0.0; nz], vec![0.0; d.ng], vec![0.0; d.ng * nz], vec![0.0; nz * nz]);
            let mut out = vec![p.cost(k, &x, &u).to_bits()];
            out.push(p.cost_and_gradient(k, &x, &u, &mut grad).unwrap().to_bits());
            p.constraints_and_jacobian_by_rows(k, &x, &u, &mut g, &mut rows);
            p.lagrangian_hessian(k, &x, &u, 1.0, &[0.0; NX], &lambda[..d.ng], &mut hess);
            out.extend(grad.iter().chain(&g).chain(&rows).chain(&hess).map(|v| v.to_bits()));
            out
        };
        let fresh = |goal: [f64; 2], z: &[f64]| {
            let mut q = MpcProblem::new(&RobotParams::default(), &c.mpc).unwrap();
            q.set(&c.x, c.stance, goal, &c.obstacles);
            bits(&q, k, z)
        };
        let first = bits(&p, k, &z);
        prop_assert_eq!(&first, &fresh(c.goal, &z));
        let second = bits(&p, k, &other);
        prop_assert_eq!(&second, &fresh(c.goal, &other));
        // back to the first point, after the other stages were asked about the second
        for j in 0..=c.mpc.horizon {
            bits(&p, j, &other);
        }
        prop_assert_eq!(&bits(&p, k, &z), &first);
        // a new goal at the same point
        let goal = [goal.0, goal.1];
        p.set(&c.x, c.stance, goal, &c.obstacles);
        prop_assert_eq!(&bits(&p, k, &z), &fresh(goal, &z));
        // theta alone changed, then each coordinate of the position alone
        for i in [4, 0, 2] {
            z[i] += 0.25;
            prop_assert_eq!(&bits(&p, k, &z), &fresh(goal, &z), "z[{}] moved", i);
        }
    }
}

/// At the goal itself the heading term's bearing is undefined: values and derivatives stay
/// finite there.
#[test]
fn derivatives_are_finite_at_the_goal() {
    let mpc = MpcParams::default();
    let mut p = MpcProblem::new(&RobotParams::default(), &mpc).unwrap();
    let goal = [10.0, 10.0];
    p.set(&[9.0, 0.5, 9.0, 0.5, 0.7], Stance::Left, goal, &[]);
    let x = [10.0, 0.5, 10.0, 0.2, 0.7];
    let u = [10.0, 10.0, 0.0];
    let mut g = vec![0.0; 8];
    p.cost_gradient(1, &x, &u, &mut g);
    let mut h = vec![0.0; 64];
    let ng = p.dims(1).ng;
    p.lagrangian_hessian(1, &x, &u, 1.0, &[], &vec![1.0; ng], &mut h);
    assert!(p.cost(1, &x, &u).is_finite());
    assert!(g.iter().chain(&h).all(|v| v.is_finite()));
}

/// The in-step rows sit where the docs say: after the DCBF rows, `M` per obstacle, each the
/// barrier at `p(t_i)` of the continuous LIP about the stance foot; with `soft_dcbf` the
/// obstacle rows (and only they) are elastic.
#[test]
fn in_step_rows_are_the_barrier_on_the_in_step_com_path_and_soft_rows_are_the_obstacle_rows() {
    use lipmpc::mpc::problem::Row;
    use stageipm::RowKind;
    let robot = RobotParams::default();
    let mpc = MpcParams { in_step_samples: 3, soft_dcbf: 500.0, ..MpcParams::default() };
    let obstacles = [
        Obstacle::Circle { center: [1.0, 0.5], radius: 0.4 },
        Obstacle::Ellipse { center: [0.2, 1.2], semi_axes: [0.6, 0.3], angle: 0.4 },
    ];
    let mut p = MpcProblem::new(&robot, &mpc).unwrap();
    let x = [0.1, 0.5, 0.05, 0.2, 0.6];
    p.set(&x, Stance::Left, [5.0, 5.0], &obstacles);
    let u = [0.15, -0.05, 0.1];
    for k in 0..mpc.horizon {
        let ng = p.dims(k).ng;
        let mut g = vec![0.0; ng];
        p.constraints(k, &x, &u, &mut g);
        let mut seen = 0;
        for i in 0..ng {
            let row = p.row(k, i);
            let soft = matches!(row, Row::Dcbf(_) | Row::InStep { .. });
            let kind = p.row_kind(k, i);
            assert_eq!(kind == (RowKind::Soft { l1: 500.0, l2: 0.0 }), soft, "{row:?}");
            assert!(soft || kind == RowKind::Hard);
            if let Row::InStep { obstacle, sample } = row {
                let t = sample as f64 * robot.step_duration / 4.0;
                let q = p.lip().predict_in_step(&x, [u[0], u[1]], t);
                let d = mpc.safety_margin + p.lip().in_step_allowance(3, mpc.leg_reach);
                let h = obstacles[obstacle].barrier(d).value([q[0], q[2]]);
                assert!((g[i] + h).abs() < 1e-12, "{row:?}: {} vs {}", g[i], -h);
                seen += 1;
            }
        }
        assert_eq!(seen, 3 * obstacles.len(), "stage {k}");
    }
    let ng_terminal = p.dims(mpc.horizon).ng;
    assert!((0..ng_terminal).all(|i| !matches!(p.row(mpc.horizon, i), Row::InStep { .. })));
    let mut hard = MpcProblem::new(&robot, &MpcParams { soft_dcbf: 0.0, ..mpc }).unwrap();
    hard.set(&x, Stance::Left, [5.0, 5.0], &obstacles);
    assert!((0..hard.dims(0).ng).all(|i| hard.row_kind(0, i) == RowKind::Hard));
}
