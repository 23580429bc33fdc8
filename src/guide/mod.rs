//! A global guide for the local planner: the shortest grid path (A*) around the obstacles
//! inflated by the safety margin plus a clearance, shortened by line of sight, from which the
//! MPC takes an intermediate goal a fixed distance ahead.
//!
//! Why: the paper's MPC sees the goal only in a straight line; with a few steps of horizon it
//! walks into dead ends and corners of clustered obstacles. A path that goes around them turns
//! the goal-distance cost into a path-following cost.

mod walkable;

#[cfg(test)]
use walkable::STEP_CELLS;
use crate::obstacle::{Barrier, Obstacle};
use pathfinding::prelude::astar;
use std::cell::Cell;
use std::f64::consts::PI;

/// Settings of the guide, with their defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuideParams {
    /// Grid resolution in metres. Default 0.1.
    pub resolution: f64,
    /// Extra clearance beyond the safety margin that the path keeps, in metres. Default 0.25.
    /// When no path exists with it, the guide retries with half of it, then with none.
    pub clearance: f64,
    /// Distance along the path from the robot's projection to the intermediate goal. Default 1.5 m.
    pub lookahead: f64,
    /// Free space around the start, goal and obstacles that the grid covers. Default 3 m.
    pub padding: f64,
    /// Where the path runs out within `lookahead`, carry the intermediate goal on past the goal,
    /// along the line from the robot through it, to the full `lookahead`. Default true. The
    /// MPC's goal then stays ahead of every step it plans: at its goal the heading term's bearing
    /// has no limit and the cost no regular minimum, so the last cycles of a run would stop
    /// early at the iteration limit (paper20 and cluttered20, lip-mpc-safe: the longest cycle 91
    /// -> 32 iterations, the same runs). The robot walks through the goal, where a run ends (the
    /// LIP-MPC's speed rows keep it walking forward at `vx_min` or more: it cannot stop there).
    pub past_goal: bool,
    /// Start the path as a walk the robot can follow ([`Guide::plan_turning`]): a robot that
    /// walks forward at `vx_min` or more and turns at most `Omega_max` per step turns on a
    /// circle, and a path that leaves behind it can lead it into a pocket that a point turning
    /// on the spot never meets. Default true (used where the caller gives a turn radius).
    pub turning_start: bool,
}

impl Default for GuideParams {
    fn default() -> Self {
        GuideParams { resolution: 0.1, clearance: 0.25, lookahead: 1.5, padding: 3.0, past_goal: true, turning_start: true }
    }
}

/// A start heading within this of the path's first direction (rad) needs no turn of its own.
const TURN_SLACK: f64 = 0.35;

/// Turn radii beyond this (m) get the plain path: such a robot cannot follow a guide around
/// obstacles anyway, and its arc would be sampled over kilometres.
const MAX_TURN_RADIUS: f64 = 50.0;

/// Most grid cells along either axis.
const MAX_CELLS: i64 = 4000;

/// Cells the search may expand before it gives up on a clearance (then the next, smaller
/// clearance is tried, and at last the straight line). A suite map needs at most about 70 k; a map
/// hundreds of metres wide with no path (found by the `scenario_cycle` fuzz target: an ellipse
/// 539 m long) would otherwise search millions of cells three times, for seconds.
const MAX_EXPANSIONS: usize = 1 << 18;

/// States the walk's search may expand before it gives up on a clearance (each tries five arcs:
/// about 25 ms in all on session 29's host). The walks of the suites and of 320 random maps
/// are the same with 2^16.
const WALK_EXPANSIONS: usize = 1 << 14;

/// Grids up to this many cells remember which cells are free (one byte each); larger ones
/// (maps far wider than a robot's) test every visit.
const MEMO_CELLS: usize = 1 << 22;

/// A polyline from start to goal that keeps out of the inflated obstacles.
#[derive(Clone, Debug, PartialEq)]
pub struct Guide {
    /// Vertices, first near the start, last the goal.
    pub path: Vec<[f64; 2]>,
    /// Clearance the path was found with (may be smaller than asked for).
    pub clearance: f64,
    /// Whether a collision-free path was found at all (otherwise the straight line).
    pub found: bool,
    lookahead: f64,
    past_goal: bool,
    /// index of the segment the robot last projected onto (progress never goes backwards)
    progress: usize,
}

/// Where the grid lies and how fine it is.
#[derive(Clone, Copy, Debug)]
struct Frame {
    origin: [f64; 2],
    res: f64,
    nx: i32,
    ny: i32,
}

