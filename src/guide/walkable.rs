//! A path the robot can walk as it is: forward only, turning on circles no tighter than its own
//! (a hybrid A* search over position and heading).
//!
//! Why: the LIP-MPC's robot walks forward at `vx_min` or more and turns at most `Omega_max` per
//! step. The grid path bends on the spot; where it leaves behind the robot, or turns back within
//! a metre, the robot cannot follow it, and the turn it makes instead can carry it into a pocket
//! between touching obstacles, facing a wall with no room to turn (random maps of session 28).

use super::{Grid, MEMO_CELLS};
use std::cmp::{Ordering, Reverse};
use std::collections::{BinaryHeap, HashMap, HashSet};
use std::f64::consts::PI;

/// Heading bins of the search (5 degrees).
const HEADINGS: i32 = 72;

/// Curvatures of the motion primitives, in units of `1 / radius`: full and half turns either
/// way, and straight on.
const CURVATURES: [f64; 5] = [-1.0, -0.5, 0.0, 0.5, 1.0];

/// A primitive's cost over its length: `1 + TURN_COST |kappa| radius` (a straight step costs
/// its length): among walks of equal length the search takes the one that turns least, not
/// one that zigzags between the primitives.
const TURN_COST: f64 = 0.1;

/// The estimate of what is left weighs this much in the search's order (weighted A*: fewer
/// states expanded, for a walk a little longer than the shortest). On cluttered20's maps 1.1
/// took the first cycle's guide from up to 9 ms to about 2 ms for walks up to 1.4 % longer.
const GREED: f64 = 1.1;

/// Length of one primitive in grid cells: long enough to leave its cell diagonally.
pub(super) const STEP_CELLS: f64 = 2.5;

/// A state the search reached: where, facing where, at what cost (the length, turns weighted
/// by `TURN_COST`), from which state.
struct Node {
    p: [f64; 2],
    heading: f64,
    cost: f64,
    parent: usize,
}

/// An open state, ordered by its estimate of the whole path's length (smallest first).
struct Open {
    estimate: f64,
    node: usize,
}

impl PartialEq for Open {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other.estimate.total_cmp(&self.estimate).then(other.node.cmp(&self.node))
    }
}

/// Where a walk may go: outside the obstacles inflated by the margin and the clearance
/// (`clear`), and within [`Near::radius`] of the start also where only the margin is kept
/// (`loose`, when given): a robot the clearance hems in can still turn out of its corner.
/// `left` and the loose table estimate what is left from each cell ([`distances`]).
pub(super) struct Ground<'a> {
    pub clear: &'a Grid<'a>,
    pub left: &'a [u32],
    pub loose: Option<Near<'a>>,
}

/// The part of [`Ground`] about the start.
pub(super) struct Near<'a> {
    pub grid: &'a Grid<'a>,
    pub left: &'a [u32],
    pub start: [f64; 2],
    pub radius: f64,
}

impl Ground<'_> {
    fn near(&self, p: [f64; 2]) -> Option<&Near<'_>> {
        self.loose.as_ref().filter(|n| (p[0] - n.start[0]).hypot(p[1] - n.start[1]) <= n.radius)
    }

    fn free(&self, p: [f64; 2]) -> bool {
        self.clear.free(p) || self.near(p).is_some_and(|n| n.grid.free(p))
    }

    fn segment_free(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        self.clear.segment_free(a, b) || (self.near(a).is_some() && self.near(b).is_some_and(|n| n.grid.segment_free(a, b)))
    }

    /// What is left from `p`, in metres: the clear grid's, else near the start the loose one's.
    fn estimate(&self, p: [f64; 2]) -> Option<f64> {
        let lookup = |grid: &Grid, left: &[u32]| {
            let (cx, cy) = grid.cell(p);
            let d = left[cx as usize + cy as usize * grid.nx as usize];
            (d != u32::MAX).then_some(d as f64 * 0.1 * grid.res)
        };
        lookup(self.clear, self.left).or_else(|| self.near(p).and_then(|n| lookup(n.grid, n.left)))
    }
}

