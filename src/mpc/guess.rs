//! Cold-start guesses: the controls a solve starts from when there is no last plan, each rolled
//! out from `x_0`. The planner tries them in turn ([`cold_guesses`]), the first one alone when a
//! cycle needs only one ([`cold_guess`]).

use crate::lip::{Lip, Stance, NU, NX};
use crate::mpc::problem::bearing;
use crate::params::MpcParams;

/// How a cold-start guess turns.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Turn {
    /// towards the goal, within the turn-rate bound
    Towards,
    /// not at all
    Straight,
    /// at the largest rate, to the left (`+1`) or right (`-1`)
    Full(f64),
}

impl Turn {
    /// The heading change of one step from `x`.
    fn omega(self, goal: [f64; 2], x: &[f64; NX], mpc: &MpcParams) -> f64 {
        use std::f64::consts::PI;
        match self {
            Turn::Towards => {
                let (phi, _, _) = bearing(goal, x[0], x[2]);
                let err = (phi - x[4] + PI).rem_euclid(2.0 * PI) - PI;
                err.clamp(-mpc.turn_rate_max, mpc.turn_rate_max)
            }
            Turn::Straight => 0.0,
            Turn::Full(side) => side * mpc.turn_rate_max,
        }
    }
}

/// Cold-start guesses, each rolled out from `x0`: the walking one ([`walking_guess`]; first up to
/// [`WALKING_FIRST_MAX_HORIZON`], last beyond) and guesses whose feet are placed at
/// `f = p + kappa v / (beta s)`: `kappa = c - 1` keeps the CoM velocity (`v_{k+1} = v_k`),
/// `kappa = c` stops it, `kappa = 0` puts the foot under the CoM; the heading turns towards
/// the goal, stays, or turns at the largest rate either way. Several starts make it less
/// likely that a poor local optimum of the nonconvex problem (the heading term, the DCBF rows)
/// is returned; on the `paper20` states different ones win (near the goal the bearing swings
/// as the CoM passes it, and the optima are many).
pub fn cold_guesses(lip: &Lip, x0: &[f64; NX], stance: Stance, goal: [f64; 2], mpc: &MpcParams, out: &mut Vec<Vec<[f64; NU]>>) {
    let kinds = [
        (lip.c - 1.0, Turn::Towards),
        (lip.c - 1.0, Turn::Straight),
        (0.0, Turn::Towards),
        (0.0, Turn::Straight),
        (lip.c, Turn::Towards),
        (lip.c - 1.0, Turn::Full(1.0)),
        (lip.c - 1.0, Turn::Full(-1.0)),
    ];
    let n = kinds.len() + 4;
    out.resize(n, Vec::new());
    // the walking guess first up to WALKING_FIRST_MAX_HORIZON, last beyond
    let (walking, rest) = if walking_first(mpc) { (0, 1) } else { (n - 1, 0) };
    walking_guess(lip, x0, stance, goal, mpc, &mut out[walking]);
    let rest = &mut out[rest..rest + n - 1];
    for (g, &(kappa, turn)) in rest.iter_mut().zip(kinds.iter()) {
        guess(lip, x0, goal, mpc, kappa, turn, g);
    }
    // full-rate turns with the feet under the CoM, and every control zero (a generic NLP
    // solver's default start, far from the robot: it sometimes reaches another basin)
    guess(lip, x0, goal, mpc, 0.0, Turn::Full(1.0), &mut rest[kinds.len()]);
    guess(lip, x0, goal, mpc, 0.0, Turn::Full(-1.0), &mut rest[kinds.len() + 1]);
    let zero = &mut rest[kinds.len() + 2];
    zero.clear();
    zero.resize(mpc.horizon, [0.0; NU]);
}

/// Longest horizon whose first cold guess is the walking one ([`walking_guess`]); beyond it the
/// velocity-kept guess stays first and the walking one comes last. Over `examples/cold_sweep`'s
/// 325 closed-loop states the walking guess takes fewer iterations at every horizon, but on the
/// bench's problems only up to N = 5: from it N = 10 without obstacles takes 28 iterations
/// instead of 13, N = 20 with 8 obstacles 44 instead of 15, and N = 50 with 8 obstacles does not
/// converge in 200 (72), which the bench's warm solves from that point then inherit (README,
/// Against IPOPT).
pub const WALKING_FIRST_MAX_HORIZON: usize = 5;

