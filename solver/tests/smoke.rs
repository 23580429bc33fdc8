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