/// The shortest walk the primitives give from `start` facing `heading` to within one primitive
/// of `target`, on circles of `radius` or wider, every point free on `ground`; its points one
/// primitive apart, the first `start`, the last `target`. `None` when the start is not free,
/// the radius is not positive and finite, or no such walk is found within `budget` expansions.
/// The estimate of what is left is the grid's own shortest path from each cell to the target
/// ([`distances`]: 8-connected, around the obstacles), so the search does not fill the pockets
/// the straight line points into; it is weighted by `GREED`.
pub(super) fn search(ground: &Ground, start: [f64; 2], heading: f64, radius: f64, target: [f64; 2], budget: usize) -> Option<Vec<[f64; 2]>> {
    if !(radius > 0.0 && radius.is_finite() && heading.is_finite() && ground.free(start)) {
        return None;
    }
    let grid = ground.clear;
    let step = STEP_CELLS * grid.res;
    let key = |p: [f64; 2], h: f64| {
        let (cx, cy) = grid.cell(p);
        (cx, cy, ((h / (2.0 * PI) * HEADINGS as f64).round() as i32).rem_euclid(HEADINGS))
    };
    let mut nodes = vec![Node { p: start, heading, cost: 0.0, parent: usize::MAX }];
    let mut best: HashMap<(i32, i32, i32), f64> = HashMap::new();
    let mut closed: HashSet<(i32, i32, i32)> = HashSet::new();
    let mut open = BinaryHeap::new();
    open.push(Open { estimate: ground.estimate(start)?, node: 0 });
    let mut expanded = 0usize;
    while let Some(Open { node, .. }) = open.pop() {
        let (p, h, cost) = (nodes[node].p, nodes[node].heading, nodes[node].cost);
        if (p[0] - target[0]).hypot(p[1] - target[1]) <= step && ground.segment_free(p, target) {
            let mut path = vec![target];
            let mut i = node;
            while i != usize::MAX {
                path.push(nodes[i].p);
                i = nodes[i].parent;
            }
            path.reverse();
            return Some(path);
        }
        if !closed.insert(key(p, h)) {
            continue;
        }
        expanded += 1;
        if expanded > budget {
            return None;
        }
        for c in CURVATURES {
            let Some((q, hq)) = primitive(ground, p, h, c / radius, step) else { continue };
            let k = key(q, hq);
            if closed.contains(&k) {
                continue;
            }
            let Some(rest) = ground.estimate(q) else { continue };
            let lq = cost + step * (1.0 + TURN_COST * c.abs());
            if best.get(&k).is_some_and(|&l| l <= lq) {
                continue;
            }
            best.insert(k, lq);
            nodes.push(Node { p: q, heading: hq, cost: lq, parent: node });
            open.push(Open { estimate: lq + GREED * rest, node: nodes.len() - 1 });
        }
    }
    None
}

/// What is left from each cell to `target` on the grid's own shortest paths, in tenths of a
/// cell (10 across, 14 diagonally; `u32::MAX` where no path leads), indexed `x + y nx`: a
/// Dijkstra search from the target over up to `cells` cells (past them, what the cells reached
/// hold is an upper bound). A dense table, not `pathfinding`'s `dijkstra_reach`, whose hash
/// map per cell made this search twice as slow. `None` on grids of more than `MEMO_CELLS` cells.
pub(super) fn distances(grid: &Grid, target: (i32, i32), cells: usize) -> Option<Vec<u32>> {
    let n = grid.nx as usize * grid.ny as usize;
    if n > MEMO_CELLS {
        return None;
    }
    let index = |c: (i32, i32)| c.0 as usize + c.1 as usize * grid.nx as usize;
    let mut left = vec![u32::MAX; n];
    let mut open = BinaryHeap::new();
    left[index(target)] = 0;
    open.push(Reverse((0u32, target)));
    let mut settled = 0usize;
    while let Some(Reverse((d, c))) = open.pop() {
        if d > left[index(c)] {
            continue;
        }
        settled += 1;
        if settled > cells {
            break;
        }
        for (next, w) in grid.neighbours(c) {
            let i = index(next);
            if d + w < left[i] {
                left[i] = d + w;
                open.push(Reverse((d + w, next)));
            }
        }
    }
    Some(left)
}

/// The end of an arc of `length` with curvature `kappa` from `p` facing `h`, when the arc is
/// free (tested on chords of about a cell, whose distance from the arc is under a millimetre
/// at the robot's radius).
fn primitive(ground: &Ground, p: [f64; 2], h: f64, kappa: f64, length: f64) -> Option<([f64; 2], f64)> {
    let chords = STEP_CELLS.ceil() as usize;
    // (the heading's own sine and cosine once, not once per chord)
    let (sin, cos) = h.sin_cos();
    let point = |s: f64| {
        let dh = kappa * s;
        if dh.abs() < 1e-9 {
            [p[0] + s * cos, p[1] + s * sin]
        } else {
            [p[0] + ((h + dh).sin() - sin) / kappa, p[1] - ((h + dh).cos() - cos) / kappa]
        }
    };
    let mut a = p;
    for i in 1..=chords {
        let b = point(length * i as f64 / chords as f64);
        if !ground.clear.inside(b) || !ground.segment_free(a, b) {
            return None;
        }
        a = b;
    }
    Some((a, h + kappa * length))
}
