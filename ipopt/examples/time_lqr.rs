//! Times IPOPT on the test problems (N = 10 LQR, N = 20 disk avoidance): one-shot `solve`
//! (builds the NLP and the IPOPT handle each time) against a prepared `IpoptSolver` (built once).
//! Run: `cargo run --release -p stageipm-ipopt --example time_lqr [repeats]`

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use stageipm::StageProblem;
use stageipm_ipopt::{solve, IpoptOptions, IpoptSolver};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() -> Result<(), String> {
    let repeats: usize = match std::env::args().nth(1) {
        Some(s) => s.parse().map_err(|_| format!("repeats: expected a count, got {s:?}"))?,
        None => 200,
    };
    time("LQR N = 10, nx = 2, nu = 1", &common::lqr::Lqr::example(), repeats)?;
    time("disk avoidance N = 20, nx = 4, nu = 2, ng = 1", &common::DiskAvoid::example(), repeats)
}

fn time<P: StageProblem>(name: &str, p: &P, repeats: usize) -> Result<(), String> {
    let opts = IpoptOptions::default();
    let (mut oneshot, mut inner, mut iters) = (Vec::new(), Vec::new(), 0);
    for _ in 0..repeats {
        let t = Instant::now();
        let r = solve(p, None, None, &opts)?;
        oneshot.push(t.elapsed().as_secs_f64());
        inner.push(r.solve_time);
        iters = r.iterations;
    }
    let mut s = IpoptSolver::new(p, &opts)?;
    let mut prepared = Vec::new();
    for _ in 0..repeats {
        let t = Instant::now();
        s.solve(p, None, None)?;
        prepared.push(t.elapsed().as_secs_f64());
    }
    let ms = |v: f64| v * 1e3;
    println!("{name}: {iters} IPOPT iterations, median of {repeats}");
    println!("  one-shot solve():        {:.3} ms", ms(median(oneshot)));
    println!("  prepared solver.solve(): {:.3} ms", ms(median(prepared)));
    println!("  inside IpoptSolve:       {:.3} ms", ms(median(inner)));
    Ok(())
}
