//! The 1 kHz task-space controller: a contact-consistent inverse-dynamics weighted least
//! squares over [joint accelerations, foot wrenches]. Hard constraints: the floating-base rows
//! of the equations of motion and zero acceleration of each stance foot; soft tasks: CoM, torso
//! orientation, swing foot pose, small wrenches and torques. Torques follow from the actuated
//! rows, `tau = M_a qdd + h_a - J_a^T f`, clipped to the actuator limits.
use nalgebra::{DMatrix, DVector};

/// Number of floating-base coordinates.
pub const NBASE: usize = 6;

/// A linear task `J qdd + Jdot qd = a_des` with a weight.
pub struct Task<'a> {
    /// Row-major k x nv Jacobian.
    pub jac: &'a [f64],
    /// `Jdot qd`, k entries.
    pub bias: &'a [f64],
    /// Desired task acceleration, k entries.
    pub acc: &'a [f64],
    /// One weight per row.
    pub weight: &'a [f64],
}

/// One foot's contact description for the solve.
pub struct Foot<'a> {
    /// Row-major 6 x nv Jacobian of the sole site: translation rows then rotation rows.
    pub jac: &'a [f64],
    /// `Jdot qd` of the sole (6).
    pub bias: &'a [f64],
    /// Desired sole acceleration when in contact (6), e.g. damping of residual slip.
    pub acc: &'a [f64],
    pub in_contact: bool,
}

/// Regularisation weights.
#[derive(Debug, Clone)]
pub struct Weights {
    pub qdd: f64,
    pub force: f64,
    pub moment: f64,
    pub torque: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights { qdd: 1e-4, force: 1e-6, moment: 1e-4, torque: 1e-6 }
    }
}

/// The solved command.
#[derive(Debug, Clone)]
pub struct Solution {
    pub qdd: Vec<f64>,
    /// World-frame wrench [force, moment] at each sole site (left, right).
    pub wrench: [[f64; 6]; 2],
    /// Actuated-dof torques before clipping (nv - 6).
    pub tau: Vec<f64>,
}

/// Solves the weighted least squares with equality constraints through its KKT system.
/// `mass` is nv x nv row-major, `bias` the bias forces `h`.
pub fn solve(nv: usize, mass: &[f64], bias: &[f64], feet: [&Foot; 2], tasks: &[Task], w: &Weights) -> Result<Solution, String> {
    let nf = 12;
    let n = nv + nf;
    let na = nv - NBASE;
    let mut h = DMatrix::<f64>::zeros(n, n);
    let mut g = DVector::<f64>::zeros(n);
    // Soft tasks on qdd.
    for t in tasks {
        let k = t.acc.len();
        for r in 0..k {
            let row = &t.jac[r * nv..(r + 1) * nv];
            let b = t.acc[r] - t.bias[r];
            let wr = t.weight[r];
            if wr == 0.0 {
                continue;
            }
            for i in 0..nv {
                if row[i] == 0.0 {
                    continue;
                }
                g[i] += wr * row[i] * b;
                for j in 0..nv {
                    h[(i, j)] += wr * row[i] * row[j];
                }
            }
        }
    }
    for i in 0..nv {
        h[(i, i)] += w.qdd;
    }
    for f in 0..2 {
        for c in 0..6 {
            let i = nv + 6 * f + c;
            h[(i, i)] += if c < 3 { w.force } else { w.moment };
        }
    }
    // Torque rows: M_a qdd - J_a^T f = -h_a, weighted.
    for a in 0..na {
        let dof = NBASE + a;
        let mut row = vec![0.0; n];
        row[..nv].copy_from_slice(&mass[dof * nv..(dof + 1) * nv]);
        for (fi, foot) in feet.iter().enumerate() {
            for c in 0..6 {
                row[nv + 6 * fi + c] = -foot.jac[c * nv + dof];
            }
        }
        let b = -bias[dof];
        for i in 0..n {
            if row[i] == 0.0 {
                continue;
            }
            g[i] += w.torque * row[i] * b;
            for j in 0..n {
                h[(i, j)] += w.torque * row[i] * row[j];
            }
        }
    }
    // Equality constraints: floating base (6), then per foot 6 rows (contact acceleration or zero wrench).
    let m = NBASE + 12;
    let mut c = DMatrix::<f64>::zeros(m, n);
    let mut d = DVector::<f64>::zeros(m);
    for r in 0..NBASE {
        for j in 0..nv {
            c[(r, j)] = mass[r * nv + j];
        }
        for (fi, foot) in feet.iter().enumerate() {
            for k in 0..6 {
                c[(r, nv + 6 * fi + k)] = -foot.jac[k * nv + r];
            }
        }
        d[r] = -bias[r];
    }
    for (fi, foot) in feet.iter().enumerate() {
        for k in 0..6 {
            let r = NBASE + 6 * fi + k;
            if foot.in_contact {
                for j in 0..nv {
                    c[(r, j)] = foot.jac[k * nv + j];
                }
                d[r] = foot.acc[k] - foot.bias[k];
            } else {
                c[(r, nv + 6 * fi + k)] = 1.0;
            }
        }
    }
    let mut kkt = DMatrix::<f64>::zeros(n + m, n + m);
    kkt.view_mut((0, 0), (n, n)).copy_from(&h);
    kkt.view_mut((n, 0), (m, n)).copy_from(&c);
    kkt.view_mut((0, n), (n, m)).copy_from(&c.transpose());
    // A tiny negative diagonal keeps the system solvable if constraints are redundant.
    for i in 0..m {
        kkt[(n + i, n + i)] = -1e-10;
    }
    let mut rhs = DVector::<f64>::zeros(n + m);
    rhs.rows_mut(0, n).copy_from(&g);
    rhs.rows_mut(n, m).copy_from(&d);
    let sol = kkt.lu().solve(&rhs).ok_or_else(|| "controller: singular KKT system".to_string())?;
    let qdd: Vec<f64> = sol.rows(0, nv).iter().copied().collect();
    let mut wrench = [[0.0; 6]; 2];
    for fi in 0..2 {
        for k in 0..6 {
            wrench[fi][k] = sol[nv + 6 * fi + k];
        }
    }
    let mut tau = vec![0.0; na];
    for a in 0..na {
        let dof = NBASE + a;
        let mut t = bias[dof];
        for j in 0..nv {
            t += mass[dof * nv + j] * qdd[j];
        }
        for (fi, foot) in feet.iter().enumerate() {
            for k in 0..6 {
                t -= foot.jac[k * nv + dof] * wrench[fi][k];
            }
        }
        tau[a] = t;
    }
    if qdd.iter().chain(tau.iter()).any(|v| !v.is_finite()) {
        return Err("controller: non-finite solution".into());
    }
    Ok(Solution { qdd, wrench, tau })
}
