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
    /// Whether the foot is a stance foot: it then gets a wrench variable and its sole
    /// acceleration is constrained to `acc`.
    pub in_contact: bool,
}

/// Regularisation weights.
#[derive(Debug, Clone)]
pub struct Weights {
    /// Weight on the squared generalised accelerations.
    pub qdd: f64,
    /// Weight on the squared sole force components.
    pub force: f64,
    /// Weight on the squared sole moments about the horizontal axes (tilting moments).
    pub moment: f64,
    /// The sole's moment about the floor normal: a flat foot resists spinning only through
    /// friction at its corners, so it is kept smaller than the tilting moments.
    pub yaw_moment: f64,
    /// Weight on the squared actuated joint torques.
    pub torque: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights { qdd: 1e-4, force: 1e-6, moment: 1e-4, yaw_moment: 1e-4, torque: 1e-6 }
    }
}

/// The solved command.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Generalised accelerations (nv), floating base first.
    pub qdd: Vec<f64>,
    /// World-frame wrench [force, moment] at each sole site (left, right).
    pub wrench: [[f64; 6]; 2],
    /// Actuated-dof torques before clipping (nv - 6).
    pub tau: Vec<f64>,
}

/// Solves the weighted least squares with equality constraints. Only feet in contact carry a
/// wrench variable. The cost Hessian is positive definite (regularised), so the KKT system is
/// solved through a Cholesky factor and the Schur complement `C H^-1 C^T`.
/// `mass` is nv x nv row-major, `bias` the bias forces `h`.
pub fn solve(nv: usize, mass: &[f64], bias: &[f64], feet: [&Foot; 2], tasks: &[Task], w: &Weights) -> Result<Solution, String> {
    let active: Vec<usize> = (0..2).filter(|&f| feet[f].in_contact).collect();
    let nf = 6 * active.len();
    let n = nv + nf;
    let na = nv - NBASE;
    // Stack the weighted rows of every soft term into A x ≈ b; H = A^T W A, g = A^T W b.
    let ntask: usize = tasks.iter().map(|t| t.weight.iter().filter(|&&w| w != 0.0).count()).sum();
    let k = ntask + na;
    let mut a_mat = DMatrix::<f64>::zeros(k, n);
    let mut b_vec = DVector::<f64>::zeros(k);
    let mut r = 0;
    for t in tasks {
        for q in 0..t.acc.len() {
            let wr = t.weight[q];
            if wr == 0.0 {
                continue;
            }
            let sw = wr.sqrt();
            for j in 0..nv {
                a_mat[(r, j)] = sw * t.jac[q * nv + j];
            }
            b_vec[r] = sw * (t.acc[q] - t.bias[q]);
            r += 1;
        }
    }
    // Torque rows: M_a qdd - J_a^T f = -h_a.
    let st = w.torque.sqrt();
    for a in 0..na {
        let dof = NBASE + a;
        for j in 0..nv {
            a_mat[(r, j)] = st * mass[dof * nv + j];
        }
        for (kf, &f) in active.iter().enumerate() {
            for c in 0..6 {
                a_mat[(r, nv + 6 * kf + c)] = -st * feet[f].jac[c * nv + dof];
            }
        }
        b_vec[r] = -st * bias[dof];
        r += 1;
    }
    let mut h = a_mat.tr_mul(&a_mat);
    let g = a_mat.tr_mul(&b_vec);
    for i in 0..nv {
        h[(i, i)] += w.qdd;
    }
    for kf in 0..active.len() {
        for c in 0..6 {
            let i = nv + 6 * kf + c;
            h[(i, i)] += match c {
                0..=2 => w.force,
                5 => w.yaw_moment,
                _ => w.moment,
            };
        }
    }
    // Equality constraints: floating base (6), then zero acceleration of each stance sole (6 each).
    let m = NBASE + nf;
    let mut c = DMatrix::<f64>::zeros(m, n);
    let mut d = DVector::<f64>::zeros(m);
    for r in 0..NBASE {
        for j in 0..nv {
            c[(r, j)] = mass[r * nv + j];
        }
        for (k, &f) in active.iter().enumerate() {
            for q in 0..6 {
                c[(r, nv + 6 * k + q)] = -feet[f].jac[q * nv + r];
            }
        }
        d[r] = -bias[r];
    }
    for (k, &f) in active.iter().enumerate() {
        for q in 0..6 {
            let r = NBASE + 6 * k + q;
            for j in 0..nv {
                c[(r, j)] = feet[f].jac[q * nv + j];
            }
            d[r] = feet[f].acc[q] - feet[f].bias[q];
        }
    }
    // With H = L L^T and Z = L^-1 C^T: S = Z^T Z, lambda = S^-1 (Z^T L^-1 g - d),
    // x = L^-T (L^-1 g - Z lambda).
    let chol = h.cholesky().ok_or_else(|| "controller: cost Hessian not positive definite".to_string())?;
    let l = chol.l();
    let mut z = c.transpose();
    if !l.solve_lower_triangular_mut(&mut z) {
        return Err("controller: singular Cholesky factor".into());
    }
    let mut lg = g;
    l.solve_lower_triangular_mut(&mut lg);
    let schur = z.tr_mul(&z);
    let rhs = z.tr_mul(&lg) - &d;
    let lambda = match schur.clone().cholesky() {
        Some(sc) => sc.solve(&rhs),
        None => schur.lu().solve(&rhs).ok_or_else(|| "controller: dependent constraints".to_string())?,
    };
    let mut x = lg - z * lambda;
    l.tr_solve_lower_triangular_mut(&mut x);
    let qdd: Vec<f64> = x.rows(0, nv).iter().copied().collect();
    let mut wrench = [[0.0; 6]; 2];
    for (k, &f) in active.iter().enumerate() {
        for q in 0..6 {
            wrench[f][q] = x[nv + 6 * k + q];
        }
    }
    let mut tau = vec![0.0; na];
    for a in 0..na {
        let dof = NBASE + a;
        let mut t = bias[dof];
        for j in 0..nv {
            t += mass[dof * nv + j] * qdd[j];
        }
        for &f in &active {
            for q in 0..6 {
                t -= feet[f].jac[q * nv + dof] * wrench[f][q];
            }
        }
        tau[a] = t;
    }
    if qdd.iter().chain(tau.iter()).any(|v| !v.is_finite()) {
        return Err("controller: non-finite solution".into());
    }
    Ok(Solution { qdd, wrench, tau })
}

