//! Taking a step: the trial point along it, and the accepted point with its multipliers kept
//! within `kappa_Sigma` of `mu / s`.

use crate::workspace::Stage;
use super::eval::update_defects;

/// `kappa_Sigma` of IPOPT: keeps each row multiplier within a factor of `mu / s`.
const KAPPA_SIGMA: f64 = 1e10;

/// `z + alpha dz` and the slacks' trial values of one stage (`dx_0 = 0`: `x_0` stays fixed).
#[inline]
pub(super) fn set_stage_trial(st: &mut Stage, alpha: f64) {
    for (zt, (z, dz)) in st.z_trial.iter_mut().zip(st.z.iter().zip(&st.dz)) {
        *zt = z + alpha * dz;
    }
    let r = &mut st.rows;
    let m = r.m;
    let (s, ds, t, dt, soft) = (&r.s[..m], &r.ds[..m], &r.t[..m], &r.dt[..m], &r.soft[..m]);
    let (s_trial, t_trial) = (&mut r.s_trial[..m], &mut r.t_trial[..m]);
    if r.any_soft {
        for i in 0..m {
            s_trial[i] = s[i] + alpha * ds[i];
            t_trial[i] = if soft[i] { t[i] + alpha * dt[i] } else { 0.0 };
        }
    } else {
        for i in 0..m {
            s_trial[i] = s[i] + alpha * ds[i];
        }
        t_trial.fill(0.0);
    }
}

pub(super) fn accept_trial(stages: &mut [Stage], alpha: f64, alpha_d: f64, mu: f64) {
    for (k, st) in stages.iter_mut().enumerate() {
        std::mem::swap(&mut st.z, &mut st.z_trial);
        std::mem::swap(&mut st.fval, &mut st.fval_trial);
        st.cost = st.cost_trial;
        st.grow_ready = st.grow_at_trial;
        if st.grow_ready {
            std::mem::swap(&mut st.grow, &mut st.grow_trial);
        }
        st.grad_ready = st.grad_at_trial;
        if st.grad_ready {
            std::mem::swap(&mut st.grad, &mut st.grad_trial);
        }
        if k > 0 {
            for (pi, pi_new) in st.pi.iter_mut().zip(&st.pi_new) {
                *pi += alpha * (pi_new - *pi);
            }
        }
        let r = &mut st.rows;
        std::mem::swap(&mut r.g, &mut r.g_trial);
        std::mem::swap(&mut r.s, &mut r.s_trial);
        std::mem::swap(&mut r.t, &mut r.t_trial);
        let m = r.m;
        let (s, t, dlam, dzeta, soft) = (&r.s[..m], &r.t[..m], &r.dlam[..m], &r.dzeta[..m], &r.soft[..m]);
        let (lam, zeta) = (&mut r.lam[..m], &mut r.zeta[..m]);
        for i in 0..m {
            let l = lam[i] + alpha_d * dlam[i];
            lam[i] = kappa_clamp(l, s[i], mu);
            if soft[i] {
                let z = zeta[i] + alpha_d * dzeta[i];
                zeta[i] = kappa_clamp(z, t[i], mu);
            }
        }
    }
    update_defects(stages);
}

/// A row multiplier `l` of slack `s` kept within `[mu / (kappa s), kappa mu / s]`
/// (`KAPPA_SIGMA`). The bounds take two divisions; a product `l s` well inside
/// `[mu / kappa, kappa mu]` (a factor 2 from either end, far beyond rounding) shows `l` inside
/// them, so only a multiplier near a bound pays for them (the result is the same bits).
#[inline(always)]
fn kappa_clamp(l: f64, s: f64, mu: f64) -> f64 {
    let c = l * s;
    if c >= 2.0 * (mu / KAPPA_SIGMA) && c <= 0.5 * (KAPPA_SIGMA * mu) {
        l
    } else {
        l.clamp(mu / (KAPPA_SIGMA * s), KAPPA_SIGMA * mu / s)
    }
}

/// Copies the primal-dual point into its backup (`restore` false) or back from it (`restore`
/// true): polishing tries a point and keeps the one it started from when it does not improve.
pub(super) fn keep_point(stages: &mut [Stage], restore: bool) {
    let copy = |a: &mut [f64], b: &mut [f64]| if restore { a.copy_from_slice(b) } else { b.copy_from_slice(a) };
    for st in stages.iter_mut() {
        copy(&mut st.z, &mut st.z_bak);
        copy(&mut st.pi, &mut st.pi_bak);
        let r = &mut st.rows;
        copy(&mut r.s, &mut r.s_bak);
        copy(&mut r.lam, &mut r.lam_bak);
        copy(&mut r.t, &mut r.t_bak);
        copy(&mut r.zeta, &mut r.zeta_bak);
    }
}

#[cfg(test)]
mod tests {
    use super::{kappa_clamp, KAPPA_SIGMA};

    /// The clamp's shortcut returns the bits of the plain clamp everywhere, near either bound
    /// (within a few ulps and a factor 2 of it) as well as well inside and far outside.
    #[test]
    fn kappa_clamp_is_bitwise_the_plain_clamp() {
        let plain = |l: f64, s: f64, mu: f64| l.clamp(mu / (KAPPA_SIGMA * s), KAPPA_SIGMA * mu / s);
        let mut checked = 0;
        for &mu in &[1e-11, 3.7e-7, 1e-3, 0.9, 1e5] {
            for &s in &[1e-13, 2.2e-9, 0.013, 1.0, 7.5e3] {
                let (lo, hi) = (mu / (KAPPA_SIGMA * s), KAPPA_SIGMA * mu / s);
                let mut ls = vec![0.0, 1e-300, 1.0, 1e300, f64::INFINITY];
                for b in [lo, hi] {
                    for f in [0.25, 0.5, 0.999, 1.0, 1.001, 2.0, 4.0] {
                        ls.push(b * f);
                    }
                    let mut v = b;
                    for _ in 0..4 {
                        v = v.next_down();
                        ls.push(v);
                    }
                    v = b;
                    for _ in 0..4 {
                        v = v.next_up();
                        ls.push(v);
                    }
                }
                ls.push((lo * hi).sqrt());
                for l in ls {
                    assert_eq!(kappa_clamp(l, s, mu).to_bits(), plain(l, s, mu).to_bits(), "l {l:e} s {s:e} mu {mu:e}");
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 25 * 36);
    }
}
