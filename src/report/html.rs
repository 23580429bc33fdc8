//! One self-contained HTML page: Table I per suite, then every run's map and time plots.

use super::{escape, map::map_svg, map::overlay_svg, plot::speed_and_heading};
use crate::nav::metrics::TableRow;
use crate::nav::run::RunResult;
use std::fmt::Write;

/// A group of runs shown under one Table I (a suite directory, or all single files).
pub struct Section<'a> {
    /// Heading shown above the table (`Suite <name>` in the summary report).
    pub title: String,
    /// Table I of the runs: one row per planner.
    pub table: Vec<TableRow>,
    /// The runs, each drawn below the table as a map with its speed and heading plots.
    pub runs: Vec<&'a RunResult>,
}

fn opt(v: Option<f64>, d: usize) -> String {
    v.map_or("–".into(), |x| format!("{x:.d$}"))
}

fn table_html(rows: &[TableRow]) -> String {
    let mut s = String::from(
        "<table><tr><th>Planner</th><th>Runs</th><th>Finish</th><th>Violate</th><th>Enter</th><th>Collide</th>\
         <th>Enter at touchdowns</th><th>Fell</th><th>Planner errors</th><th>Mean time to goal (s)</th><th>Mean path (m)</th>\
         <th>Min clearance (m)</th><th>Min clearance, inflated (m)</th><th>Solve p50 (ms)</th>\
         <th>Solve p99 (ms)</th><th>Solve max (ms)</th><th>Cycle CPU p99 (ms)</th><th>Cycle CPU max (ms)</th>\
         <th>Iterations (mean / max)</th></tr>",
    );
    for r in rows {
        let c = r.cells();
        s += "<tr>";
        for cell in &c[..18] {
            let _ = write!(s, "<td>{}</td>", escape(cell));
        }
        let _ = write!(s, "<td>{} / {}</td></tr>", c[18], r.iterations_max);
    }
    s + "</table>"
}

/// The whole report. `notes` are lines shown under the title (settings, wall time, ...).
pub fn report(title: &str, notes: &[String], sections: &[Section], margin: f64, vx: [f64; 2]) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>{}</title><style>\
         body{{font-family:sans-serif;margin:1.5em;color:#222}} table{{border-collapse:collapse;margin:0.5em 0 1.5em}}\
         td,th{{border:1px solid #bbb;padding:3px 7px;text-align:right}} td:first-child,th:first-child{{text-align:left}}\
         th{{background:#f2f2f2}} .runs{{display:flex;flex-wrap:wrap;gap:14px}} .run{{border:1px solid #ddd;padding:6px}}\
         .run p{{margin:2px 0;font-size:12px;max-width:420px}} .fail{{color:#b00}}</style></head><body><h1>{}</h1>",
        escape(title),
        escape(title)
    );
    for n in notes {
        let _ = write!(s, "<p>{}</p>", escape(n));
    }
    s += "<p>Counts as in the paper's Table I: <b>finish</b> reached the goal; <b>violate</b> some planner cycle \
          returned no solution meeting every constraint; <b>enter</b> the CoM entered an inflated obstacle; \
          <b>collide</b> the robot touched a true obstacle (LIP world: the CoM inside the true obstacle grown by 0.2 m); \
          <b>enter at touchdowns</b> counts entries at the step ends only, the instants the DCBF constrains. Maps: grey true obstacles, dashed inflated regions, blue \
          CoM path, orange the planner's predicted paths, footsteps left red and right green, black square start, \
          green circle the goal tolerance.</p>";
    for sec in sections {
        let _ = write!(s, "<h2>{}</h2>{}", escape(&sec.title), table_html(&sec.table));
        // one picture per scenario with every planner's path, when there are several planners
        let mut scenarios: Vec<&str> = Vec::new();
        for r in &sec.runs {
            if !scenarios.contains(&r.metrics.scenario.as_str()) {
                scenarios.push(&r.metrics.scenario);
            }
        }
        if scenarios.len() < sec.runs.len() {
            s += "<h3>Paths by scenario</h3><div class=\"runs\">";
            for sc in &scenarios {
                let group: Vec<&RunResult> = sec.runs.iter().copied().filter(|r| r.metrics.scenario == *sc).collect();
                let _ = write!(s, "<div class=\"run\">{}</div>", overlay_svg(&group, margin, 420.0));
            }
            s += "</div><h3>Runs</h3>";
        }
        s += "<div class=\"runs\">";
        for run in &sec.runs {
            let m = &run.metrics;
            let _ = write!(s, "<div class=\"run\">{}", map_svg(run, margin, 420.0));
            let status = match &m.reason {
                Some(r) => format!("<p class=\"fail\">{}</p>", escape(r)),
                None => String::new(),
            };
            let _ = write!(
                s,
                "{status}<p>path {:.2} m · time {} · clearance {} m (inflated {} m) · violating cycles {}/{} · solve p50 {:.3} ms, max {:.3} ms</p>",
                m.path_length,
                m.time_to_goal.map_or("–".into(), |t| format!("{t:.1} s")),
                opt(m.min_clearance, 3),
                opt(m.min_clearance_inflated, 3),
                m.violating_cycles,
                m.cycles,
                m.solve_time_p50 * 1e3,
                m.solve_time_max * 1e3
            );
            s += "<div>";
            s += &speed_and_heading(run, vx, 420.0, 140.0);
            s += "</div></div>";
        }
        s += "</div>";
    }
    s + "</body></html>"
}