/// Whether a sole wrench (world frame, at the sole centre) has its centre of pressure within
/// `margin` of the foot's half-length and half-width, with the foot pressed on the floor and
/// the moment about the normal within what corner friction holds.
pub fn cop_inside(w: &[f64; 6], r: &[f64; 9], margin: f64) -> bool {
    // Rotate force and moment into the foot frame: v_local = R^T v.
    let local = |v: [f64; 3]| -> [f64; 3] {
        [
            r[0] * v[0] + r[3] * v[1] + r[6] * v[2],
            r[1] * v[0] + r[4] * v[1] + r[7] * v[2],
            r[2] * v[0] + r[5] * v[1] + r[8] * v[2],
        ]
    };
    let f = local([w[0], w[1], w[2]]);
    let m = local([w[3], w[4], w[5]]);
    if f[2] <= 1.0 {
        return false;
    }
    let (cx, cy) = (-m[1] / f[2], m[0] / f[2]);
    // Torsion a box sole can hold by corner friction (mu = 1), with a 4 cm effective radius.
    let spin_ok = m[2].abs() <= margin * 0.04 * f[2];
    spin_ok && cx.abs() <= margin * super::digit::FOOT_HALF[0] && cy.abs() <= margin * super::digit::FOOT_HALF[1]
}

/// Whether a sole force lies inside the friction cone of coefficient `mu`.
pub fn in_cone(w: &[f64; 6], mu: f64) -> bool {
    w[2] > 0.0 && w[0].hypot(w[1]) <= mu * w[2]
}

