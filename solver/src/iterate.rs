//! A copy of the solver's primal-dual point to come back to. A caller that runs several solves
//! of one problem from different starts and keeps the best one wants the next warm start to
//! begin at that one's multipliers and slacks, not at those of whichever solve ran last (a
//! diverged start's multipliers can be 1e13 and more).

use crate::solver::Solver;

/// One stage's point copied from `$src` (variables `z`, `pi`) and `$src_rows` (the rows' counts,
/// layout, slacks and multipliers) into `$dst` and `$dst_rows`: a [`StageIterate`] holds both
/// parts, a workspace stage keeps the rows' in its `rows`. Saving and restoring copy the same
/// fields, listed once here.
macro_rules! copy_point {
    (into $dst:expr, $dst_rows:expr; from $src:expr, $src_rows:expr) => {{
        let (ng, m) = ($src_rows.ng, $src_rows.m);
        $dst.z.copy_from_slice(&$src.z);
        $dst.pi.copy_from_slice(&$src.pi);
        ($dst_rows.ng, $dst_rows.m) = (ng, m);
        $dst_rows.ids[..ng].copy_from_slice(&$src_rows.ids[..ng]);
        $dst_rows.bidx[..m - ng].copy_from_slice(&$src_rows.bidx[..m - ng]);
        $dst_rows.bsign[..m - ng].copy_from_slice(&$src_rows.bsign[..m - ng]);
        $dst_rows.s[..m].copy_from_slice(&$src_rows.s[..m]);
        $dst_rows.lam[..m].copy_from_slice(&$src_rows.lam[..m]);
        $dst_rows.t[..m].copy_from_slice(&$src_rows.t[..m]);
        $dst_rows.zeta[..m].copy_from_slice(&$src_rows.zeta[..m]);
    }};
}

/// One stage's part: variables, dynamics multipliers, and the rows' layout (user row ids, bound
/// rows by variable and side) with their slacks and multipliers. The layout comes along so that
/// the next solve's rows find theirs by id, as after any solve.
#[derive(Clone, Debug, Default)]
struct StageIterate {
    z: Vec<f64>,
    pi: Vec<f64>,
    ng: usize,
    m: usize,
    ids: Vec<u64>,
    bidx: Vec<usize>,
    bsign: Vec<f64>,
    s: Vec<f64>,
    lam: Vec<f64>,
    t: Vec<f64>,
    zeta: Vec<f64>,
}

/// A saved primal-dual point of a [`Solver`] ([`Solver::save_iterate`],
/// [`Solver::restore_iterate`]). Made by [`Solver::new_iterate`] at the solver's full size, so
/// that saving and restoring only copy.
#[derive(Clone, Debug, Default)]
pub struct Iterate {
    stages: Vec<StageIterate>,
    /// whether it holds a point a warm start can use (the solver had one when it was saved)
    valid: bool,
}

impl Iterate {
    /// Whether a point is saved (a solve had run before [`Solver::save_iterate`]).
    pub fn is_valid(&self) -> bool {
        self.valid
    }
}

/// Why an [`Iterate`] cannot be saved into or restored from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IterateShapeError;

impl std::fmt::Display for IterateShapeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the iterate was made for a solver of another shape (use Solver::new_iterate)")
    }
}

impl std::error::Error for IterateShapeError {}

impl Solver {
    /// An [`Iterate`] with room for this solver's point (the one allocation; see
    /// [`Solver::save_iterate`]). It holds no point yet.
    pub fn new_iterate(&self) -> Iterate {
        let stages = self
            .ws
            .stages
            .iter()
            .map(|st| {
                let r = &st.rows;
                let cap = r.s.len();
                StageIterate {
                    z: vec![0.0; st.z.len()],
                    pi: vec![0.0; st.pi.len()],
                    ng: 0,
                    m: 0,
                    ids: vec![0; r.ids.len()],
                    bidx: vec![0; r.bidx.len()],
                    bsign: vec![0.0; r.bsign.len()],
                    s: vec![0.0; cap],
                    lam: vec![0.0; cap],
                    t: vec![0.0; cap],
                    zeta: vec![0.0; cap],
                }
            })
            .collect();
        Iterate { stages, valid: false }
    }

    /// Whether `it` was made by [`Solver::new_iterate`] of a solver of this shape.
    fn iterate_fits(&self, it: &Iterate) -> bool {
        it.stages.len() == self.ws.stages.len()
            && it.stages.iter().zip(&self.ws.stages).all(|(a, st)| {
                a.z.len() == st.z.len() && a.pi.len() == st.pi.len() && a.s.len() == st.rows.s.len() && a.ids.len() == st.rows.ids.len() && a.bidx.len() == st.rows.bidx.len()
            })
    }

    /// Copies the current primal-dual point (variables, dynamics and row multipliers, slacks,
    /// the rows' layout) into `into`, without allocating.
    pub fn save_iterate(&self, into: &mut Iterate) -> Result<(), IterateShapeError> {
        if !self.iterate_fits(into) {
            return Err(IterateShapeError);
        }
        for (a, st) in into.stages.iter_mut().zip(&self.ws.stages) {
            copy_point!(into a, a; from st, st.rows);
        }
        into.valid = self.has_iterate;
        Ok(())
    }

    /// Makes the point in `from` the solver's current one, for [`Solver::solve_warm`] (which
    /// matches its rows to the next problem's by id, as after a solve). Without allocating.
    pub fn restore_iterate(&mut self, from: &Iterate) -> Result<(), IterateShapeError> {
        if !self.iterate_fits(from) {
            return Err(IterateShapeError);
        }
        for (a, st) in from.stages.iter().zip(self.ws.stages.iter_mut()) {
            copy_point!(into st, st.rows; from a, a);
        }
        self.has_iterate = from.valid;
        Ok(())
    }
}
