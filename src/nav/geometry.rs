//! What the loop measures about obstacles: signed distances in metres (for the clearance
//! metric), membership (for `enter` and `collide`), and grown shapes.

pub use crate::obstacle::Obstacle as Shape;

/// Geometry of an obstacle shape beyond its barrier.
pub trait Geometry {
    /// The shape grown by `d` the spec's way (radius or both semi-axes plus `d`).
    fn grown(&self, d: f64) -> Shape;
    /// The spec's barrier of the shape as it is (no margin): negative strictly inside.
    fn barrier_value(&self, p: [f64; 2]) -> f64;
    /// Whether `p` is strictly inside the shape (its barrier value is negative).
    fn contains(&self, p: [f64; 2]) -> bool {
        self.barrier_value(p) < 0.0
    }
    /// Euclidean distance from `p` to the boundary, negative inside.
    fn signed_distance(&self, p: [f64; 2]) -> f64;
}

impl Geometry for Shape {
    fn grown(&self, d: f64) -> Shape {
        match *self {
            Shape::Circle { center, radius } => Shape::Circle {
                center,
                radius: radius + d,
            },
            Shape::Ellipse {
                center,
                semi_axes,
                angle,
            } => Shape::Ellipse {
                center,
                semi_axes: [semi_axes[0] + d, semi_axes[1] + d],
                angle,
            },
        }
    }

    fn barrier_value(&self, p: [f64; 2]) -> f64 {
        self.barrier(0.0).value(p)
    }

    fn signed_distance(&self, p: [f64; 2]) -> f64 {
        let e = body(self, p);
        match *self {
            Shape::Circle { radius, .. } => (e[0] * e[0] + e[1] * e[1]).sqrt() - radius,
            Shape::Ellipse {
                semi_axes: [a, b], ..
            } => {
                let d = ellipse_distance(a, b, e[0], e[1]);
                if e[0] * e[0] / (a * a) + e[1] * e[1] / (b * b) < 1.0 {
                    -d
                } else {
                    d
                }
            }
        }
    }
}

/// The point in the shape's body frame.
fn body(shape: &Shape, p: [f64; 2]) -> [f64; 2] {
    let c = shape.center();
    let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
    match *shape {
        Shape::Circle { .. } => [dx, dy],
        Shape::Ellipse { angle, .. } => {
            let (s, co) = angle.sin_cos();
            [co * dx + s * dy, -s * dx + co * dy]
        }
    }
}

/// Distance from `(x, y)` to the ellipse `x^2/a^2 + y^2/b^2 = 1`, by bisection on the
/// Lagrange parameter `t` of the closest point `(a^2 x/(t + a^2), b^2 y/(t + b^2))`
/// (the function below is monotone in `t > -min(a,b)^2`).
fn ellipse_distance(a: f64, b: f64, x: f64, y: f64) -> f64 {
    // Work in the first quadrant with a >= b.
    let (a, b, u, v) = if a >= b {
        (a, b, x.abs(), y.abs())
    } else {
        (b, a, y.abs(), x.abs())
    };
    let closest = if v > 0.0 {
        if u > 0.0 {
            let f = |t: f64| (a * u / (t + a * a)).powi(2) + (b * v / (t + b * b)).powi(2) - 1.0;
            let mut lo = -b * b + b * v;
            let mut hi = -b * b + (a * a * u * u + b * b * v * v).sqrt();
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid == lo || mid == hi {
                    break;
                }
                if f(mid) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let t = 0.5 * (lo + hi);
            [a * a * u / (t + a * a), b * b * v / (t + b * b)]
        } else {
            [0.0, b]
        }
    } else if a > b && u < (a * a - b * b) / a {
        let x0 = a * a * u / (a * a - b * b);
        [x0, b * (1.0 - (x0 / a).powi(2)).max(0.0).sqrt()]
    } else {
        [a, 0.0]
    };
    ((u - closest[0]).powi(2) + (v - closest[1]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_distances() {
        let c = Shape::Circle {
            center: [1.0, 1.0],
            radius: 0.5,
        };
        assert!((c.signed_distance([2.0, 1.0]) - 0.5).abs() < 1e-12);
        assert!((c.signed_distance([1.0, 1.0]) + 0.5).abs() < 1e-12);
        assert!(c.contains([1.2, 1.0]) && !c.contains([1.6, 1.0]));
        assert!((c.grown(0.4).signed_distance([2.0, 1.0]) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn ellipse_distance_matches_dense_sampling() {
        let e = Shape::Ellipse {
            center: [0.5, -0.2],
            semi_axes: [0.9, 0.4],
            angle: 0.6,
        };
        let pts = [
            [2.0, 1.0],
            [0.5, -0.2],
            [0.6, 0.0],
            [-1.0, 0.3],
            [0.5, 0.3],
            [3.0, -3.0],
            [0.9, 0.1],
        ];
        for p in pts {
            // brute force over the boundary
            let mut best = f64::INFINITY;
            for i in 0..200_000 {
                let s = i as f64 / 200_000.0 * std::f64::consts::TAU;
                let (bx, by) = (0.9 * s.cos(), 0.4 * s.sin());
                let (sn, cs) = 0.6f64.sin_cos();
                let q = [0.5 + cs * bx - sn * by, -0.2 + sn * bx + cs * by];
                best = best.min(((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt());
            }
            let d = e.signed_distance(p);
            assert!((d.abs() - best).abs() < 1e-4, "{p:?}: {d} vs {best}");
            assert_eq!(d < 0.0, e.contains(p), "{p:?}");
        }
    }

    #[test]
    fn ellipse_barrier_is_circle_form_when_round() {
        let e = Shape::Ellipse {
            center: [0.0, 0.0],
            semi_axes: [0.7, 0.7],
            angle: 1.0,
        };
        let c = Shape::Circle {
            center: [0.0, 0.0],
            radius: 0.7,
        };
        for p in [[0.1, 0.2], [1.0, -2.0]] {
            assert!((e.barrier_value(p) - c.barrier_value(p)).abs() < 1e-12);
        }
    }
}
