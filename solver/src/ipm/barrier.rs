//! The barrier parameter's rules beyond the monotone one: Mehrotra's centring from the affine
//! step, and the complementarity statistics of the adaptive rule.

use crate::workspace::Stage;

/// Smallest barrier parameter (IPOPT's `mu_min`): below it the row weights `Sigma` pass
/// 1e20 and the Newton steps are round-off.
pub(super) const MU_MIN: f64 = 1e-11;

/// Mehrotra's centring from the affine step in `ds, dlam, dt, dzeta`: the average
/// complementarity `mu_aff` after the longest steps to the boundary `(ap, ad)`, and
/// `mu = (mu_aff / mu_avg)^3 mu_avg` (at least `mu_min`). Stores the second-order
/// corrections of the corrector step.
pub(super) fn mehrotra_mu(stages: &mut [Stage], (ap, ad): (f64, f64), mu_min: f64) -> f64 {
    let (mut sum, mut sum_aff, mut cnt) = (0.0, 0.0, 0usize);
    for st in stages.iter_mut() {
        let r = &mut st.rows;
        let m = r.m;
        let (s, lam, ds, dlam) = (&r.s[..m], &r.lam[..m], &r.ds[..m], &r.dlam[..m]);
        let (t, zeta, dt, dzeta, soft) = (&r.t[..m], &r.zeta[..m], &r.dt[..m], &r.dzeta[..m], &r.soft[..m]);
        let (corr_s, corr_t) = (&mut r.corr_s[..m], &mut r.corr_t[..m]);
        for i in 0..m {
            sum += s[i] * lam[i];
            sum_aff += (s[i] + ap * ds[i]) * (lam[i] + ad * dlam[i]);
            corr_s[i] = ds[i] * dlam[i];
            cnt += 1;
            if soft[i] {
                sum += t[i] * zeta[i];
                sum_aff += (t[i] + ap * dt[i]) * (zeta[i] + ad * dzeta[i]);
                corr_t[i] = dt[i] * dzeta[i];
                cnt += 1;
            }
        }
    }
    if cnt == 0 || !(sum > 0.0) {
        return mu_min;
    }
    let (avg, avg_aff) = (sum / cnt as f64, (sum_aff / cnt as f64).max(0.0));
    let sigma = (avg_aff / avg).min(1.0).powi(3);
    (sigma * avg).max(mu_min)
}

pub(super) fn complementarity_stats(stages: &[Stage]) -> (f64, f64) {
    let (mut sum, mut cnt, mut min) = (0.0, 0usize, f64::INFINITY);
    for st in stages {
        let r = &st.rows;
        for i in 0..r.m {
            let c = r.s[i] * r.lam[i];
            sum += c;
            cnt += 1;
            min = min.min(c);
            if r.soft[i] {
                let c = r.t[i] * r.zeta[i];
                sum += c;
                cnt += 1;
                min = min.min(c);
            }
        }
    }
    if cnt == 0 {
        (0.0, 0.0)
    } else {
        (sum / cnt as f64, min)
    }
}
