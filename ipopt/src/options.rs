//! Options passed to IPOPT and the status it returns.

/// IPOPT settings used by [`crate::solve`] and [`crate::IpoptSolver`].
#[derive(Clone, Debug, PartialEq)]
pub struct IpoptOptions {
    /// IPOPT `tol` (scaled NLP error). Default `1e-9`, tight enough for a reference.
    pub tol: f64,
    /// IPOPT `max_iter`. Default 3000.
    pub max_iter: i32,
    /// IPOPT `print_level` (0 silent .. 12). Default 0. The banner is always suppressed.
    pub print_level: i32,
    /// IPOPT `mu_init`; `None` keeps IPOPT's default (0.1).
    pub mu_init: Option<f64>,
    /// With [`crate::IpoptSolver`]: start each solve after the first from the previous
    /// solve's multipliers (IPOPT `warm_start_init_point yes`). The primal start is the
    /// given one, or the previous solution when none is given. No effect on a first solve.
    pub warm_start: bool,
    /// Further IPOPT options as `(keyword, value)`; the value's type must be the option's
    /// type in IPOPT (e.g. `("bound_relax_factor".into(), 0.0.into())`).
    pub extra: Vec<(String, OptionValue)>,
}

/// A typed IPOPT option value (IPOPT rejects a value of the wrong type).
#[derive(Clone, Debug, PartialEq)]
pub enum OptionValue {
    /// A string value, set with IPOPT's `AddIpoptStrOption` (e.g. `mu_strategy`).
    Str(String),
    /// An integer value, set with IPOPT's `AddIpoptIntOption` (e.g. `max_iter`).
    Int(i32),
    /// A real value, set with IPOPT's `AddIpoptNumOption` (e.g. `bound_relax_factor`).
    Num(f64),
}

impl From<&str> for OptionValue {
    fn from(v: &str) -> Self {
        OptionValue::Str(v.to_string())
    }
}
impl From<String> for OptionValue {
    fn from(v: String) -> Self {
        OptionValue::Str(v)
    }
}
impl From<i32> for OptionValue {
    fn from(v: i32) -> Self {
        OptionValue::Int(v)
    }
}
impl From<f64> for OptionValue {
    fn from(v: f64) -> Self {
        OptionValue::Num(v)
    }
}

impl Default for IpoptOptions {
    fn default() -> Self {
        IpoptOptions {
            tol: 1e-9,
            max_iter: 3000,
            print_level: 0,
            mu_init: None,
            warm_start: false,
            extra: Vec::new(),
        }
    }
}

/// IPOPT's `ApplicationReturnStatus`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IpoptStatus {
    /// `Solve_Succeeded` (0): a (locally) optimal point within the desired tolerances.
    SolveSucceeded,
    /// `Solved_To_Acceptable_Level` (1): the desired tolerances were not met, but the "acceptable"
    /// ones of the `acceptable_*` options were (e.g. when `tol` is too small for the problem).
    SolvedToAcceptableLevel,
    /// `Infeasible_Problem_Detected` (2): the restoration phase converged to a minimiser of the
    /// constraint violation (l1 norm) that is not feasible: the problem may be (locally) infeasible.
    InfeasibleProblemDetected,
    /// `Search_Direction_Becomes_Too_Small` (3): very small steps with little progress, e.g. at a point
    /// already as accurate as the problem's scaling allows.
    SearchDirectionBecomesTooSmall,
    /// `Diverging_Iterates` (4): the max-norm of the iterates exceeded `diverging_iterates_tol`; the
    /// problem may be unbounded below.
    DivergingIterates,
    /// `User_Requested_Stop` (5): the intermediate callback returned false (this binding's does only
    /// after a `StageProblem` callback panicked, and the solve then returns an error instead).
    UserRequestedStop,
    /// `Feasible_Point_Found` (6): the problem is square (as many equality constraints as free
    /// variables) and a feasible point was found.
    FeasiblePointFound,
    /// `Maximum_Iterations_Exceeded` (-1): the iteration count exceeded `max_iter`.
    MaximumIterationsExceeded,
    /// `Restoration_Failed` (-2): the restoration phase found no point acceptable to the filter line
    /// search of the original problem (degenerate, no constraint qualification, or wrong derivatives).
    RestorationFailed,
    /// `Error_In_Step_Computation` (-3): no search direction despite several modifications of the
    /// iteration matrix (the regularisation grew too large, e.g. from NaN or inf in the Hessian).
    ErrorInStepComputation,
    /// `Maximum_CpuTime_Exceeded` (-4): the CPU time exceeded `max_cpu_time`.
    MaximumCpuTimeExceeded,
    /// `Not_Enough_Degrees_Of_Freedom` (-10): too few degrees of freedom, e.g. too many equality
    /// constraints or too many fixed variables (IPOPT removes fixed variables by default).
    NotEnoughDegreesOfFreedom,
    /// `Invalid_Problem_Definition` (-11): the problem definition is invalid, e.g. inconsistent
    /// variable bounds or constraint sides.
    InvalidProblemDefinition,
    /// `Invalid_Option` (-12): some option was specified wrongly (IPOPT's message gives the details).
    InvalidOption,
    /// `Invalid_Number_Detected` (-13): IPOPT received an invalid number (NaN or inf) from a function
    /// or derivative evaluation (see its option `check_derivatives_for_naninf`).
    InvalidNumberDetected,
    /// `Unrecoverable_Exception` (-100): IPOPT threw an exception that has no return code of its own.
    UnrecoverableException,
    /// `NonIpopt_Exception_Thrown` (-101): an exception that is not IPOPT's (from the model or linked
    /// third-party code) was caught in IPOPT.
    NonIpoptExceptionThrown,
    /// `Insufficient_Memory` (-102): a memory allocation failed.
    InsufficientMemory,
    /// `Internal_Error` (-199): an unknown internal error (an unknown `SolverReturn` value).
    InternalError,
    /// A code this binding does not know.
    Other(i32),
}

impl IpoptStatus {
    /// Maps the C enum value.
    pub fn from_code(code: i32) -> Self {
        use IpoptStatus::*;
        match code {
            0 => SolveSucceeded,
            1 => SolvedToAcceptableLevel,
            2 => InfeasibleProblemDetected,
            3 => SearchDirectionBecomesTooSmall,
            4 => DivergingIterates,
            5 => UserRequestedStop,
            6 => FeasiblePointFound,
            -1 => MaximumIterationsExceeded,
            -2 => RestorationFailed,
            -3 => ErrorInStepComputation,
            -4 => MaximumCpuTimeExceeded,
            -10 => NotEnoughDegreesOfFreedom,
            -11 => InvalidProblemDefinition,
            -12 => InvalidOption,
            -13 => InvalidNumberDetected,
            -100 => UnrecoverableException,
            -101 => NonIpoptExceptionThrown,
            -102 => InsufficientMemory,
            -199 => InternalError,
            c => Other(c),
        }
    }

    /// `SolveSucceeded` or `SolvedToAcceptableLevel`.
    pub fn is_success(&self) -> bool {
        matches!(self, IpoptStatus::SolveSucceeded | IpoptStatus::SolvedToAcceptableLevel)
    }
}
