//! Time plots (SVG line charts) of a run: longitudinal speed and heading over time.

use super::escape;
use crate::nav::run::RunResult;
use std::fmt::Write;

/// "Nice" tick spacing for a range.
fn tick_step(span: f64) -> f64 {
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let n = raw / mag;
    mag * if n < 1.5 {
        1.0
    } else if n < 3.5 {
        2.0
    } else if n < 7.5 {
        5.0
    } else {
        10.0
    }
}

/// One line chart; `bands` are horizontal reference lines (e.g. speed limits).
pub fn line_chart(title: &str, unit: &str, t: &[f64], y: &[f64], bands: &[f64], w: f64, h: f64) -> String {
    let (ml, mr, mt, mb) = (48.0, 10.0, 20.0, 28.0);
    let (pw, ph) = (w - ml - mr, h - mt - mb);
    let t1 = t.iter().cloned().fold(0.0f64, f64::max).max(1e-3);
    let mut y0 = y.iter().chain(bands).cloned().fold(f64::INFINITY, f64::min);
    let mut y1 = y.iter().chain(bands).cloned().fold(f64::NEG_INFINITY, f64::max);
    if !y0.is_finite() || !y1.is_finite() {
        y0 = 0.0;
        y1 = 1.0;
    }
    if y1 - y0 < 1e-6 {
        y0 -= 0.5;
        y1 += 0.5;
    }
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let sx = |v: f64| ml + v / t1 * pw;
    let sy = |v: f64| mt + (y1 - v) / (y1 - y0) * ph;
    let mut s = String::new();
    let _ = write!(s, r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" font-family="sans-serif" font-size="10">"#);
    let _ = write!(s, r#"<text x="{ml}" y="13" font-size="12">{} ({})</text>"#, escape(title), escape(unit));
    let _ = write!(s, r##"<rect x="{ml}" y="{mt}" width="{pw:.1}" height="{ph:.1}" fill="none" stroke="#888"/>"##);
    let ts = tick_step(t1);
    let mut v = 0.0;
    while v <= t1 + 1e-9 {
        let x = sx(v);
        let _ = write!(s, r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#eee"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##, mt, mt + ph, mt + ph + 12.0, fmt_tick(v, ts));
        v += ts;
    }
    let _ = write!(s, r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">time (s)</text>"#, ml + pw / 2.0, h - 3.0);
    let ys = tick_step(y1 - y0);
    let mut v = (y0 / ys).ceil() * ys;
    while v <= y1 + 1e-9 {
        let yy = sy(v);
        let _ = write!(s, r##"<line x1="{ml}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}" stroke="#eee"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##, ml + pw, ml - 4.0, yy + 3.0, fmt_tick(v, ys));
        v += ys;
    }
    for b in bands {
        let _ = write!(s, r##"<line x1="{ml}" y1="{0:.1}" x2="{1:.1}" y2="{0:.1}" stroke="#c0504d" stroke-dasharray="4 3"/>"##, sy(*b), ml + pw);
    }
    let pts: Vec<String> = t.iter().zip(y).map(|(a, b)| format!("{:.1},{:.1}", sx(*a), sy(*b))).collect();
    let _ = write!(s, r##"<polyline points="{}" fill="none" stroke="#1f4e9c" stroke-width="1.5"/>"##, pts.join(" "));
    s += "</svg>";
    s
}

fn fmt_tick(v: f64, step: f64) -> String {
    let digits = if step >= 1.0 { 0 } else { (-step.log10().floor()) as usize };
    // no "-0.0" for a tick that is zero up to rounding
    let v = if v.abs() < 1e-9 * step { 0.0 } else { v };
    format!("{v:.digits$}")
}

/// Longitudinal speed (with the speed limits) and heading of a run, like the paper's Fig. 5:
/// one SVG with the two charts stacked, each `w x h`.
pub fn speed_and_heading(run: &RunResult, vx: [f64; 2], w: f64, h: f64) -> String {
    let t: Vec<f64> = run.trace.samples.iter().map(|s| s.t).collect();
    let v: Vec<f64> = run.trace.samples.iter().map(|s| s.forward_speed()).collect();
    let th: Vec<f64> = run.trace.samples.iter().map(|s| s.heading).collect();
    let top = line_chart("longitudinal speed", "m/s", &t, &v, &vx, w, h);
    let bottom = line_chart("heading", "rad", &t, &th, &[], w, h).replacen("<svg ", &format!("<svg y=\"{h:.0}\" "), 1);
    format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{:.0}">{top}{bottom}</svg>"#,
        2.0 * h
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round() {
        assert_eq!(tick_step(10.0), 2.0);
        assert_eq!(tick_step(0.9), 0.2);
        assert_eq!(tick_step(37.0), 5.0);
    }

    #[test]
    fn chart_is_one_svg_with_the_line() {
        let s = line_chart("v", "m/s", &[0.0, 1.0, 2.0], &[0.1, 0.5, 0.4], &[0.4, 0.8], 300.0, 150.0);
        assert!(s.starts_with("<svg") && s.ends_with("</svg>"));
        assert_eq!(s.matches("<polyline").count(), 1);
        assert_eq!(s.matches("stroke-dasharray").count(), 2);
    }
}
