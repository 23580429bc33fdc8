//! The initial standing pose: the only place where `qpos` is written.
use super::controller::NBASE;
use super::digit::Side;
use super::model::Simulation;
use super::swing::{rot_error, rot_z};
use super::walker::{SimError, WalkParams};

/// Places the robot standing at `position`/`heading` by solving for root height and leg joints
/// so that both soles rest flat on the floor `stance_width` apart, under a CoM at height H.
/// This is initialisation: qpos is never written after it.
pub fn pose_standing(
    sim: &mut Simulation,
    params: &WalkParams,
    torso: usize,
    soles: [usize; 2],
    position: [f64; 2],
    heading: f64,
) -> Result<(), SimError> {
    let nv = sim.model().nv();
    {
        let q = sim.qpos_mut();
        q[0] = 0.0;
        q[1] = 0.0;
        q[2] = 1.04;
        q[3] = 1.0;
        q[4] = 0.0;
        q[5] = 0.0;
        q[6] = 0.0;
    }
    sim.forward();
    // Unknowns: root x, y, z (dofs 0..3) and the 12 leg joints (dofs 6..18; qpos 7..19).
    let (mut jp, mut jr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    let mut jc = vec![0.0; 3 * nv];
    for _ in 0..100 {
        let com = sim.subtree_com(torso);
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut err: Vec<f64> = Vec::new();
        for (f, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            let x = sim.site_xpos(soles[f]);
            let goal = [com[0], side.sign() * params.stance_width / 2.0, 0.0];
            sim.jac_site(soles[f], &mut jp, &mut jr);
            for k in 0..3 {
                rows.push(jp[k * nv..(k + 1) * nv].to_vec());
                err.push(goal[k] - x[k]);
            }
            let e = rot_error(&sim.site_xmat(soles[f]), &rot_z(0.0));
            for k in 0..3 {
                rows.push(jr[k * nv..(k + 1) * nv].to_vec());
                err.push(e[k]);
            }
        }
        sim.jac_subtree_com(torso, &mut jc);
        rows.push(jc[2 * nv..3 * nv].to_vec());
        err.push(params.com_height - com[2]);
        let norm: f64 = err.iter().map(|e| e * e).sum::<f64>().sqrt();
        if norm < 1e-9 {
            break;
        }
        // Columns used: root translation (0..3) and joints (6..nv); damped least squares.
        let cols: Vec<usize> = (0..3).chain(NBASE..nv).collect();
        let a = nalgebra::DMatrix::from_fn(rows.len(), cols.len(), |r, c| rows[r][cols[c]]);
        let b = nalgebra::DVector::from_vec(err);
        let lhs = a.transpose() * &a + nalgebra::DMatrix::identity(cols.len(), cols.len()) * 1e-6;
        let dx = lhs.lu().solve(&(a.transpose() * b)).ok_or_else(|| SimError("standing pose: singular IK".into()))?;
        let q = sim.qpos_mut();
        for (i, &c) in cols.iter().enumerate() {
            let qi = if c < 3 { c } else { c + 1 };
            q[qi] += dx[i];
        }
        sim.forward();
    }
    // Move the whole robot to the start position and heading (the pose above faces +x at the origin).
    let com = sim.subtree_com(torso);
    {
        let q = sim.qpos_mut();
        let (c, s) = (heading.cos(), heading.sin());
        let (rx, ry) = (q[0] - com[0], q[1] - com[1]);
        q[0] = position[0] + c * rx - s * ry;
        q[1] = position[1] + s * rx + c * ry;
        q[3] = (heading / 2.0).cos();
        q[6] = (heading / 2.0).sin();
        q[4] = 0.0;
        q[5] = 0.0;
    }
    for v in sim.qvel_mut() {
        *v = 0.0;
    }
    sim.forward();
    let lowest = soles.iter().map(|&s| sim.site_xpos(s)[2]).fold(f64::INFINITY, f64::min);
    if lowest.abs() > 1e-3 {
        return Err(SimError(format!("standing pose: soles {lowest} m off the floor")));
    }
    Ok(())
}
