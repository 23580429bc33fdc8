//! The global guide's path search (`Guide::plan`: grid A* and line-of-sight shortening) on every
//! map of the two suites: the work `lip-mpc-safe` adds to the first cycle of a run, and to any
//! cycle whose obstacles changed; and the same with the robot's heading and turn
//! (`Guide::plan_turning`, what lip-mpc-safe calls: where the path leaves behind the robot, a
//! walk it can follow) on the suites and on 40 random maps (`Scenario::random`, seeds 0-39).
//! `cargo bench --bench guide` (about 40 s).

use criterion::{BenchmarkId, Criterion};
use lipmpc::guide::{Guide, GuideParams};
use lipmpc::nav::safe::guide_turn_radius;
use lipmpc::params::{MpcParams, RobotParams};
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
    let params = GuideParams::default();
    // lip-mpc-safe's turn radius with the default parameters
    let radius = guide_turn_radius(&RobotParams::default(), &MpcParams::default());
    let random: Vec<Scenario> = (0..40).map(Scenario::random).collect();
    for suite in ["paper20", "cluttered20", "random"] {
        let maps = if suite == "random" {
            random.clone()
        } else {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenarios").join(suite);
            Scenario::load_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        };
        // one iteration plans every map of the suite once
        if suite != "random" {
            group.bench_function(BenchmarkId::new("plan all maps", suite), |b| {
                b.iter(|| {
                    for m in &maps {
                        black_box(Guide::plan(m.start.position, m.goal, &m.obstacles, MARGIN, &params));
                    }
                })
            });
        }
        group.bench_function(BenchmarkId::new("plan turning, all maps", suite), |b| {
            b.iter(|| {
                for m in &maps {
                    black_box(Guide::plan_turning(m.start.position, m.start.heading, radius, m.goal, &m.obstacles, MARGIN, &params));
                }
            })
        });
    }
    group.finish();
    c.final_summary();
}
