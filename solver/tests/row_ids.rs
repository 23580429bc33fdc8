//! Rows that come and go between solves (`StageProblem::max_dims`, `StageProblem::row_id`):
//! a warm start and `Solver::shift` give each row the values of the row with the same id,
//! whatever its position, and a row without a match starts cold.

mod common;
use stageipm::{Settings, Solver, StageDims, StageProblem, Status};

/// A point mass in the plane (`x_{k+1} = x_k + dt u_k`) walking to a goal past disks; each
/// stage has one row `r^2 - |x - c|^2 <= 0` per disk of its `rows` list, which may leave
/// disks out and list them in any order. A row's id is its disk's index.
#[derive(Clone)]
struct Disks {
    n: usize,
    x0: [f64; 2],
    disks: Vec<([f64; 2], f64)>,
    /// the disks of stage `k`: `rows[k % rows.len()]`
    rows: Vec<Vec<usize>>,
    /// speed bound `|u| <= vmax` (negative: an empty box, refused)
    vmax: f64,
}

const GOAL: [f64; 2] = [4.0, 0.0];
const DT: f64 = 0.25;

impl Disks {
    fn new() -> Self {
        let disks = vec![([2.0, 0.05], 0.7), ([1.0, -1.2], 0.4), ([3.2, 1.0], 0.5)];
        Disks { n: 12, x0: [0.0, 0.0], disks, rows: vec![vec![0, 1, 2]], vmax: 2.0 }
    }

    fn with_rows(&self, rows: Vec<Vec<usize>>) -> Self {
        Disks { rows, ..self.clone() }
    }

    fn stage_rows(&self, k: usize) -> &[usize] {
        &self.rows[k % self.rows.len()]
    }

    fn weight(&self, k: usize) -> f64 {
        if k == self.n { 10.0 } else { 1.0 }
    }
}

impl StageProblem for Disks {
    fn horizon(&self) -> usize {
        self.n
    }
    fn dims(&self, k: usize) -> StageDims {
        StageDims { nx: 2, nu: if k < self.n { 2 } else { 0 }, ng: self.stage_rows(k).len() }
    }
    fn max_dims(&self, k: usize) -> StageDims {
        StageDims { ng: self.disks.len(), ..self.dims(k) }
    }
    fn row_id(&self, k: usize, i: usize) -> u64 {
        self.stage_rows(k)[i] as u64
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        let c = self.weight(k) * ((x[0] - GOAL[0]).powi(2) + (x[1] - GOAL[1]).powi(2));
        c + u.iter().map(|v| 0.1 * v * v).sum::<f64>()
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        g[0] = 2.0 * self.weight(k) * (x[0] - GOAL[0]);
        g[1] = 2.0 * self.weight(k) * (x[1] - GOAL[1]);
        for (gi, ui) in g[2..].iter_mut().zip(u) {
            *gi = 0.2 * ui;
        }
    }
    fn dynamics(&self, _k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        next[0] = x[0] + DT * u[0];
        next[1] = x[1] + DT * u[1];
    }
    fn dynamics_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        jac.fill(0.0);
        (jac[0], jac[3], jac[4], jac[7]) = (1.0, 1.0, DT, DT);
    }
    fn constraints(&self, k: usize, x: &[f64], _u: &[f64], g: &mut [f64]) {
        for (gi, &d) in g.iter_mut().zip(self.stage_rows(k)) {
            let (c, r) = self.disks[d];
            *gi = r * r - (x[0] - c[0]).powi(2) - (x[1] - c[1]).powi(2);
        }
    }
    fn constraints_jacobian(&self, k: usize, x: &[f64], _u: &[f64], jac: &mut [f64]) {
        let rows = self.stage_rows(k);
        let ng = rows.len();
        jac.fill(0.0);
        for (i, &d) in rows.iter().enumerate() {
            let (c, _) = self.disks[d];
            jac[i] = -2.0 * (x[0] - c[0]);
            jac[ng + i] = -2.0 * (x[1] - c[1]);
        }
    }
    fn lagrangian_hessian(&self, k: usize, _x: &[f64], u: &[f64], sigma: f64, _pi: &[f64], lam: &[f64], h: &mut [f64]) {
        let nz = 2 + u.len();
        h.fill(0.0);
        let curv = 2.0 * self.weight(k) * sigma - 2.0 * lam.iter().sum::<f64>();
        h[0] = curv;
        h[1 + nz] = curv;
        for a in 2..nz {
            h[a + a * nz] = 0.2 * sigma;
        }
    }
    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        common::control_box(k < self.n, self.vmax, xlb, xub, ulb, uub);
    }
}

/// `(slack, multiplier)` of the row with id `id` on stage `k`.
fn row_of(s: &Solver, k: usize, id: u64) -> Option<(f64, f64)> {
    let i = s.row_ids(k).iter().position(|&r| r == id)?;
    Some((s.slack(k)[i], s.lambda(k)[i]))
}

/// A solver at the optimum of the problem with every disk on every stage.
fn solved() -> (Disks, Solver) {
    let p = Disks::new();
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    assert_eq!(s.solve(&p).status, Status::Optimal);
    (p, s)
}