pub(crate) fn walking_first(mpc: &MpcParams) -> bool {
    mpc.horizon <= WALKING_FIRST_MAX_HORIZON
}

/// The first of [`cold_guesses`]: [`walking_guess`] up to [`WALKING_FIRST_MAX_HORIZON`],
/// [`velocity_guess`] beyond.
pub fn cold_guess(lip: &Lip, x0: &[f64; NX], stance: Stance, goal: [f64; 2], mpc: &MpcParams, out: &mut Vec<[f64; NU]>) {
    if walking_first(mpc) {
        walking_guess(lip, x0, stance, goal, mpc, out);
    } else {
        velocity_guess(lip, x0, goal, mpc, out);
    }
}

/// A cold guess that walks and meets the speed rows: each step turns towards the
/// goal (within `Omega_max`) and places the foot where the next state's velocity, in the new
/// heading's frame, keeps the forward speed (clamped into `[vx_min, vx_max - speed_margin]`)
/// and the size of the lateral one (clamped into `[vy_min, vy_max]`) on the side the landing
/// foot asks (`u_k` the right foot: `lat_{k+1} > 0`; `u_0` is `stance`): the foot solves
/// `v_{k+1} = beta s (p_k - f_k) + c v_k` per axis. The side comes from the stance, not from
/// mirroring `lat_k` as until session 24: mirrored, a start at rest (`lat_0 = 0` mirrors to the left
/// foot's side) with the right foot landing, or one that sways the wrong way after a
/// disturbance, broke every lateral row of the rollout. A guess whose
/// states break those rows (the velocity kept in the world frame, the second guess) starts the
/// interior-point method far from its central path: over `examples/cold_sweep`'s 325
/// closed-loop states, 16.2 -> 14.7 iterations per cold solve at N = 3, 44.2 -> 36.0 at N = 10,
/// 170.8 -> 145.4 at N = 50 (README, Against IPOPT).
pub fn walking_guess(lip: &Lip, x0: &[f64; NX], stance: Stance, goal: [f64; 2], mpc: &MpcParams, out: &mut Vec<[f64; NU]>) {
    out.clear();
    let bs = lip.beta * lip.s;
    let mut x = *x0;
    for k in 0..mpc.horizon {
        let omega = Turn::Towards.omega(goal, &x, mpc);
        let (sn, cs) = (x[4] + omega).sin_cos();
        let (lon, lat) = (cs * x[1] + sn * x[3], -sn * x[1] + cs * x[3]);
        let lon_next = lon.clamp(mpc.vx[0], mpc.vx_max_planned());
        let lat_next = stance.at_step(k).lateral_side() * lat.abs().clamp(mpc.vy[0], mpc.vy[1]);
        let (vx_next, vy_next) = (cs * lon_next - sn * lat_next, sn * lon_next + cs * lat_next);
        let u = [x[0] + (lip.c * x[1] - vx_next) / bs, x[2] + (lip.c * x[3] - vy_next) / bs, omega];
        x = lip.step(&x, &u);
        out.push(u);
    }
}

/// The first of [`cold_guesses`] beyond [`WALKING_FIRST_MAX_HORIZON`] and the second up to it
/// (the first at every horizon until session 23): the CoM velocity kept in the world frame,
/// turning towards the goal. Its states break the speed rows wherever the heading
/// turns or the stance asks the lateral sway to flip.
pub fn velocity_guess(lip: &Lip, x0: &[f64; NX], goal: [f64; 2], mpc: &MpcParams, out: &mut Vec<[f64; NU]>) {
    guess(lip, x0, goal, mpc, lip.c - 1.0, Turn::Towards, out);
}

fn guess(lip: &Lip, x0: &[f64; NX], goal: [f64; 2], mpc: &MpcParams, kappa: f64, turn: Turn, out: &mut Vec<[f64; NU]>) {
    out.clear();
    let gain = kappa / (lip.beta * lip.s);
    let mut x = *x0;
    for _ in 0..mpc.horizon {
        let u = [x[0] + gain * x[1], x[2] + gain * x[3], turn.omega(goal, &x, mpc)];
        x = lip.step(&x, &u);
        out.push(u);
    }
}