impl Frame {
    /// The grid over the start, the goal and every obstacle inflated by `margin` and the
    /// clearance, with `padding` around; `None` for a non-finite start or goal.
    fn new(start: [f64; 2], goal: [f64; 2], obstacles: &[Obstacle], margin: f64, params: &GuideParams) -> Option<Frame> {
        let (mut lo, mut hi) = ([start[0].min(goal[0]), start[1].min(goal[1])], [start[0].max(goal[0]), start[1].max(goal[1])]);
        for o in obstacles {
            let c = o.center();
            let r = match *o {
                Obstacle::Circle { radius, .. } => radius,
                Obstacle::Ellipse { semi_axes, .. } => semi_axes[0].max(semi_axes[1]),
            } + margin
                + params.clearance;
            lo = [lo[0].min(c[0] - r), lo[1].min(c[1] - r)];
            hi = [hi[0].max(c[0] + r), hi[1].max(c[1] + r)];
        }
        let origin = [lo[0] - params.padding, lo[1] - params.padding];
        let extent = [hi[0] + params.padding - origin[0], hi[1] + params.padding - origin[1]];
        // A map wider than MAX_CELLS cells gets coarser cells: the grid always holds the start,
        // the goal and every obstacle, so no path point lies outside it and a line-of-sight
        // test costs at most a few grid diagonals of samples (found by the `scenario_cycle`
        // fuzz target: a goal 1e117 m away overflowed the cell count, and one 1e6 m away
        // made the line-of-sight tests run for minutes).
        let res = params.resolution.max(0.02).max(extent[0].max(extent[1]) / (MAX_CELLS - 1) as f64);
        let nx = ((extent[0] / res).ceil() as i64).saturating_add(1).min(MAX_CELLS) as i32;
        let ny = ((extent[1] / res).ceil() as i64).saturating_add(1).min(MAX_CELLS) as i32;
        (nx > 1 && ny > 1 && start.iter().chain(goal.iter()).all(|v| v.is_finite())).then_some(Frame { origin, res, nx, ny })
    }
}

struct Grid<'a> {
    origin: [f64; 2],
    res: f64,
    nx: i32,
    ny: i32,
    barriers: &'a [Barrier],
    /// squared radius beyond which barrier `i` is positive (its inflated region's circumcircle)
    reach2: Vec<f64>,
    /// per cell: 0 not tested yet, 1 free, 2 blocked (empty above `MEMO_CELLS`). The search
    /// reaches each cell from up to eight neighbours; this tests it once.
    memo: Vec<Cell<u8>>,
}

impl<'a> Grid<'a> {
    fn new(origin: [f64; 2], res: f64, nx: i32, ny: i32, barriers: &'a [Barrier]) -> Self {
        let cells = nx as usize * ny as usize;
        let memo = if cells <= MEMO_CELLS { vec![Cell::new(0); cells] } else { Vec::new() };
        Grid { origin, res, nx, ny, barriers, reach2: barriers.iter().map(reach2).collect(), memo }
    }

    /// Is the centre of cell `c` (inside the grid) free?
    fn free_cell(&self, c: (i32, i32)) -> bool {
        let Some(m) = self.memo.get(c.0 as usize + c.1 as usize * self.nx as usize) else {
            return self.free(self.point(c));
        };
        if m.get() == 0 {
            m.set(if self.free(self.point(c)) { 1 } else { 2 });
        }
        m.get() == 1
    }

    fn point(&self, c: (i32, i32)) -> [f64; 2] {
        [self.origin[0] + c.0 as f64 * self.res, self.origin[1] + c.1 as f64 * self.res]
    }

    fn cell(&self, p: [f64; 2]) -> (i32, i32) {
        (
            (((p[0] - self.origin[0]) / self.res).round() as i32).clamp(0, self.nx - 1),
            (((p[1] - self.origin[1]) / self.res).round() as i32).clamp(0, self.ny - 1),
        )
    }

    fn free(&self, p: [f64; 2]) -> bool {
        self.barriers.iter().all(|b| b.value(p) >= 0.0)
    }

    /// Every sample of the segment free (every quarter cell)? Only the barriers whose
    /// circumcircle the segment meets are tested: the others are positive all along it, so the
    /// answer is that of testing all of them (the line-of-sight shortening tests many long
    /// segments, most far from most obstacles).
    fn segment_free(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = (len / (0.25 * self.res)).ceil().max(1.0) as usize;
        self.barriers.iter().zip(&self.reach2).filter(|&(bar, &r2)| segment_dist2(a, b, bar.center) <= r2).all(|(bar, _)| {
            (0..=n).all(|i| {
                let t = i as f64 / n as f64;
                bar.value([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]) >= 0.0
            })
        })
    }

    /// Nearest free cell to `c` (breadth of a few metres), for a start or goal inside the margin.
    fn nearest_free(&self, c: (i32, i32)) -> Option<(i32, i32)> {
        let max_r = (3.0 / self.res) as i32;
        for r in 0..=max_r {
            let mut best: Option<((i32, i32), i32)> = None;
            for dx in -r..=r {
                for dy in -r..=r {
                    if dx.abs() != r && dy.abs() != r {
                        continue;
                    }
                    let n = (c.0 + dx, c.1 + dy);
                    if n.0 < 0 || n.1 < 0 || n.0 >= self.nx || n.1 >= self.ny || !self.free_cell(n) {
                        continue;
                    }
                    let d = dx * dx + dy * dy;
                    if best.is_none_or(|(_, bd)| d < bd) {
                        best = Some((n, d));
                    }
                }
            }
            if let Some((n, _)) = best {
                return Some(n);
            }
        }
        None
    }

    /// Is `p` on the grid (within half a cell of its outer cells' centres)?
    fn inside(&self, p: [f64; 2]) -> bool {
        let (x, y) = ((p[0] - self.origin[0]) / self.res, (p[1] - self.origin[1]) / self.res);
        x >= -0.5 && y >= -0.5 && x < self.nx as f64 - 0.5 && y < self.ny as f64 - 0.5
    }

