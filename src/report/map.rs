//! The map of a run as SVG: true obstacles, their inflated safety regions (dashed), the CoM
//! path, the footsteps (left and right in two colours), the start and the goal.

use super::escape;
use crate::nav::geometry::{Geometry, Shape};
use crate::nav::plant::Foot;
use crate::nav::run::RunResult;
use std::fmt::Write;

const LEFT_COLOUR: &str = "#d62728";
const RIGHT_COLOUR: &str = "#2ca02c";
const PATH_COLOUR: &str = "#1f4e9c";

/// Bounding box `[xmin, ymin, xmax, ymax]` of what is drawn.
fn bounds(run: &RunResult, margin: f64) -> [f64; 4] {
    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    let mut add = |p: [f64; 2], r: f64| {
        b[0] = b[0].min(p[0] - r);
        b[1] = b[1].min(p[1] - r);
        b[2] = b[2].max(p[0] + r);
        b[3] = b[3].max(p[1] + r);
    };
    add(run.scenario.start.position, 0.5);
    add(run.scenario.goal, 0.6);
    for o in &run.scenario.obstacles {
        let r = match o.grown(margin) {
            Shape::Circle { radius, .. } => radius,
            Shape::Ellipse { semi_axes, .. } => semi_axes[0].max(semi_axes[1]),
        };
        add(o.center(), r);
    }
    for s in &run.trace.samples {
        add([s.com[0], s.com[2]], 0.2);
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

/// The map of one run; `margin` is the safety margin drawn as the dashed region. `px` is the
/// picture's width in pixels.
pub fn map_svg(run: &RunResult, margin: f64, px: f64) -> String {
    let [x0, y0, x1, y1] = bounds(run, margin);
    let (w, h) = (x1 - x0, y1 - y0);
    let scale = px / w;
    let title_h = 22.0;
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="0 0 {:.0} {:.0}" font-family="sans-serif" font-size="12">"#,
        px,
        h * scale + title_h,
        px,
        h * scale + title_h
    );
    let m = &run.metrics;
    let _ = write!(
        s,
        r#"<text x="4" y="15">{} · {} · {}</text>"#,
        escape(&m.scenario),
        escape(&m.planner),
        escape(&format!("{:?}", m.outcome).to_lowercase())
    );
    // world frame: x right, y up
    let _ = write!(
        s,
        r#"<g transform="translate(0 {:.3}) scale({:.5} {:.5}) translate({:.5} {:.5})">"#,
        title_h + h * scale,
        scale,
        -scale,
        -x0,
        -y0
    );
    let lw = 1.0 / scale; // one pixel in world units
    // grid every metre
    let _ = write!(s, r##"<g stroke="#eee" stroke-width="{lw:.5}">"##);
    for i in (x0.ceil() as i64)..=(x1.floor() as i64) {
        let _ = write!(s, r#"<line x1="{i}" y1="{y0:.3}" x2="{i}" y2="{y1:.3}"/>"#);
    }
    for i in (y0.ceil() as i64)..=(y1.floor() as i64) {
        let _ = write!(s, r#"<line x1="{x0:.3}" y1="{i}" x2="{x1:.3}" y2="{i}"/>"#);
    }
    s += "</g>";
    for o in &run.scenario.obstacles {
        shape_svg(&mut s, &o.grown(margin), &format!(r##"fill="#f4d9c6" fill-opacity="0.5" stroke="#c0504d" stroke-width="{:.5}" stroke-dasharray="{:.4} {:.4}""##, lw, 4.0 * lw, 3.0 * lw));
    }
    for o in &run.scenario.obstacles {
        shape_svg(&mut s, o, r##"fill="#555""##);
    }
    // planned paths (thin), then the executed CoM path
    for plan in &run.trace.plans {
        if plan.len() > 1 {
            let pts: Vec<String> = plan.iter().map(|p| format!("{:.3},{:.3}", p[0], p[1])).collect();
            let _ = write!(s, r##"<polyline points="{}" fill="none" stroke="#f0a030" stroke-opacity="0.5" stroke-width="{:.5}"/>"##, pts.join(" "), lw);
        }
    }
    let pts: Vec<String> = run.trace.samples.iter().map(|p| format!("{:.3},{:.3}", p.com[0], p.com[2])).collect();
    let _ = write!(s, r#"<polyline points="{}" fill="none" stroke="{PATH_COLOUR}" stroke-width="{:.5}"/>"#, pts.join(" "), 2.0 * lw);
    for f in &run.trace.footsteps {
        let colour = if f.foot == Foot::Left { LEFT_COLOUR } else { RIGHT_COLOUR };
        let _ = write!(s, r#"<circle cx="{:.3}" cy="{:.3}" r="{:.4}" fill="{colour}"/>"#, f.position[0], f.position[1], 2.5 * lw);
    }
    let st = run.scenario.start.position;
    let _ = write!(s, r##"<rect x="{:.3}" y="{:.3}" width="{:.3}" height="{:.3}" fill="#000"/>"##, st[0] - 4.0 * lw, st[1] - 4.0 * lw, 8.0 * lw, 8.0 * lw);
    let g = run.scenario.goal;
    let _ = write!(s, r##"<circle cx="{:.3}" cy="{:.3}" r="0.5" fill="none" stroke="#7a2" stroke-width="{:.5}"/><circle cx="{:.3}" cy="{:.3}" r="{:.4}" fill="#7a2"/>"##, g[0], g[1], lw, g[0], g[1], 4.0 * lw);
    s += "</g>";
    // legend
    let ly = title_h + h * scale - 8.0;
    let _ = write!(
        s,
        r##"<g font-size="10"><circle cx="10" cy="{ly:.0}" r="3" fill="{LEFT_COLOUR}"/><text x="16" y="{:.0}">left</text><circle cx="46" cy="{ly:.0}" r="3" fill="{RIGHT_COLOUR}"/><text x="52" y="{:.0}">right</text><line x1="86" y1="{ly:.0}" x2="100" y2="{ly:.0}" stroke="{PATH_COLOUR}" stroke-width="2"/><text x="104" y="{:.0}">CoM</text></g>"##,
        ly + 3.0,
        ly + 3.0,
        ly + 3.0
    );
    s += "</svg>";
    s
}
