//! Obstacles (circles and ellipses) and their barrier functions on the inflated shape (spec §2).
//!
//! Both barriers are quadratics in the CoM position `p`:
//! `h(p) = 1/2 (p - c)^T M (p - c) - k`, with `M = 2 I`, `k = (R + d)^2` for a circle and
//! `M = Rot(phi) diag(2 b'/a', 2 a'/b') Rot(-phi)`, `k = a' b'` for an ellipse (`a' = a + d`,
//! `b' = b + d`), which is the spec's `a' b' (ex^2/a'^2 + ey^2/b'^2 - 1)` expanded. So the
//! gradient is `M (p - c)` and the Hessian the constant `M`.

use crate::input::{self, Field, FieldError};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// Largest accepted radius or semi-axis (m).
pub const MAX_SIZE: f64 = 1e6;

/// An obstacle at its true size. JSON: `{"circle": {"center": [x, y], "radius": R}}` or
/// `{"ellipse": {"center": [x, y], "semi_axes": [a, b], "angle": phi}}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Obstacle {
    /// A disk of radius `radius` about `center`.
    Circle {
        /// Centre `[x, y]` (m), global frame.
        center: [f64; 2],
        /// Radius `R` (m), the true size (without the safety margin).
        radius: f64,
    },
    /// `a = semi_axes[0]` lies along the body x axis, rotated by `angle` from the global x axis.
    Ellipse {
        /// Centre `[x, y]` (m), global frame.
        center: [f64; 2],
        /// Semi-axes `[a, b]` (m), the true size: `a` along the body x axis, `b` across it.
        semi_axes: [f64; 2],
        /// Angle `phi` (rad) of the body x axis from the global x axis.
        angle: f64,
    },
}

impl Obstacle {
    /// Centre of the shape.
    pub fn center(&self) -> [f64; 2] {
        match *self {
            Obstacle::Circle { center, .. } | Obstacle::Ellipse { center, .. } => center,
        }
    }

    /// Refuses non-finite data and non-positive sizes; `path` names the obstacle in messages
    /// (formatted only on refusal: the planner validates every cycle without allocating).
    pub fn validate(&self, path: &str) -> Result<(), FieldError> {
        let fin = |field: &str, x: f64| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(FieldError::new(format!("{path}.{field}"), "must be finite"))
            }
        };
        let pos = |field: &str, x: f64| {
            if !(x.is_finite() && x > 0.0) {
                Err(FieldError::new(format!("{path}.{field}"), format!("must be positive and finite, got {x}")))
            } else if x > MAX_SIZE {
                // its square (the barrier's constant) would overflow or swamp every other term
                Err(FieldError::new(format!("{path}.{field}"), format!("{x:e} exceeds {MAX_SIZE} m")))
            } else {
                Ok(())
            }
        };
        match *self {
            Obstacle::Circle { center, radius } => {
                fin("circle.center[0]", center[0])?;
                fin("circle.center[1]", center[1])?;
                pos("circle.radius", radius)
            }
            Obstacle::Ellipse { center, semi_axes, angle } => {
                fin("ellipse.center[0]", center[0])?;
                fin("ellipse.center[1]", center[1])?;
                pos("ellipse.semi_axes[0]", semi_axes[0])?;
                pos("ellipse.semi_axes[1]", semi_axes[1])?;
                fin("ellipse.angle", angle)
            }
        }
    }

    /// Reads one obstacle object; `path` is e.g. `obstacles[3]`.
    pub fn from_json(v: &Value, path: &str) -> Result<Self, FieldError> {
        let obj = input::object(v, path)?;
        if obj.len() != 1 {
            return Err(FieldError::new(path, "expected exactly one key, \"circle\" or \"ellipse\""));
        }
        let (key, body) = obj.iter().next().expect("one key");
        let here = input::join(path, key);
        let b = input::object(body, &here)?;
        let o = match key.as_str() {
            "circle" => Obstacle::Circle {
                center: input::vec2(input::required(b, &here, "center")?, &input::join(&here, "center"))?,
                radius: input::number(input::required(b, &here, "radius")?, &input::join(&here, "radius"))?,
            },
            "ellipse" => Obstacle::Ellipse {
                center: input::vec2(input::required(b, &here, "center")?, &input::join(&here, "center"))?,
                semi_axes: input::vec2(input::required(b, &here, "semi_axes")?, &input::join(&here, "semi_axes"))?,
                angle: input::number(input::required(b, &here, "angle")?, &input::join(&here, "angle"))?,
            },
            other => return Err(FieldError::new(path, format!("unknown obstacle kind \"{other}\" (expected \"circle\" or \"ellipse\")"))),
        };
        o.validate(path)?;
        Ok(o)
    }

    /// The two kinds of obstacle object [`Obstacle::from_json`] reads, with their fields.
    pub const KINDS: [Field; 2] = [
        Field { key: "circle", inner: &[Field::leaf("center"), Field::leaf("radius")] },
        Field { key: "ellipse", inner: &[Field::leaf("center"), Field::leaf("semi_axes"), Field::leaf("angle")] },
    ];

    /// Reads an array of obstacles; `path` is e.g. `obstacles`.
    pub fn list_from_json(v: &Value, path: &str) -> Result<Vec<Self>, FieldError> {
        let arr = v.as_array().ok_or_else(|| FieldError::new(path, format!("expected an array, found {}", input::kind(v))))?;
        arr.iter().enumerate().map(|(i, o)| Obstacle::from_json(o, &format!("{path}[{i}]"))).collect()
    }

    /// The barrier of this obstacle inflated by `margin` (`d >= 0`).
    pub fn barrier(&self, margin: f64) -> Barrier {
        match *self {
            Obstacle::Circle { center, radius } => {
                let rr = radius + margin;
                Barrier { center, m: [[2.0, 0.0], [0.0, 2.0]], k: rr * rr }
            }
            Obstacle::Ellipse { center, semi_axes, angle } => {
                let a = semi_axes[0] + margin;
                let b = semi_axes[1] + margin;
                let (sn, cs) = angle.sin_cos();
                // Rot(-phi) maps p - c to body coordinates: ex = c*dx + s*dy, ey = -s*dx + c*dy.
                let (da, db) = (2.0 * b / a, 2.0 * a / b);
                let m00 = da * cs * cs + db * sn * sn;
                let m11 = da * sn * sn + db * cs * cs;
                let m01 = (da - db) * cs * sn;
                Barrier { center, m: [[m00, m01], [m01, m11]], k: a * b }
            }
        }
    }
}