    /// The free cells of the eight around `c`, each with its distance (10 across, 14 diagonally).
    fn neighbours(&self, c: (i32, i32)) -> impl Iterator<Item = ((i32, i32), u32)> + '_ {
        STEPS
            .iter()
            .map(move |&(dx, dy, w)| ((c.0 + dx, c.1 + dy), w))
            .filter(|&(n, _)| n.0 >= 0 && n.1 >= 0 && n.0 < self.nx && n.1 < self.ny)
            .filter(|&(n, _)| self.free_cell(n))
    }

    /// A* from `s` to `g`; `None` when there is no path or it takes more than `budget` expansions.
    fn search(&self, s: (i32, i32), g: (i32, i32), budget: usize) -> Option<Vec<(i32, i32)>> {
        let h = |c: &(i32, i32)| {
            let (dx, dy) = ((c.0 - g.0).unsigned_abs(), (c.1 - g.1).unsigned_abs());
            10 * dx.max(dy) + 4 * dx.min(dy)
        };
        // past the budget a cell has no successors: the open list drains and the search fails
        let expanded = Cell::new(0usize);
        astar(
            &s,
            |&c| {
                expanded.set(expanded.get() + 1);
                let steps = if expanded.get() > budget { 0 } else { STEPS.len() };
                self.neighbours(c).take(steps)
            },
            h,
            |&c| c == g,
        )
        .map(|(p, _)| p)
    }
}

/// The eight grid steps and their lengths (10 across, 14 diagonally).
const STEPS: [(i32, i32, u32); 8] = [(1, 0, 10), (-1, 0, 10), (0, 1, 10), (0, -1, 10), (1, 1, 14), (1, -1, 14), (-1, 1, 14), (-1, -1, 14)];

/// Squared radius about the centre beyond which `h > 0`, with a relative margin for rounding:
/// `h = d^T M d / 2 - k >= lambda_min(M) |d|^2 / 2 - k`.
fn reach2(b: &Barrier) -> f64 {
    let [[m00, m01], [_, m11]] = b.m;
    let lmin = 0.5 * (m00 + m11) - (0.25 * (m00 - m11).powi(2) + m01 * m01).sqrt();
    if lmin > 0.0 { 2.0 * b.k / lmin * (1.0 + 1e-6) + 1e-12 } else { f64::INFINITY }
}

/// Points every `step` metres (or closer) along the turn from `start` facing `heading` on the
/// circle of `radius` to its `side` (`+1` left, `-1` right), through `sweep` radians; the first
/// is `start`.
fn turn_arc(start: [f64; 2], heading: f64, radius: f64, side: f64, sweep: f64, step: f64) -> Vec<[f64; 2]> {
    let (sin, cos) = heading.sin_cos();
    let center = [start[0] - side * radius * sin, start[1] + side * radius * cos];
    let n = ((sweep * radius / step).ceil() as usize).clamp(1, 1000);
    let (dx, dy) = (start[0] - center[0], start[1] - center[1]);
    (0..=n)
        .map(|i| {
            let (s, c) = (side * sweep * i as f64 / n as f64).sin_cos();
            [center[0] + c * dx - s * dy, center[1] + s * dx + c * dy]
        })
        .collect()
}

/// Each obstacle's barrier, the obstacle inflated by `by`.
fn inflated(obstacles: &[Obstacle], by: f64) -> Vec<Barrier> {
    obstacles.iter().map(|o| o.barrier(by)).collect()
}

/// Squared distance from `c` to the segment `a b`.
fn segment_dist2(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = ux * ux + uy * uy;
    let t = if l2 > 0.0 { (((c[0] - a[0]) * ux + (c[1] - a[1]) * uy) / l2).clamp(0.0, 1.0) } else { 0.0 };
    let (dx, dy) = (a[0] + t * ux - c[0], a[1] + t * uy - c[1]);
    dx * dx + dy * dy
}

impl Guide {
    /// Plans the path from `start` to `goal` around `obstacles` inflated by `margin`.
    pub fn plan(start: [f64; 2], goal: [f64; 2], obstacles: &[Obstacle], margin: f64, params: &GuideParams) -> Guide {
        let straight = Guide {
            path: vec![start, goal],
            clearance: 0.0,
            found: false,
            lookahead: params.lookahead,
            past_goal: params.past_goal,
            progress: 0,
        };
        let Some(Frame { origin, res, nx, ny }) = Frame::new(start, goal, obstacles, margin, params) else {
            return straight;
        };
        for clearance in [params.clearance, 0.5 * params.clearance, 0.0] {
            let barriers = inflated(obstacles, margin + clearance);
            let grid = Grid::new(origin, res, nx, ny, &barriers);
            let (Some(s), Some(g)) = (grid.nearest_free(grid.cell(start)), grid.nearest_free(grid.cell(goal))) else {
                continue;
            };
            let Some(cells) = grid.search(s, g, MAX_EXPANSIONS) else { continue };
            let mut pts: Vec<[f64; 2]> = cells.iter().map(|&c| grid.point(c)).collect();
            if grid.free(goal) {
                *pts.last_mut().expect("non-empty") = goal;
            } else {
                pts.push(goal);
            }
            // line-of-sight shortening
            let mut path = vec![pts[0]];
            let mut i = 0;
            while i + 1 < pts.len() {
                let mut j = pts.len() - 1;
                while j > i + 1 && !grid.segment_free(pts[i], pts[j]) {
                    j -= 1;
                }
                path.push(pts[j]);
                i = j;
            }
            return Guide { path, clearance, found: true, lookahead: params.lookahead, past_goal: params.past_goal, progress: 0 };
        }
        straight
    }

