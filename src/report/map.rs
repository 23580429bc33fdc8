//! Maps as SVG: true obstacles, their inflated safety regions (dashed), the CoM path, the
//! footsteps (left and right in two colours), the start and the goal; and an overlay of several
//! planners' paths on one scenario.

use super::escape;
use crate::nav::geometry::{Geometry, Shape};
use crate::nav::plant::Foot;
use crate::nav::run::RunResult;
use std::fmt::Write;

const LEFT_COLOUR: &str = "#d62728";
const RIGHT_COLOUR: &str = "#2ca02c";
const PATH_COLOUR: &str = "#1f4e9c";
/// Path colours of the overlay, one per planner in order.
const OVERLAY_COLOURS: [&str; 6] = ["#1f4e9c", "#e07b00", "#7b3294", "#008b8b", "#b8860b", "#555"];

/// Bounding box `[xmin, ymin, xmax, ymax]` of what is drawn.
fn bounds(runs: &[&RunResult], margin: f64) -> [f64; 4] {
    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    let mut add = |p: [f64; 2], r: f64| {
        b[0] = b[0].min(p[0] - r);
        b[1] = b[1].min(p[1] - r);
        b[2] = b[2].max(p[0] + r);
        b[3] = b[3].max(p[1] + r);
    };
    let sc = &runs[0].scenario;
    add(sc.start.position, 0.5);
    add(sc.goal, 0.6);
    for o in &sc.obstacles {
        let r = match o.grown(margin) {
            Shape::Circle { radius, .. } => radius,
            Shape::Ellipse { semi_axes, .. } => semi_axes[0].max(semi_axes[1]),
        };
        add(o.center(), r);
    }
    for run in runs {
        for s in &run.trace.samples {
            add([s.com[0], s.com[2]], 0.2);
        }
    }
    b
}