/// `h(p) = 1/2 (p - c)^T M (p - c) - k`: negative inside the inflated obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Barrier {
    /// Centre `c` of the obstacle (m).
    pub center: [f64; 2],
    /// The (constant) Hessian of `h`.
    pub m: [[f64; 2]; 2],
    /// The constant `k` (m^2): `(R + d)^2` for a circle, `a' b'` for an ellipse.
    pub k: f64,
}

impl Barrier {
    /// `h(p)`.
    pub fn value(&self, p: [f64; 2]) -> f64 {
        let g = self.gradient(p);
        let d = [p[0] - self.center[0], p[1] - self.center[1]];
        0.5 * (g[0] * d[0] + g[1] * d[1]) - self.k
    }

    /// `dh/dp = M (p - c)`.
    pub fn gradient(&self, p: [f64; 2]) -> [f64; 2] {
        let d = [p[0] - self.center[0], p[1] - self.center[1]];
        [self.m[0][0] * d[0] + self.m[0][1] * d[1], self.m[1][0] * d[0] + self.m[1][1] * d[1]]
    }

    /// `d2h/dp2 = M`.
    pub fn hessian(&self) -> [[f64; 2]; 2] {
        self.m
    }

    /// Eigenvalues `(low, high)` of `M`: `h` grows at least as `low/2 |p - c|^2` and its
    /// gradient at most as `high |p - c|`.
    fn curvature(&self) -> (f64, f64) {
        let [[a, b], [_, d]] = self.m;
        let (mean, half) = (0.5 * (a + d), (0.25 * (a - d) * (a - d) + b * b).sqrt());
        (mean - half, mean + half)
    }

    /// The distances `|p - c|` of the points within `radius` of `q`.
    fn distances(&self, q: [f64; 2], radius: f64) -> (f64, f64) {
        let d = (q[0] - self.center[0]).hypot(q[1] - self.center[1]);
        ((d - radius).max(0.0), d + radius)
    }

    /// Does `h(p) > 0` hold for every `p` within `radius` of `q`? (`h >= low/2 |p - c|^2 - k`.)
    pub fn clear_within(&self, q: [f64; 2], radius: f64) -> bool {
        let (low, _) = self.curvature();
        let (dlo, _) = self.distances(q, radius);
        low > 0.0 && 0.5 * low * dlo * dlo - self.k > 0.0
    }