    /// The shortest walk forward from `start` facing `heading` on circles of `radius` or wider
    /// ([`walkable::search`]): with `clearance` beyond the margin; else with it beyond twice the
    /// radius from the start (a robot hemmed in by the clearance turns out of its corner with
    /// the margin alone); else with the margin alone; else so on circles of `0.8 radius` or
    /// wider. `None` when there is none within the
    /// search's budget (`WALK_EXPANSIONS`), or on grids of more than `MEMO_CELLS` cells.
    #[allow(clippy::too_many_arguments)]
    fn plan_walkable(start: [f64; 2], heading: f64, radius: f64, goal: [f64; 2], obstacles: &[Obstacle], margin: f64, params: &GuideParams, clearance: f64) -> Option<Guide> {
        let Frame { origin, res, nx, ny } = Frame::new(start, goal, obstacles, margin, params)?;
        let inflated = |c: f64| inflated(obstacles, margin + c);
        let margin_only = inflated(0.0);
        let loose = Grid::new(origin, res, nx, ny, &margin_only);
        // each grid's target (the goal's cell, or the nearest free one) and table, once asked for
        let table = |grid: &Grid| {
            let target = grid.nearest_free(grid.cell(goal))?;
            Some((grid.point(target), walkable::distances(grid, target, MAX_EXPANSIONS)?))
        };
        let finish = |mut path: Vec<[f64; 2]>, grid: &Grid, c: f64| {
            let last = path[path.len() - 2];
            if grid.free(goal) && grid.segment_free(last, goal) {
                *path.last_mut().expect("the walk has its start and end") = goal;
            } else {
                path.push(goal);
            }
            Guide { path, clearance: c, found: true, lookahead: params.lookahead, past_goal: params.past_goal, progress: 0 }
        };
        let loose_table = if clearance > 0.0 {
            let with_clearance = inflated(clearance);
            let clear = Grid::new(origin, res, nx, ny, &with_clearance);
            let clear_table = table(&clear);
            if let Some((target, left)) = &clear_table {
                let ground = walkable::Ground { clear: &clear, left, loose: None };
                if let Some(path) = walkable::search(&ground, start, heading, radius, *target, WALK_EXPANSIONS) {
                    return Some(finish(path, &clear, clearance));
                }
            }
            let loose_table = table(&loose)?;
            if let Some((target, left)) = &clear_table {
                let near = walkable::Near { grid: &loose, left: &loose_table.1, start, radius: 2.0 * radius };
                let ground = walkable::Ground { clear: &clear, left, loose: Some(near) };
                if let Some(path) = walkable::search(&ground, start, heading, radius, *target, WALK_EXPANSIONS) {
                    return Some(finish(path, &clear, 0.0));
                }
            }
            loose_table
        } else {
            table(&loose)?
        };
        // with the margin alone, on the guide's circle and at last on one a fifth tighter (the
        // plans' tightest, when `radius` is lip-mpc-safe's 1.25 times it), for a start whose
        // corner the wider circle cannot leave
        let ground = walkable::Ground { clear: &loose, left: &loose_table.1, loose: None };
        [radius, 0.8 * radius]
            .into_iter()
            .find_map(|r| walkable::search(&ground, start, heading, r, loose_table.0, WALK_EXPANSIONS))
            .map(|path| finish(path, &loose, 0.0))
    }

    /// [`Guide::plan`] for a robot at `start` facing `heading` that walks forward and turns on
    /// circles of `radius` or wider. When the plain path leaves in a direction more than
    /// 0.35 rad (`TURN_SLACK`) from the heading, the path is the shortest walk forward the robot
    /// can follow as it is (a hybrid A* over position and heading whose arcs turn no tighter
    /// than `radius`), with the plain path's clearance, else with the margin alone near the
    /// start, else with the margin alone, else so on circles a fifth tighter; where that search
    /// has no answer (a grid of more than 4 M cells, or none within its budget), the plain path
    /// with an arc of the robot's turn in front. Otherwise (or with `radius` not in `(0, 50]` m,
    /// or [`GuideParams::turning_start`] off) it is the plain path.
    pub fn plan_turning(start: [f64; 2], heading: f64, radius: f64, goal: [f64; 2], obstacles: &[Obstacle], margin: f64, params: &GuideParams) -> Guide {
        let direct = Guide::plan(start, goal, obstacles, margin, params);
        if !(params.turning_start && radius > 0.0 && radius <= MAX_TURN_RADIUS && heading.is_finite() && direct.found && direct.path.len() >= 2) {
            return direct;
        }
        let (a, b) = (direct.path[0], direct.path[1]);
        let want = (b[1] - a[1]).atan2(b[0] - a[0]);
        let turn = (want - heading + PI).rem_euclid(2.0 * PI) - PI;
        if turn.abs() <= TURN_SLACK {
            return direct;
        }
        Guide::plan_walkable(start, heading, radius, goal, obstacles, margin, params, direct.clearance)
            .or_else(|| Guide::plan_arc_start(start, heading, radius, goal, obstacles, margin, params, &direct, turn))
            .unwrap_or(direct)
    }