/// The starting point a warm start builds (no iteration taken; the stored optimum not returned
/// as it is, `accept_converged_start`, so that the pushed point is there to read).
fn warm_start_point(s: &Solver, p: &Disks) -> Solver {
    let mut s = s.clone();
    s.settings_mut().max_iter = 0;
    s.settings_mut().accept_converged_start = false;
    assert_eq!(s.solve_warm(p).status, Status::MaxIterations);
    s
}

#[test]
fn a_warm_start_finds_each_row_by_its_id() {
    let (p, s) = solved();
    // a row of the first disk active at the optimum, so that a mix-up would show
    assert!((0..=p.n).any(|k| row_of(&s, k, 0).unwrap().0 < 1e-6));
    let q = p.with_rows(vec![vec![2, 0, 1]]);
    assert!(s.fits(&q));
    let (a, b) = (warm_start_point(&s, &p), warm_start_point(&s, &q));
    for k in 0..=p.n {
        assert_eq!(b.row_ids(k), &[2, 0, 1]);
        for id in 0..3 {
            assert_eq!(row_of(&a, k, id), row_of(&b, k, id), "stage {k}, row {id}");
        }
    }
    // and the reordered problem's warm solve follows the same path to the same optimum
    let (mut a, mut b) = (s.clone(), s.clone());
    let (ia, ib) = (a.solve_warm(&p), b.solve_warm(&q));
    assert_eq!((ia.status, ib.status), (Status::Optimal, Status::Optimal));
    assert_eq!(ia.iterations, ib.iterations);
    for k in 0..=p.n {
        for (xa, xb) in a.x(k).iter().zip(b.x(k)) {
            assert!((xa - xb).abs() < 1e-9, "stage {k}: {xa} vs {xb}");
        }
    }
}

#[test]
fn a_row_new_to_the_warm_start_starts_cold() {
    let p = Disks::new();
    // stored: disks 0 and 1; the next solve drops 0 and brings in 2
    let before = p.with_rows(vec![vec![0, 1]]);
    let mut s2 = Solver::new(&p, Settings::default()).unwrap();
    assert_eq!(s2.solve(&before).status, Status::Optimal);
    let after = p.with_rows(vec![vec![1, 2]]);
    let a = warm_start_point(&s2, &after);
    let push = Settings::default().bound_push;
    for k in 0..=p.n {
        assert_eq!(a.row_ids(k), &[1, 2]);
        // row 1 starts as it would in a warm start of the problem it was solved in
        assert_eq!(row_of(&a, k, 1), row_of(&warm_start_point(&s2, &before), k, 1), "stage {k}");
        // row 2 is new: slack from its value at the point, multiplier mu / s
        let mut g = [0.0; 2];
        after.constraints(k, a.x(k), a.u(k), &mut g);
        let (slack, lam) = row_of(&a, k, 2).unwrap();
        assert_eq!(slack, (-g[1]).max(push), "stage {k}");
        assert!((lam * slack - Settings::default().mu_init_warm).abs() < 1e-15, "stage {k}: {lam}");
    }
}

#[test]
fn shift_passes_each_row_to_the_same_row_one_stage_earlier() {
    // even stages list the disks forwards, odd ones backwards
    let p = Disks::new().with_rows(vec![vec![0, 1, 2], vec![2, 1, 0]]);
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    assert_eq!(s.solve(&p).status, Status::Optimal);
    let old: Vec<Vec<(f64, f64)>> = (0..=p.n).map(|k| (0..3).map(|id| row_of(&s, k, id).unwrap()).collect()).collect();
    s.shift();
    for k in 0..p.n {
        assert_eq!(s.row_ids(k), if k % 2 == 0 { &[0, 1, 2] } else { &[2, 1, 0] });
        for id in 0..3 {
            assert_eq!(row_of(&s, k, id).unwrap(), old[k + 1][id as usize], "stage {k}, row {id}");
        }
    }
}

#[test]
fn more_rows_than_the_solver_was_sized_for_do_not_fit() {
    let p = Disks::new().with_rows(vec![vec![0]]);
    // sized for the largest shape: every disk
    let s = Solver::new(&p, Settings::default()).unwrap();
    assert!(s.fits(&Disks::new()));
    let mut more = Disks::new();
    more.disks.push(([5.0, 5.0], 0.1));
    more.rows = vec![vec![0, 1, 2, 3]];
    assert!(!s.fits(&more));
    let mut s = s;
    assert_eq!(s.solve(&more).status, Status::NumericalError);
}

#[test]
fn a_refused_solve_leaves_rows_a_later_warm_start_can_read() {
    let (p, mut s) = solved();
    // an empty box on the controls is refused while the rows are being laid out
    let bad = Disks { vmax: -1.0, ..p.with_rows(vec![vec![1]]) };
    assert_eq!(s.solve_warm(&bad).status, Status::NumericalError);
    // then other rows again: a warm start (a cold one, with no iterate left) solves it
    let q = p.with_rows(vec![vec![2, 0]]);
    assert_eq!(s.solve_warm(&q).status, Status::Optimal);
    let mut cold = Solver::new(&p, Settings::default()).unwrap();
    assert_eq!(cold.solve(&q).status, Status::Optimal);
    for k in 0..=p.n {
        for (a, b) in s.x(k).iter().zip(cold.x(k)) {
            assert!((a - b).abs() < 1e-6, "stage {k}: {a} vs {b}");
        }
    }
}