    /// Does the DCBF row `h(p1) - (1 - gamma) h(p0) > 0` hold for every `p0` within `radius`
    /// of `q` and every `p1` within `step` of `p0`? Since `h(p1) >= h(p0) - |dh/dp(p0)| step`
    /// (`M` is positive definite), the row is at least
    /// `f(d) = gamma (low/2 d^2 - k) - high d step` at `d = |p0 - c|`: a convex function of
    /// `d`, whose least value over the distances in reach is tested.
    pub fn dcbf_holds_within(&self, q: [f64; 2], radius: f64, step: f64, gamma: f64) -> bool {
        let (low, high) = self.curvature();
        if !(low > 0.0) {
            return false;
        }
        let (dlo, dhi) = self.distances(q, radius);
        if !(dlo <= dhi && step >= 0.0 && gamma > 0.0) {
            return false;
        }
        let d = (high * step / (gamma * low)).clamp(dlo, dhi);
        gamma * (0.5 * low * d * d - self.k) - high * d * step > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// The spec's ellipse formula, written out literally.
    fn spec_ellipse(c: [f64; 2], ab: [f64; 2], phi: f64, d: f64, p: [f64; 2]) -> f64 {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        let ex = phi.cos() * dx + phi.sin() * dy;
        let ey = -phi.sin() * dx + phi.cos() * dy;
        let (a, b) = (ab[0] + d, ab[1] + d);
        a * b * (ex * ex / (a * a) + ey * ey / (b * b) - 1.0)
    }

    #[test]
    fn ellipse_matches_spec_formula() {
        let o = Obstacle::Ellipse { center: [6.0, 6.5], semi_axes: [0.9, 0.4], angle: 0.6 };
        let b = o.barrier(0.4);
        for p in [[6.0, 6.5], [7.3, 6.1], [0.0, 0.0], [5.2, 8.0]] {
            let want = spec_ellipse([6.0, 6.5], [0.9, 0.4], 0.6, 0.4, p);
            assert!((b.value(p) - want).abs() < 1e-12 * (1.0 + want.abs()), "{p:?}");
        }
        // The point on the inflated boundary along the rotated major axis has h = 0.
        let tip = [6.0 + 1.3 * 0.6f64.cos(), 6.5 + 1.3 * 0.6f64.sin()];
        assert!(b.value(tip).abs() < 1e-12);
    }

    #[test]
    fn equal_axes_give_the_circle() {
        let e = Obstacle::Ellipse { center: [1.0, 2.0], semi_axes: [0.5, 0.5], angle: 1.1 }.barrier(0.4);
        let c = Obstacle::Circle { center: [1.0, 2.0], radius: 0.5 }.barrier(0.4);
        for p in [[0.0, 0.0], [1.2, 2.3], [3.0, -1.0]] {
            assert!((e.value(p) - c.value(p)).abs() < 1e-12);
        }
        assert!(c.value([1.0, 2.9]).abs() < 1e-12);
    }

    #[test]
    fn gradient_matches_differences() {
        let b = Obstacle::Ellipse { center: [1.0, -2.0], semi_axes: [0.7, 0.3], angle: -0.4 }.barrier(0.2);
        let p = [0.3, -1.1];
        let g = b.gradient(p);
        let eps = 1e-6;
        for i in 0..2 {
            let mut hi = p;
            let mut lo = p;
            hi[i] += eps;
            lo[i] -= eps;
            let fd = (b.value(hi) - b.value(lo)) / (2.0 * eps);
            assert!((fd - g[i]).abs() < 1e-7);
        }
    }

    #[test]
    fn json_shape_and_refusals() {
        let v = json!([{"circle": {"center": [3.0, 2.5], "radius": 0.5}},
                       {"ellipse": {"center": [6.0, 6.5], "semi_axes": [0.9, 0.4], "angle": 0.6}}]);
        let list = Obstacle::list_from_json(&v, "obstacles").unwrap();
        let serde: Vec<Obstacle> = serde_json::from_value(v).unwrap();
        assert_eq!(list, serde);
        assert_eq!(list[0], Obstacle::Circle { center: [3.0, 2.5], radius: 0.5 });
        let bad = json!([{"circle": {"center": [3.0, 2.5], "radius": -0.5}}]);
        assert_eq!(Obstacle::list_from_json(&bad, "obstacles").unwrap_err().field, "obstacles[0].circle.radius");
        let bad = json!([{"square": {"center": [3.0, 2.5]}}]);
        assert_eq!(Obstacle::list_from_json(&bad, "obstacles").unwrap_err().field, "obstacles[0]");
        let bad = json!([{"ellipse": {"center": [3.0, 2.5], "semi_axes": [1.0, 0.0], "angle": 0}}]);
        assert_eq!(Obstacle::list_from_json(&bad, "obstacles").unwrap_err().field, "obstacles[0].ellipse.semi_axes[1]");
        let bad = json!([{"circle": {"center": [3.0, 2.5], "radius": 1e200}}]);
        assert_eq!(Obstacle::list_from_json(&bad, "obstacles").unwrap_err().to_string(), "obstacles[0].circle.radius: 1e200 exceeds 1000000 m");
        let bad = json!([{"ellipse": {"center": [3.0, 2.5], "semi_axes": [1.0, 0.5]}}]);
        assert_eq!(Obstacle::list_from_json(&bad, "obstacles").unwrap_err().field, "obstacles[0].ellipse.angle");
    }

    /// `KINDS` lists what the reader reads: a wrong type in any listed field is refused under its name.
    #[test]
    fn kinds_list_the_fields_read() {
        let good = json!({"circle": {"center": [3.0, 2.5], "radius": 0.5},
                          "ellipse": {"center": [6.0, 6.5], "semi_axes": [0.9, 0.4], "angle": 0.6}});
        for kind in Obstacle::KINDS {
            for f in kind.inner {
                let mut body = good[kind.key].clone();
                body[f.key] = json!("?");
                let e = Obstacle::from_json(&json!({ kind.key: body }), "o").unwrap_err();
                assert_eq!(e.field, format!("o.{}.{}", kind.key, f.key));
            }
        }
    }
}