    /// The plain path `direct` with the robot's turn in front (session 28's turning start, now
    /// where [`Guide::plan_walkable`] has no answer): an arc of `radius` from the heading
    /// through `turn` radians, the short way round when it is clear (with the path's clearance,
    /// with the margin alone, or on a circle a fifth tighter), else the long way, and the rest
    /// planned from the arc's end; `None` when no arc is clear.
    #[allow(clippy::too_many_arguments)]
    fn plan_arc_start(start: [f64; 2], heading: f64, radius: f64, goal: [f64; 2], obstacles: &[Obstacle], margin: f64, params: &GuideParams, direct: &Guide, turn: f64) -> Option<Guide> {
        let res = params.resolution.max(0.02);
        let inflated = |c: f64| inflated(obstacles, margin + c);
        let (with_clearance, margin_only) = (inflated(direct.clearance), inflated(0.0));
        let (wide, narrow) = (Grid::new(start, res, 1, 1, &with_clearance), Grid::new(start, res, 1, 1, &margin_only));
        let arcs = [(turn.signum(), turn.abs()), (-turn.signum(), 2.0 * PI - turn.abs())];
        let tries = [(&wide, direct.clearance, radius), (&narrow, 0.0, radius), (&narrow, 0.0, 0.8 * radius)];
        for ((side, sweep), (check, clearance, r)) in arcs.into_iter().flat_map(|a| tries.map(|t| (a, t))) {
            let arc = turn_arc(start, heading, r, side, sweep, res);
            if !arc.windows(2).all(|w| check.segment_free(w[0], w[1])) {
                continue;
            }
            let end = *arc.last().expect("the arc has its start");
            let rest = Guide::plan(end, goal, obstacles, margin, params);
            if rest.found {
                let mut path = arc;
                path.extend_from_slice(&rest.path[1..]);
                return Some(Guide { path, clearance: clearance.min(rest.clearance), ..direct.clone() });
            }
        }
        None
    }

