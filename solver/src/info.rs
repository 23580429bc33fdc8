//! What a solve reports.

/// Outcome of a solve, reported honestly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// KKT conditions met to the tolerances.
    Optimal,
    /// KKT conditions met to `acceptable_tol` (and the primal tolerance) for
    /// `acceptable_iter` iterations in a row, or there for `acceptable_stall_iter` full steps
    /// that did not halve the error (round-off), but not to `tol` (IPOPT's "solved to acceptable level");
    /// or met to `tol` but for a dual residual within `dual_floor_factor` of its precision floor.
    Acceptable,
    /// No point satisfies the hard rows (locally); the iterate is the least-violation point found.
    Infeasible,
    /// Iteration limit reached; the iterate is the last accepted one.
    MaxIterations,
    /// No progress: over `Settings::stall_iter` nearly feasible iterates the KKT error did not
    /// halve; the iterate is the last accepted one (Clarabel's "insufficient progress").
    Stalled,
    /// Wall-time limit reached; the iterate is the last accepted one.
    TimeLimit,
    /// NaN/inf in data or evaluations, or a step that could not be computed.
    NumericalError,
}

impl Status {
    /// Lower-case name used in JSON output.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::Acceptable => "acceptable",
            Status::Infeasible => "infeasible",
            Status::MaxIterations => "max_iterations",
            Status::Stalled => "stalled",
            Status::TimeLimit => "time_limit",
            Status::NumericalError => "numerical_error",
        }
    }
}

/// Statistics of the last solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Info {
    /// How the solve ended.
    pub status: Status,
    /// Interior-point iterations (including those of an elastic fallback).
    pub iterations: usize,
    /// Objective `sum l_k` at the returned point (without elastic penalties).
    pub objective: f64,
    /// Largest violation of dynamics, rows and bounds at the returned point.
    pub primal_infeasibility: f64,
    /// Scaled dual infeasibility (stationarity) at the returned point.
    pub dual_infeasibility: f64,
    /// Largest complementarity product at the returned point.
    pub complementarity: f64,
    /// Final barrier parameter.
    pub mu: f64,
    /// Wall time of the solve in seconds.
    pub solve_time: f64,
    /// Whether the elastic fallback ran.
    pub elastic: bool,
    /// The solve's work beyond iterations (what IPOPT's function-evaluation counts tell).
    pub work: Work,
}

/// Counts of a solve's expensive steps, comparable between settings where wall time is noise.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Work {
    /// Points the line search evaluated (cost, dynamics and rows), corrected ones included.
    pub trial_points: usize,
    /// Second-order corrections tried.
    pub second_order_corrections: usize,
    /// Back-substitutions of the factorised Newton system: the predictor's, the corrector's, a
    /// safeguard's or a correction's (iterative refinement's are not counted).
    pub back_substitutions: usize,
}

impl Default for Info {
    fn default() -> Self {
        Info {
            status: Status::NumericalError,
            iterations: 0,
            objective: f64::NAN,
            primal_infeasibility: f64::INFINITY,
            dual_infeasibility: f64::INFINITY,
            complementarity: f64::INFINITY,
            mu: 0.0,
            solve_time: 0.0,
            elastic: false,
            work: Work::default(),
        }
    }
}
