//! The global guide's path search (`Guide::plan`: grid A* and line-of-sight shortening) on every
//! map of the two suites: the work `lip-mpc-safe` adds to the first cycle of a run, and to any
//! cycle whose obstacles changed. `cargo bench --bench guide` (about 20 s).

use criterion::{BenchmarkId, Criterion};
use lipmpc::guide::{Guide, GuideParams};
use lipmpc::scenario::Scenario;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

/// The planners' safety margin `d` (spec default).
const MARGIN: f64 = 0.4;

fn main() {
    let mut c = Criterion::default().configure_from_args();
    let mut group = c.benchmark_group("guide");
    group.sample_size(20).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(4));
    for suite in ["paper20", "cluttered20"] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenarios").join(suite);
        let maps = Scenario::load_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let params = GuideParams::default();
        // one iteration plans every map of the suite once
        group.bench_function(BenchmarkId::new("plan all maps", suite), |b| {
            b.iter(|| {
                for m in &maps {
                    black_box(Guide::plan(m.start.position, m.goal, &m.obstacles, MARGIN, &params));
                }
            })
        });
    }
    group.finish();
    c.final_summary();
}