    /// Intermediate goal for a robot at `p`: `lookahead` metres along the path beyond the
    /// robot's projection onto it; when the goal is closer, the goal itself, or with
    /// [`GuideParams::past_goal`] the point the rest of `lookahead` beyond it.
    pub fn subgoal(&mut self, p: [f64; 2]) -> [f64; 2] {
        let n = self.path.len();
        if n < 2 {
            return *self.path.last().unwrap_or(&p);
        }
        // projection onto the segments from the last progress on (plus one back for robustness)
        let (mut best_i, mut best_t, mut best_d) = (self.progress, 0.0, f64::INFINITY);
        for i in self.progress.saturating_sub(1)..n - 1 {
            let (a, b) = (self.path[i], self.path[i + 1]);
            let ab = [b[0] - a[0], b[1] - a[1]];
            let l2 = ab[0] * ab[0] + ab[1] * ab[1];
            let t = if l2 > 0.0 { (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / l2).clamp(0.0, 1.0) } else { 0.0 };
            let q = [a[0] + t * ab[0], a[1] + t * ab[1]];
            let d = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
            if d < best_d - 1e-12 {
                (best_i, best_t, best_d) = (i, t, d);
            }
        }
        self.progress = best_i;
        let mut left = self.lookahead;
        let (mut i, mut t) = (best_i, best_t);
        loop {
            let (a, b) = (self.path[i], self.path[i + 1]);
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            let rest = (1.0 - t) * len;
            if rest >= left && len > 0.0 {
                let s = t + left / len;
                return [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
            }
            left -= rest;
            if i + 2 >= n {
                return if self.past_goal { self.beyond_goal(p, left) } else { self.path[n - 1] };
            }
            i += 1;
            t = 0.0;
        }
    }

    /// The goal carried on by `extra` metres along the line from `p` through it (along the
    /// last segment when `p` is on the goal).
    fn beyond_goal(&self, p: [f64; 2], extra: f64) -> [f64; 2] {
        let n = self.path.len();
        let goal = self.path[n - 1];
        let mut d = [goal[0] - p[0], goal[1] - p[1]];
        if !(d[0].hypot(d[1]) > 1e-6) {
            let a = self.path[n - 2];
            d = [goal[0] - a[0], goal[1] - a[1]];
        }
        let len = d[0].hypot(d[1]);
        if !(len > 0.0) {
            return goal;
        }
        [goal[0] + extra * d[0] / len, goal[1] + extra * d[1] / len]
    }

    /// Length of the path in metres.
    pub fn length(&self) -> f64 {
        self.path.windows(2).map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Obstacles of every kind and size, some overlapping, around `[0, 4] x [0, 4]`.
    fn mixed_barriers() -> Vec<Barrier> {
        let obstacles = [
            Obstacle::Circle { center: [1.0, 1.0], radius: 0.3 },
            Obstacle::Ellipse { center: [2.5, 1.5], semi_axes: [0.9, 0.15], angle: 0.7 },
            Obstacle::Ellipse { center: [1.5, 3.0], semi_axes: [0.2, 0.8], angle: -2.0 },
            Obstacle::Circle { center: [3.2, 3.1], radius: 0.05 },
        ];
        obstacles.iter().map(|o| o.barrier(0.2)).collect()
    }

    #[test]
    fn segment_test_with_circumcircles_equals_testing_every_barrier() {
        let barriers = mixed_barriers();
        let grid = Grid::new([0.0, 0.0], 0.1, 41, 41, &barriers);
        let brute = |a: [f64; 2], b: [f64; 2]| {
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            let n = (len / (0.25 * grid.res)).ceil().max(1.0) as usize;
            (0..=n).all(|i| {
                let t = i as f64 / n as f64;
                grid.free([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
            })
        };
        // every pair of points of a 9 x 9 lattice over the map: free, blocked and grazing segments
        let pts: Vec<[f64; 2]> = (0..81).map(|i| [(i % 9) as f64 * 0.5, (i / 9) as f64 * 0.5]).collect();
        let (mut free, mut blocked) = (0, 0);
        for &a in &pts {
            for &b in &pts {
                let expected = brute(a, b);
                assert_eq!(grid.segment_free(a, b), expected, "{a:?} -> {b:?}");
                if expected { free += 1 } else { blocked += 1 }
            }
        }
        assert!(free > 1000 && blocked > 1000, "{free} free, {blocked} blocked");
        // the circumcircle bounds the inflated region: no point outside it is inside
        for (b, &r2) in barriers.iter().zip(&grid.reach2) {
            for i in 0..360 {
                let t = (i as f64).to_radians();
                let p = [b.center[0] + r2.sqrt() * t.cos(), b.center[1] + r2.sqrt() * t.sin()];
                assert!(b.value(p) >= 0.0);
            }
        }
    }

    #[test]
    fn remembered_cells_agree_with_testing_each_visit() {
        let barriers = mixed_barriers();
        let grid = Grid::new([0.0, 0.0], 0.1, 41, 41, &barriers);
        assert_eq!(grid.memo.len(), 41 * 41);
        for _ in 0..2 {
            for i in 0..41 {
                for j in 0..41 {
                    assert_eq!(grid.free_cell((i, j)), grid.free(grid.point((i, j))), "cell {i} {j}");
                }
            }
        }
    }

    #[test]
    fn empty_map_gives_the_straight_segment() {
        let g = Guide::plan([0.0, 0.0], [5.0, 5.0], &[], 0.4, &GuideParams::default());
        assert!(g.found);
        assert_eq!(g.path.len(), 2);
        assert!((g.length() - 50f64.sqrt()).abs() < 0.15);
    }

    #[test]
    fn path_goes_around_an_obstacle_on_the_line_and_keeps_clear() {
        let obs = [Obstacle::Circle { center: [2.5, 2.5], radius: 0.8 }];
        let params = GuideParams::default();
        let g = Guide::plan([0.0, 0.0], [5.0, 5.0], &obs, 0.4, &params);
        assert!(g.found);
        assert!(g.path.len() >= 3, "{:?}", g.path);
        let b = obs[0].barrier(0.4);
        for w in g.path.windows(2) {
            for i in 0..=100 {
                let t = i as f64 / 100.0;
                let p = [w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1])];
                assert!(b.value(p) > 0.0, "path enters the margin at {p:?}");
            }
        }
        assert!(g.length() < 50f64.sqrt() + 1.5);
    }

    #[test]
    fn subgoal_moves_forward_along_the_path_and_past_the_goal() {
        let obs = [Obstacle::Circle { center: [2.5, 2.5], radius: 0.8 }];
        let mut g = Guide::plan([0.0, 0.0], [5.0, 5.0], &obs, 0.4, &GuideParams::default());
        let a = g.subgoal([0.0, 0.0]);
        let d = (a[0].powi(2) + a[1].powi(2)).sqrt();
        assert!((d - 1.5).abs() < 0.2, "{a:?}");
        // near the goal: carried on past it, on the line from the robot through it
        let p = [4.8, 4.9];
        let b = g.subgoal(p);
        let (u, v) = ([5.0 - p[0], 5.0 - p[1]], [b[0] - 5.0, b[1] - 5.0]);
        assert!((u[0] * v[1] - u[1] * v[0]).abs() < 1e-12 && u[0] * v[0] + u[1] * v[1] > 0.0, "{b:?} on the ray from {p:?} through the goal");
        // without `past_goal`: the goal itself
        let params = GuideParams { past_goal: false, ..GuideParams::default() };
        let mut g = Guide::plan([0.0, 0.0], [5.0, 5.0], &obs, 0.4, &params);
        g.subgoal([0.0, 0.0]);
        assert_eq!(g.subgoal(p), [5.0, 5.0]);
    }

    /// On a straight path the intermediate goal stays the full look-ahead ahead of the robot,
    /// past the goal too; at the goal itself, where the line from the robot has no direction,
    /// along the last segment.
    #[test]
    fn past_goal_keeps_the_lookahead_and_at_the_goal_follows_the_last_segment() {
        let mut g = Guide::plan([0.0, 0.0], [3.0, 4.0], &[], 0.4, &GuideParams::default());
        let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9;
        for (p, want) in [([1.2, 1.6], [2.1, 2.8]), ([2.4, 3.2], [3.3, 4.4]), ([3.0, 4.0], [3.9, 5.2])] {
            let b = g.subgoal(p);
            assert!(close(b, want), "at {p:?}: {b:?}, want {want:?}");
        }
    }

    /// Found by the `scenario_cycle` fuzz target: the cell count overflowed.
    #[test]
    fn a_goal_beyond_any_grid_gives_a_finite_guide() {
        let obs = [Obstacle::Circle { center: [2.5, 2.5], radius: 0.8 }];
        for far in [1e6, 1e117] {
            let mut g = Guide::plan([0.0, 0.0], [far, 10.0], &obs, 0.4, &GuideParams::default());
            assert!(g.found && g.path.iter().flatten().all(|v| v.is_finite()), "{far}: {:?}", g.path);
            assert_eq!(*g.path.last().unwrap(), [far, 10.0]);
            assert!(g.subgoal([0.0, 0.0]).iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn search_gives_up_past_its_expansion_budget() {
        let barriers = mixed_barriers();
        let grid = Grid::new([0.0, 0.0], 0.1, 41, 41, &barriers);
        let (s, g) = ((0, 0), (40, 40));
        let path = grid.search(s, g, MAX_EXPANSIONS).expect("a path across the map");
        assert_eq!((path[0], *path.last().unwrap()), (s, g));
        // a budget below the path's own length of cells cannot reach the goal
        assert!(grid.search(s, g, path.len() / 2).is_none());
        assert_eq!(grid.search(s, g, 41 * 41), Some(path));
    }

    /// Every sample of the path (every 2 cm) outside the obstacles inflated by `margin`.
    fn keeps_out(path: &[[f64; 2]], obstacles: &[Obstacle], margin: f64) -> bool {
        let bs: Vec<Barrier> = obstacles.iter().map(|o| o.barrier(margin)).collect();
        path.windows(2).all(|w| {
            let n = (w[0][0] - w[1][0]).hypot(w[0][1] - w[1][1]) / 0.02;
            (0..=n.ceil() as usize).all(|i| {
                let t = i as f64 / n.ceil().max(1.0);
                bs.iter().all(|b| b.value([w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1])]) > 0.0)
            })
        })
    }

    /// A robot facing away from its path, with a pocket between two touching obstacles on the
    /// short way round (a random map of session 28 on which lip-mpc-safe got stuck there).
    fn pocket() -> ([f64; 2], f64, [f64; 2], Vec<Obstacle>) {
        let obstacles = vec![
            Obstacle::Ellipse { center: [1.134, 0.717], semi_axes: [0.383, 0.718], angle: 0.439 },
            Obstacle::Ellipse { center: [0.706, -6.298], semi_axes: [0.443, 0.538], angle: -1.150 },
            Obstacle::Ellipse { center: [-0.578, -5.792], semi_axes: [0.695, 0.601], angle: 0.177 },
            Obstacle::Circle { center: [0.102, -0.210], radius: 0.712 },
        ];
        ([0.508, 2.565], -2.518, [0.625, -7.983], obstacles)
    }

    /// The plain path and the direction it leaves in.
    fn plain_path(start: [f64; 2], goal: [f64; 2], obs: &[Obstacle], params: &GuideParams) -> (Guide, f64) {
        let plain = Guide::plan(start, goal, obs, 0.4, params);
        let first = (plain.path[1][1] - plain.path[0][1]).atan2(plain.path[1][0] - plain.path[0][0]);
        (plain, first)
    }

    /// The turn of the path at each inner vertex (rad, left positive).
    fn turns(path: &[[f64; 2]]) -> Vec<f64> {
        path.windows(3)
            .map(|w| {
                let (a, b) = ((w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]), (w[2][1] - w[1][1]).atan2(w[2][0] - w[1][0]));
                (b - a + PI).rem_euclid(2.0 * PI) - PI
            })
            .collect()
    }

    /// The pocket map with the default parameters, its plain path, the direction that path
    /// leaves in, and how far that is to the left of the start heading.
    struct PocketTurn {
        start: [f64; 2],
        heading: f64,
        goal: [f64; 2],
        obs: Vec<Obstacle>,
        params: GuideParams,
        plain: Guide,
        first: f64,
        turn: f64,
    }

    fn pocket_turn() -> PocketTurn {
        let (start, heading, goal, obs) = pocket();
        let params = GuideParams::default();
        let (plain, first) = plain_path(start, goal, &obs, &params);
        let turn = (first - heading + PI).rem_euclid(2.0 * PI) - PI;
        PocketTurn { start, heading, goal, obs, params, plain, first, turn }
    }

    #[test]
    fn a_turning_start_is_a_walk_the_robot_can_follow() {
        let PocketTurn { start, heading, goal, obs, params, plain, turn, .. } = pocket_turn();
        assert!(turn > TURN_SLACK, "the plain path leaves {turn} rad to the left of the heading");
        let radius = 1.0;
        let g = Guide::plan_turning(start, heading, radius, goal, &obs, 0.4, &params);
        assert!(g.found && g.path[0] == start && *g.path.last().unwrap() == goal);
        assert!(keeps_out(&g.path, &obs, 0.4));
        // it leaves along the heading, every step of the walk is one primitive long and turns
        // no tighter than the radius (the chord between two arcs turns by at most step / radius)
        let step = STEP_CELLS * params.resolution;
        let (sin, cos) = heading.sin_cos();
        let d = [g.path[1][0] - start[0], g.path[1][1] - start[1]];
        assert!((d[0] * cos + d[1] * sin) / d[0].hypot(d[1]) > 0.99, "tangent to the heading");
        let n = g.path.len();
        for w in g.path[..n - 1].windows(2) {
            assert!(((w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) - step).abs() < 0.02 * step, "a step of {w:?}");
        }
        let turns = turns(&g.path[..n - 1]);
        assert!(turns.iter().all(|t| t.abs() <= step / radius + 1e-9), "{turns:?}");
        // it is longer than the path that turns on the spot, and keeps its clearance
        assert!(g.length() > plain.length());
        assert_eq!(g.clearance, plain.clearance);
    }

    #[test]
    fn the_walk_estimate_is_the_grid_distance_and_the_walk_gives_up_past_its_budget() {
        // on an empty grid the table is the octile distance to the target, in tenths of a cell
        let grid = Grid::new([0.0, 0.0], 0.1, 21, 11, &[]);
        let left = walkable::distances(&grid, (3, 4), usize::MAX).expect("a small grid");
        for (x, y) in [(3, 4), (0, 0), (20, 10), (12, 4), (3, 9)] {
            let (dx, dy) = ((x - 3i32).unsigned_abs(), (y - 4i32).unsigned_abs());
            assert_eq!(left[x as usize + 21 * y as usize], 10 * dx.max(dy) + 4 * dx.min(dy), "cell {x} {y}");
        }
        // around an obstacle: never below that, and unreached cells (past the budget) unknown
        let barriers = mixed_barriers();
        let grid = Grid::new([0.0, 0.0], 0.1, 41, 41, &barriers);
        let left = walkable::distances(&grid, (40, 40), usize::MAX).unwrap();
        let octile = |x: u32, y: u32| 10 * (40 - x).max(40 - y) + 4 * (40 - x).min(40 - y);
        assert!((0..41 * 41).filter(|&i| left[i] != u32::MAX).all(|i| left[i] >= octile((i % 41) as u32, (i / 41) as u32)));
        assert!(left[0] > octile(0, 0), "the obstacles are in the way");
        let part = walkable::distances(&grid, (40, 40), 100).unwrap();
        assert!(part.iter().filter(|&&d| d != u32::MAX).count() < 200 && part[0] == u32::MAX);
        // the walk across that map, and none within a budget too small for it
        let ground = walkable::Ground { clear: &grid, left: &left, loose: None };
        let walk = walkable::search(&ground, [0.0, 0.0], 0.0, 1.0, grid.point((40, 40)), WALK_EXPANSIONS).expect("a walk");
        assert!(walk[0] == [0.0, 0.0] && *walk.last().unwrap() == grid.point((40, 40)));
        assert!(walkable::search(&ground, [0.0, 0.0], 0.0, 1.0, grid.point((40, 40)), 5).is_none());
        // nor from a start inside an obstacle, nor with no turn radius
        assert!(walkable::search(&ground, [1.0, 1.0], 0.0, 1.0, grid.point((40, 40)), WALK_EXPANSIONS).is_none());
        assert!(walkable::search(&ground, [0.0, 0.0], 0.0, 0.0, grid.point((40, 40)), WALK_EXPANSIONS).is_none());
    }

    #[test]
    fn the_arc_start_takes_the_long_way_round_when_the_short_one_is_blocked() {
        let PocketTurn { start, heading, goal, obs, params, plain, first, turn } = pocket_turn();
        let g = Guide::plan_arc_start(start, heading, 1.0, goal, &obs, 0.4, &params, &plain, turn).expect("an arc is clear");
        assert!(g.found && g.path[0] == start && *g.path.last().unwrap() == goal);
        // it leaves along the heading and turns right, on a circle of 1 m
        let (sin, cos) = heading.sin_cos();
        let d = [g.path[1][0] - start[0], g.path[1][1] - start[1]];
        assert!((d[0] * cos + d[1] * sin) / d[0].hypot(d[1]) > 0.99, "tangent to the heading");
        let center = [start[0] + sin, start[1] - cos];
        let on_circle = g.path.iter().take_while(|p| ((p[0] - center[0]).hypot(p[1] - center[1]) - 1.0).abs() < 1e-9).count();
        assert!(on_circle > 20, "{on_circle} points on the right-hand circle");
        assert!(keeps_out(&g.path, &obs, 0.4));
        // the short way round where it is clear: a left turn on the same map, facing further right
        let heading = first - 1.0;
        let g = Guide::plan_arc_start(start, heading, 1.0, goal, &obs, 0.4, &params, &plain, 1.0).expect("an arc is clear");
        let (sin, cos) = heading.sin_cos();
        let d = [g.path[5][0] - start[0], g.path[5][1] - start[1]];
        assert!(cos * d[1] - sin * d[0] > 0.0, "turns left");
        assert!(keeps_out(&g.path, &obs, 0.4));
    }

    #[test]
    fn a_turning_start_is_the_plain_path_when_the_robot_already_faces_it_or_turns_on_the_spot() {
        let (start, _, goal, obs) = pocket();
        let params = GuideParams::default();
        let (plain, first) = plain_path(start, goal, &obs, &params);
        assert_eq!(Guide::plan_turning(start, first + 0.3, 1.0, goal, &obs, 0.4, &params), plain);
        assert_eq!(Guide::plan_turning(start, first + 2.0, 0.0, goal, &obs, 0.4, &params), plain);
        assert_eq!(Guide::plan_turning(start, first + 2.0, f64::INFINITY, goal, &obs, 0.4, &params), plain);
        assert_eq!(Guide::plan_turning(start, first + 2.0, 2e5, goal, &obs, 0.4, &params), plain);
        let off = GuideParams { turning_start: false, ..params };
        assert_eq!(Guide::plan_turning(start, first + 2.0, 1.0, goal, &obs, 0.4, &off), Guide::plan(start, goal, &obs, 0.4, &off));
        // a start inside the inflated region: no walk starts there, nor an arc, so the plain path
        let inside = [0.102, 0.55];
        let (plain, first) = plain_path(inside, goal, &obs, &params);
        assert_eq!(Guide::plan_turning(inside, first + 2.0, 1.0, goal, &obs, 0.4, &params), plain);
    }

    #[test]
    fn dead_end_between_touching_obstacles_is_avoided() {
        // a wall across the diagonal with a gap far to the side
        let obs: Vec<Obstacle> = (0..5).map(|i| Obstacle::Circle { center: [1.0 + i as f64 * 0.8, 5.0 - i as f64 * 0.8], radius: 0.5 }).collect();
        let g = Guide::plan([0.0, 0.0], [6.0, 6.0], &obs, 0.4, &GuideParams::default());
        assert!(g.found);
        let bs: Vec<Barrier> = obs.iter().map(|o| o.barrier(0.4)).collect();
        for w in g.path.windows(2) {
            for i in 0..=50 {
                let t = i as f64 / 50.0;
                let p = [w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1])];
                assert!(bs.iter().all(|b| b.value(p) > 0.0));
            }
        }
    }
}
