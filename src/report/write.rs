//! Writing a suite's results into a directory: one JSON per run, its map and time plots,
//! `results.jsonl` (metrics, one line per run), `table.txt`/`table.json` and `report.html`.

use super::html::{report, Section};
use super::{map::map_svg, map::overlay_svg, plot::speed_and_heading};
use crate::nav::metrics::{format_table, table, TableRow};
use crate::nav::run::RunResult;
use std::path::{Path, PathBuf};

/// Groups results by suite (first-seen order) and returns, per suite, Table I over the
/// `planners` (in that order; planners not given are appended in first-seen order).
pub fn tables<'a>(results: &'a [RunResult], planners: &[String]) -> Vec<(String, Vec<TableRow>, Vec<&'a RunResult>)> {
    let mut suites: Vec<String> = Vec::new();
    for r in results {
        if !suites.contains(&r.metrics.suite) {
            suites.push(r.metrics.suite.clone());
        }
    }
    suites
        .into_iter()
        .map(|s| {
            let runs: Vec<&RunResult> = results.iter().filter(|r| r.metrics.suite == s).collect();
            let mut names: Vec<String> = planners.to_vec();
            for r in &runs {
                if !names.contains(&r.metrics.planner) {
                    names.push(r.metrics.planner.clone());
                }
            }
            names.retain(|p| runs.iter().any(|r| &r.metrics.planner == p));
            (s, table(&names, &runs), runs)
        })
        .collect()
}

/// Table I of every suite as text, with a heading line per suite.
pub fn tables_text(t: &[(String, Vec<TableRow>, Vec<&RunResult>)]) -> String {
    t.iter().map(|(s, rows, _)| format!("Table I: {s}\n{}", format_table(rows))).collect::<Vec<_>>().join("\n")
}

fn safe(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' }).collect()
}

/// Where a run's files go: `<kind>/<suite>/<planner>/<scenario>.<ext>`.
pub fn run_path(out: &Path, kind: &str, r: &RunResult, ext: &str) -> PathBuf {
    let suite = if r.metrics.suite.is_empty() { "files".to_string() } else { safe(&r.metrics.suite) };
    out.join(kind).join(suite).join(safe(&r.metrics.planner)).join(format!("{}.{ext}", safe(&r.metrics.scenario)))
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Per-run files (JSON, map, plots), and per scenario an overlay of every planner's path
/// (`overlays/<suite>/<scenario>.svg`).
pub fn write_runs(out: &Path, results: &[RunResult], margin: f64, vx: [f64; 2]) -> Result<(), String> {
    for r in results {
        let json = serde_json::to_string(r).map_err(|e| format!("serialising a run: {e}"))?;
        write(&run_path(out, "runs", r, "json"), &json)?;
        write(&run_path(out, "maps", r, "svg"), &map_svg(r, margin, 600.0))?;
        write(&run_path(out, "plots", r, "svg"), &speed_and_heading(r, vx, 600.0, 180.0))?;
    }
    for group in by_scenario(results) {
        let first = group[0];
        let suite = if first.metrics.suite.is_empty() { "files".to_string() } else { safe(&first.metrics.suite) };
        let path = out.join("overlays").join(suite).join(format!("{}.svg", safe(&first.metrics.scenario)));
        write(&path, &overlay_svg(&group, margin, 600.0))?;
    }
    Ok(())
}

/// Runs grouped by (suite, scenario), in first-seen order.
pub fn by_scenario(results: &[RunResult]) -> Vec<Vec<&RunResult>> {
    let mut groups: Vec<Vec<&RunResult>> = Vec::new();
    for r in results {
        match groups.iter_mut().find(|g| g[0].metrics.suite == r.metrics.suite && g[0].metrics.scenario == r.metrics.scenario) {
            Some(g) => g.push(r),
            None => groups.push(vec![r]),
        }
    }
    groups
}

/// Summary files: `results.jsonl`, `table.txt`, `table.json`, `report.html`.
pub fn write_summary(out: &Path, results: &[RunResult], planners: &[String], notes: &[String], margin: f64, vx: [f64; 2]) -> Result<(), String> {
    let lines: Vec<String> = results.iter().map(|r| serde_json::to_string(&r.metrics).expect("metrics serialise")).collect();
    write(&out.join("results.jsonl"), &(lines.join("\n") + "\n"))?;
    let t = tables(results, planners);
    write(&out.join("table.txt"), &tables_text(&t))?;
    let json: Vec<serde_json::Value> = t.iter().map(|(s, rows, _)| serde_json::json!({"suite": s, "rows": rows})).collect();
    write(&out.join("table.json"), &serde_json::to_string_pretty(&json).expect("tables serialise"))?;
    let sections: Vec<Section> = t
        .into_iter()
        .map(|(s, rows, runs)| Section { title: format!("Suite {s}"), table: rows, runs })
        .collect();
    write(&out.join("report.html"), &report("lipmpc navigation report", notes, &sections, margin, vx))
}

/// Reads every run JSON under `dir/runs` (recursively).
pub fn read_runs(dir: &Path) -> Result<Vec<RunResult>, String> {
    let root = dir.join("runs");
    if !root.is_dir() {
        return Err(format!("{}: no `runs` directory (not a `lipmpc navigate --out` directory?)", dir.display()));
    }
    let mut files = Vec::new();
    let mut stack = vec![root];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).map_err(|e| format!("{}: {e}", d.display()))? {
            let p = e.map_err(|e| format!("{}: {e}", d.display()))?.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "json") {
                files.push(p);
            }
        }
    }
    files.sort();
    files.iter().map(|p| read_run(p)).collect()
}

/// Reads one run JSON (`dir/runs/SUITE/PLANNER/NAME.json`): metrics, scenario and trace.
pub fn read_run(path: &Path) -> Result<RunResult, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: not a run result: {e}", path.display()))
}
