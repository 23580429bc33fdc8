//! What the line search measures: the infeasibility `theta`, the barrier objective `phi` and
//! its slope, and the test of a trial point (L1 merit or IPOPT's filter).

use crate::dense::*;
use crate::settings::LineSearch;
use crate::solver::Solver;
use crate::workspace::Stage;

/// Filter margins and switching-condition exponents (IPOPT's defaults).
pub(super) const GAMMA_THETA: f64 = 1e-5;

pub(super) const GAMMA_PHI: f64 = 1e-8;

pub(super) const S_THETA: f64 = 1.1;

pub(super) const S_PHI: f64 = 2.3;

/// What a trial point of the line search is measured against.
pub(super) struct TrialReference {
    pub(super) theta0: f64,
    pub(super) phi0: f64,
    pub(super) dphi: f64,
    pub(super) merit0: f64,
    pub(super) dmerit: f64,
    pub(super) theta_max: f64,
    pub(super) theta_min: f64,
}

/// `theta = |c|_1` at the current point: the defects and the rows' residuals `g + s - t`.
pub(super) fn primal_l1(stages: &[Stage]) -> f64 {
    let mut sum = 0.0;
    for st in stages {
        for d in &st.defect[..st.nx_next] {
            sum += d.abs();
        }
        sum = add_rows_l1(sum, &st.rows, false);
    }
    sum
}

/// `sum + sum_i |g_i + s_i - t_i|` over one stage's rows, in row order.
#[inline]
pub(super) fn add_rows_l1(mut sum: f64, r: &crate::workspace::Rows, trial: bool) -> f64 {
    let m = r.m;
    let (g, s, t) = if trial { (&r.g_trial[..m], &r.s_trial[..m], &r.t_trial[..m]) } else { (&r.g[..m], &r.s[..m], &r.t[..m]) };
    for i in 0..m {
        sum += (g[i] + s[i] - t[i]).abs();
    }
    sum
}

/// The parts of the barrier objective `phi = cost + penalty - mu logs` at one point, which do
/// not depend on `mu`: those of an accepted trial point serve the next iteration's `phi0`.
#[derive(Clone, Copy, Debug)]
pub(super) struct BarrierParts {
    /// stage costs
    pub(super) cost: f64,
    /// elastic penalties `l1 t + l2 t^2 / 2`
    pub(super) penalty: f64,
    /// `sum ln s + sum ln t`
    pub(super) logs: f64,
    /// every slack positive (else `phi` is infinite)
    pub(super) interior: bool,
}

impl Default for BarrierParts {
    fn default() -> Self {
        BarrierParts { cost: 0.0, penalty: 0.0, logs: 0.0, interior: true }
    }
}

impl BarrierParts {
    pub(super) fn phi(&self, mu: f64) -> f64 {
        if self.interior { self.cost + self.penalty - mu * self.logs } else { f64::INFINITY }
    }
}

/// The barrier parts at the current point.
pub(super) fn barrier_parts(stages: &[Stage]) -> BarrierParts {
    let mut p = BarrierParts::default();
    let mut logs = LogSum::default();
    for st in stages {
        add_stage_barrier(&mut p, &mut logs, st, false);
    }
    p.logs = logs.total();
    p
}

/// Adds one stage's cost, elastic penalties and slacks (into `logs`) to `p`.
#[inline]
pub(super) fn add_stage_barrier(p: &mut BarrierParts, logs: &mut LogSum, st: &Stage, trial: bool) {
    p.cost += if trial { st.cost_trial } else { st.cost };
    let r = &st.rows;
    let m = r.m;
    let (s, t) = if trial { (&r.s_trial[..m], &r.t_trial[..m]) } else { (&r.s[..m], &r.t[..m]) };
    let (soft, l1, l2) = (&r.soft[..m], &r.l1[..m], &r.l2[..m]);
    for i in 0..m {
        logs.add(s[i]);
        p.interior &= s[i] > 0.0;
        if r.any_soft && soft[i] {
            let t = t[i];
            p.penalty += l1[i] * t + 0.5 * l2[i] * t * t;
            logs.add(t);
        }
    }
}

/// `sum ln v` as the logarithm of running products: one `ln` per few factors instead of one per
/// row (the logarithms were a tenth of a long-horizon solve, two per row and trial point). Each
/// product stays within `1e+-200` (a factor outside `1e+-100` takes its own `ln`), so it neither
/// overflows nor loses digits; a factor `<= 0` or NaN gives NaN or `-inf`, as its own `ln`
/// would (the caller's `interior` flag decides).
pub(super) struct LogSum {
    /// logarithms taken so far
    pub(super) sum: f64,
    /// product of the factors since (1 when none)
    pub(super) prod: f64,
}

