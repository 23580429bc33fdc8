//! The committed fuzz inputs (`fuzz/corpus/<target>/`, `fuzz/regressions/<target>/`) as
//! regression tests on stable: every file goes through the same check as its fuzz target
//! (`lipmpc::fuzzing`). A broken property fails the test, and so does a panic, also one the
//! planners contain with their own `catch_unwind` (counted by a panic hook, as libFuzzer's
//! aborts on it).

use lipmpc::fuzzing::{self, Verdict, Violation};
use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::sync::Once;

thread_local! {
    static PANICS: Cell<usize> = const { Cell::new(0) };
}

/// Counts panics per thread (each test runs on its own thread), then reports them as usual.
fn count_panics() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            PANICS.with(|p| p.set(p.get() + 1));
            default(info);
        }));
    });
}

fn inputs(target: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut files: Vec<PathBuf> = ["corpus", "regressions"]
        .iter()
        .filter_map(|d| std::fs::read_dir(root.join(d).join(target)).ok())
        .flatten()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

/// Runs `check` on every committed input of `target`; returns the verdicts for more asserts.
fn run(target: &str, check: fn(&[u8]) -> Result<Verdict, Violation>) -> Vec<Verdict> {
    count_panics();
    let files = inputs(target);
    assert!(!files.is_empty(), "no committed inputs for {target}");
    let mut failures = Vec::new();
    let mut verdicts = Vec::new();
    for f in &files {
        let data = std::fs::read(f).unwrap();
        let before = PANICS.with(Cell::get);
        let r = check(&data);
        let panics = PANICS.with(Cell::get) - before;
        match r {
            Err(v) => failures.push(format!("{}: {v}", f.display())),
            Ok(_) if panics > 0 => failures.push(format!("{}: {panics} contained panic(s)", f.display())),
            Ok(v) => verdicts.push(v),
        }
    }
    assert!(failures.is_empty(), "{} of {} inputs fail:\n{}", failures.len(), files.len(), failures.join("\n"));
    verdicts
}

/// The corpus exercises both ways out: refusals and answers.
fn assert_both(target: &str, verdicts: &[Verdict]) {
    let answered = verdicts.iter().filter(|v| matches!(v, Verdict::Answered(_))).count();
    assert!(answered > 0 && answered < verdicts.len(), "{target}: {answered} of {} inputs answered", verdicts.len());
}

#[test]
fn solve_json_corpus() {
    let v = run("solve_json", fuzzing::solve_json);
    assert_both("solve_json", &v);
}

#[test]
fn scenario_cycle_corpus() {
    let v = run("scenario_cycle", fuzzing::scenario_cycle);
    assert_both("scenario_cycle", &v);
}

#[test]
fn solver_stage_data_corpus() {
    let v = run("solver_stage_data", fuzzing::solver_stage_data);
    assert_both("solver_stage_data", &v);
}

/// The checks can fail: a plan with NaN, an `optimal` plan that violates a row.
#[test]
fn plan_check_rejects_nan_and_false_optimal() {
    use lipmpc::mpc::Plan;
    let good = Plan {
        status: stageipm::Status::Optimal,
        objective: 1.0,
        controls: vec![[0.0; 3]; 2],
        states: vec![[0.0; 5]; 3],
        iterations: 3,
        solve_time_s: 1e-4,
        max_violation: 0.0,
        fallback: false,
    };
    assert!(fuzzing::check_plan(&good, 2).is_ok());
    let mut nan = good.clone();
    nan.states[1][2] = f64::NAN;
    assert!(fuzzing::check_plan(&nan, 2).is_err());
    let false_optimal = Plan { max_violation: 1e-3, ..good.clone() };
    assert!(fuzzing::check_plan(&false_optimal, 2).is_err());
    assert!(fuzzing::check_plan(&good, 3).is_err(), "wrong length");
}