fn shape_svg(out: &mut String, s: &Shape, style: &str) {
    match *s {
        Shape::Circle { center, radius } => {
            let _ = write!(out, r#"<circle cx="{:.4}" cy="{:.4}" r="{:.4}" {style}/>"#, center[0], center[1], radius);
        }
        Shape::Ellipse { center, semi_axes, angle } => {
            let _ = write!(
                out,
                r#"<ellipse cx="0" cy="0" rx="{:.4}" ry="{:.4}" transform="translate({:.4} {:.4}) rotate({:.4})" {style}/>"#,
                semi_axes[0],
                semi_axes[1],
                center[0],
                center[1],
                angle.to_degrees()
            );
        }
    }
}

fn polyline(s: &mut String, pts: impl Iterator<Item = [f64; 2]>, style: &str) {
    let pts: Vec<String> = pts.map(|p| format!("{:.3},{:.3}", p[0], p[1])).collect();
    if pts.len() > 1 {
        let _ = write!(s, r#"<polyline points="{}" fill="none" {style}/>"#, pts.join(" "));
    }
}

/// Draws `runs` (all on the first run's scenario). `detail`: footsteps and the planner's
/// predicted paths (one run) rather than one coloured path per run (overlay).
fn draw(runs: &[&RunResult], margin: f64, px: f64, title: &str, detail: bool) -> String {
    let [x0, y0, x1, y1] = bounds(runs, margin);
    let (w, h) = (x1 - x0, y1 - y0);
    let scale = px / w;
    let title_h = 22.0;
    let legend_h = 16.0;
    let total_h = h * scale + title_h + legend_h;
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{px:.0}" height="{total_h:.0}" viewBox="0 0 {px:.0} {total_h:.0}" font-family="sans-serif" font-size="12"><rect width="100%" height="100%" fill="white"/>"#
    );
    let _ = write!(s, r#"<text x="4" y="15">{}</text>"#, escape(title));
    // world frame: x right, y up
    let _ = write!(
        s,
        r#"<g transform="translate(0 {:.3}) scale({scale:.5} {:.5}) translate({:.5} {:.5})">"#,
        title_h + h * scale,
        -scale,
        -x0,
        -y0
    );
    let lw = 1.0 / scale; // one pixel in world units
    let _ = write!(s, r##"<g stroke="#eee" stroke-width="{lw:.5}">"##);
    for i in (x0.ceil() as i64)..=(x1.floor() as i64) {
        let _ = write!(s, r#"<line x1="{i}" y1="{y0:.3}" x2="{i}" y2="{y1:.3}"/>"#);
    }
    for i in (y0.ceil() as i64)..=(y1.floor() as i64) {
        let _ = write!(s, r#"<line x1="{x0:.3}" y1="{i}" x2="{x1:.3}" y2="{i}"/>"#);
    }
    s += "</g>";
    let sc = &runs[0].scenario;
    let dashed = format!(
        r##"fill="#f4d9c6" fill-opacity="0.5" stroke="#c0504d" stroke-width="{lw:.5}" stroke-dasharray="{:.4} {:.4}""##,
        4.0 * lw,
        3.0 * lw
    );
    for o in &sc.obstacles {
        shape_svg(&mut s, &o.grown(margin), &dashed);
    }
    for o in &sc.obstacles {
        shape_svg(&mut s, o, r##"fill="#555""##);
    }
    if detail {
        let run = runs[0];
        for plan in &run.trace.plans {
            polyline(&mut s, plan.iter().copied(), &format!(r##"stroke="#f0a030" stroke-opacity="0.6" stroke-width="{lw:.5}""##));
        }
        polyline(&mut s, run.trace.samples.iter().map(|p| [p.com[0], p.com[2]]), &format!(r#"stroke="{PATH_COLOUR}" stroke-width="{:.5}""#, 2.0 * lw));
        for f in &run.trace.footsteps {
            let colour = if f.foot == Foot::Left { LEFT_COLOUR } else { RIGHT_COLOUR };
            let _ = write!(s, r#"<circle cx="{:.3}" cy="{:.3}" r="{:.4}" fill="{colour}"/>"#, f.position[0], f.position[1], 2.5 * lw);
        }
    } else {
        for (i, run) in runs.iter().enumerate() {
            let c = OVERLAY_COLOURS[i % OVERLAY_COLOURS.len()];
            polyline(&mut s, run.trace.samples.iter().map(|p| [p.com[0], p.com[2]]), &format!(r#"stroke="{c}" stroke-width="{:.5}""#, 2.0 * lw));
        }
    }
    let st = sc.start.position;
    let _ = write!(s, r##"<rect x="{:.3}" y="{:.3}" width="{:.3}" height="{:.3}" fill="#000"/>"##, st[0] - 4.0 * lw, st[1] - 4.0 * lw, 8.0 * lw, 8.0 * lw);
    let g = sc.goal;
    let _ = write!(s, r##"<circle cx="{:.3}" cy="{:.3}" r="0.5" fill="none" stroke="#7a2" stroke-width="{lw:.5}"/><circle cx="{:.3}" cy="{:.3}" r="{:.4}" fill="#7a2"/>"##, g[0], g[1], g[0], g[1], 4.0 * lw);
    s += "</g>";
    // legend
    let ly = total_h - 6.0;
    s += r#"<g font-size="10">"#;
    if detail {
        let _ = write!(
            s,
            r##"<circle cx="10" cy="{:.0}" r="3" fill="{LEFT_COLOUR}"/><text x="16" y="{ly:.0}">left</text><circle cx="46" cy="{:.0}" r="3" fill="{RIGHT_COLOUR}"/><text x="52" y="{ly:.0}">right</text><line x1="86" y1="{:.0}" x2="100" y2="{:.0}" stroke="{PATH_COLOUR}" stroke-width="2"/><text x="104" y="{ly:.0}">CoM</text><line x1="134" y1="{:.0}" x2="148" y2="{:.0}" stroke="#f0a030" stroke-width="2"/><text x="152" y="{ly:.0}">planned</text>"##,
            ly - 3.0, ly - 3.0, ly - 3.0, ly - 3.0, ly - 3.0, ly - 3.0
        );
    } else {
        let mut x = 6.0;
        for (i, run) in runs.iter().enumerate() {
            let c = OVERLAY_COLOURS[i % OVERLAY_COLOURS.len()];
            let label = format!("{} ({})", run.metrics.planner, format!("{:?}", run.metrics.outcome).to_lowercase());
            let _ = write!(s, r#"<line x1="{x:.0}" y1="{:.0}" x2="{:.0}" y2="{:.0}" stroke="{c}" stroke-width="2"/><text x="{:.0}" y="{ly:.0}">{}</text>"#, ly - 3.0, x + 14.0, ly - 3.0, x + 18.0, escape(&label));
            x += 30.0 + 6.0 * label.len() as f64;
        }
    }
    s += "</g></svg>";
    s
}

/// The map of one run, `px` pixels wide; `margin` is the safety margin drawn dashed.
pub fn map_svg(run: &RunResult, margin: f64, px: f64) -> String {
    let m = &run.metrics;
    let title = format!("{} · {} · {}", m.scenario, m.planner, format!("{:?}", m.outcome).to_lowercase());
    draw(&[run], margin, px, &title, true)
}

/// Several runs of one scenario (e.g. one per planner) with their CoM paths in colours.
pub fn overlay_svg(runs: &[&RunResult], margin: f64, px: f64) -> String {
    draw(runs, margin, px, &runs[0].metrics.scenario, false)
}