impl Default for LogSum {
    fn default() -> Self {
        LogSum { sum: 0.0, prod: 1.0 }
    }
}

impl LogSum {
    const WIDE: f64 = 1e100;

    #[inline]
    pub(super) fn add(&mut self, v: f64) {
        if !(v > 1.0 / Self::WIDE && v < Self::WIDE) {
            self.sum += v.ln();
            return;
        }
        self.prod *= v;
        if !(self.prod > 1.0 / Self::WIDE && self.prod < Self::WIDE) {
            self.sum += self.prod.ln();
            self.prod = 1.0;
        }
    }

    pub(super) fn total(&self) -> f64 {
        self.sum + self.prod.ln()
    }
}

/// Derivative of the barrier objective along the step at the current point.
pub(super) fn barrier_slope(stages: &[Stage], mu: f64) -> f64 {
    let mut dphi = 0.0;
    for st in stages {
        dphi += dot(&st.grad, &st.dz);
        let r = &st.rows;
        let m = r.m;
        let (s, ds, t, dt) = (&r.s[..m], &r.ds[..m], &r.t[..m], &r.dt[..m]);
        let (soft, l1, l2) = (&r.soft[..m], &r.l1[..m], &r.l2[..m]);
        for i in 0..m {
            dphi -= mu * ds[i] / s[i];
            if soft[i] {
                dphi += (l1[i] + l2[i] * t[i] - mu / t[i]) * dt[i];
            }
        }
    }
    dphi
}

impl Solver {
    /// The line search's test of a trial point with infeasibility `theta` and barrier
    /// objective `phi` at step length `alpha` (merit: Armijo on the exact L1 merit; filter:
    /// IPOPT's switching condition, Armijo on `phi` or sufficient decrease against the filter).
    pub(super) fn acceptable_trial(&mut self, r: &TrialReference, alpha: f64, theta: f64, phi: f64) -> bool {
        let set = &self.settings;
        match set.line_search {
            LineSearch::Merit => {
                let merit = phi + self.nu * theta;
                merit.is_finite() && merit <= r.merit0 + set.armijo * alpha * r.dmerit.min(0.0) + 1e-14 * r.merit0.abs()
            }
            LineSearch::Filter => {
                if !(phi.is_finite() && theta <= r.theta_max) || self.filter.dominates(theta, phi) {
                    return false;
                }
                let switching = r.dphi < 0.0 && alpha * (-r.dphi).powf(S_PHI) > r.theta0.powf(S_THETA);
                if r.theta0 <= r.theta_min && switching {
                    // f-type: filter unchanged
                    phi <= r.phi0 + 1e-4 * alpha * r.dphi + 10.0 * f64::EPSILON * r.phi0.abs()
                } else if theta <= (1.0 - GAMMA_THETA) * r.theta0 || phi <= r.phi0 - GAMMA_PHI * r.theta0 {
                    self.filter.add((1.0 - GAMMA_THETA) * r.theta0, r.phi0 - GAMMA_PHI * r.theta0);
                    true
                } else {
                    false
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::LogSum;

    fn log_sum(values: &[f64]) -> f64 {
        let mut l = LogSum::default();
        for &v in values {
            l.add(v);
        }
        l.total()
    }

    #[test]
    fn log_sum_equals_the_sum_of_logarithms_over_the_whole_positive_range() {
        assert_eq!(log_sum(&[]), 0.0);
        let mut values = Vec::new();
        // slacks from 1e-300 to 1e300, in an order that drives the product both ways
        for e in (-300..=300).step_by(7) {
            values.push(10f64.powi(e));
            values.push(10f64.powi(-e / 2) * 3.7);
        }
        values.extend([f64::MIN_POSITIVE, 5e-324, f64::MAX, 1.0, 0.5, 2.0]);
        let exact: f64 = values.iter().map(|v| v.ln()).sum();
        let got = log_sum(&values);
        assert!((got - exact).abs() <= 1e-12 * exact.abs().max(1.0), "{got} vs {exact}");
        // many factors near 1e-3 (a converging solve's slacks): the product is flushed in time
        let small = vec![1.3e-3f64; 1000];
        let exact: f64 = small.iter().map(|v| v.ln()).sum();
        assert!((log_sum(&small) - exact).abs() <= 1e-10 * exact.abs());
    }

    #[test]
    fn log_sum_of_a_non_positive_or_nan_factor_is_not_finite() {
        assert_eq!(log_sum(&[1.0, 0.0, 2.0]), f64::NEG_INFINITY);
        assert!(log_sum(&[0.5, -1.0, 3.0]).is_nan());
        assert!(log_sum(&[0.5, f64::NAN]).is_nan());
        assert_eq!(log_sum(&[0.5, f64::INFINITY]), f64::INFINITY);
    }
}
